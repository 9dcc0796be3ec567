"""scripts/crosscheck_trims.py: the table is written as JSON and Markdown, every method
agrees at the paper level on a few specs, bad input exits 2."""

import json

from wind_factory.trim.crosscheck import TOLERANCE, main


def test_crosscheck_writes_the_table(tmp_path, capsys):
    assert main(["--samples", "8", "--seed", "4", "--out", str(tmp_path)]) == 0
    rep = json.loads((tmp_path / "crosscheck.json").read_text())
    assert set(rep["methods"]) == {"inhouse-root", "inhouse-batched", "inhouse-slsqp", "jsbsim-jsbsim",
                                   "jsbsim-root"}
    for key, e in rep["methods"].items():
        assert 0.0 <= e["converged_fraction"] <= 1.0 and e["time_per_trim_ms"] > 0
        if key != "inhouse-root":
            assert e["verdict_agreement"] == 1.0, key
            for q, tol in TOLERANCE.items():
                assert e["abs_diff"][q]["max"] <= 10 * tol, (key, q)
    md = (tmp_path / "crosscheck.md").read_text()
    assert "| jsbsim-root |" in md and "Verdict disagreements" in md


def test_crosscheck_bad_input(tmp_path, capsys):
    assert main(["--samples", "0", "--out", str(tmp_path)]) == 2
    assert "--samples" in capsys.readouterr().err
