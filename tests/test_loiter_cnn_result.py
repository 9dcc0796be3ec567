"""benchmarks/loiter_cnn_result.py and the result it wrote, results/loiter_cnn.json.

References: on orbit pieces whose errors are drawn by construction (a CNN with 0.1 m/s of
error, one with 1.0 m/s, the orbit fit with 0.3 m/s and no down, the triangle with 0.5 m/s),
the per-orbit RMSE must equal numpy's over the orbit pieces only (a straight piece with
100 m/s of error beside them must not count), the best classical method must be the orbit fit
on N/E and the triangle on D (the only one with a D), and the verdicts must follow the
intervals: the 0.1 m/s CNN wins, the 1.0 m/s one loses. The committed result: its verdicts
follow its intervals, its best classical method is the one its rule picks from its own
figures, and its sizes agree with its run record.
"""
from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import polars as pl
import pytest

ROOT = Path(__file__).resolve().parents[1]
RESULT = ROOT / "results" / "loiter_cnn.json"
SCRIPT = ROOT / "benchmarks" / "loiter_cnn_result.py"


@pytest.fixture(scope="module")
def lc():
    spec = importlib.util.spec_from_file_location("loiter_cnn_result", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _pieces(n_flights=10, per=5, seed=0):
    rng = np.random.default_rng(seed)
    n = n_flights * per
    truth = rng.normal(0, 4, (n, 3))
    cols = {"flight_id": np.repeat(np.arange(n_flights), per),
            "t_start_s": np.tile(np.arange(per) * 70.0, n_flights), "kind": ["orbit"] * n}
    sd = {"trim_cnn": 0.1, "windowed_cnn": 1.0, "orbit_fit": 0.3, "wind_triangle": 0.5}
    for i, c in enumerate("ned"):
        cols[f"true_wind_{c}_mps"] = truth[:, i]
        cols[f"true_wind_steady_{c}_mps"] = truth[:, i] + rng.normal(0, 0.2, n)
        for m, s in sd.items():
            cols[f"wind_{c}_mps_{m}"] = (np.full(n, np.nan) if (m, c) == ("orbit_fit", "d")
                                         else truth[:, i] + rng.normal(0, s, n))
    seg = pl.DataFrame(cols)
    bad = seg.head(1).with_columns(pl.lit("straight").alias("kind"), pl.lit(1e4).alias("t_start_s"),
                                   *[pl.col(f"wind_{c}_mps_{m}") + 100.0 for m in sd for c in "ned"])
    return pl.concat([seg, bad]), seg


def test_result_on_known_errors(lc, tmp_path, capsys):
    full, orbits = _pieces()
    rep = tmp_path / "report"
    rep.mkdir()
    full.write_parquet(rep / "segments.parquet")
    (tmp_path / "run.json").write_text(json.dumps({"test_flights": 10}))
    out = tmp_path / "r.json"
    assert lc.main([str(rep), "--run", str(tmp_path / "run.json"), "--out", str(out), "--reps", "500"]) == 0
    capsys.readouterr()
    doc = json.loads(out.read_text())
    assert doc["orbits"] == orbits.height and doc["flights"] == 10 and doc["run"] == {"test_flights": 10}
    for m in ("trim_cnn", "windowed_cnn", "orbit_fit", "wind_triangle"):
        for c, name in (("n", "north"), ("e", "east"), ("d", "down")):
            e = (orbits[f"wind_{c}_mps_{m}"] - orbits[f"true_wind_{c}_mps"]).to_numpy()
            got = doc["rmse_per_orbit_mps"][m][name]
            if (m, c) == ("orbit_fit", "d"):
                assert got is None
            else:
                assert got == pytest.approx(float(np.sqrt(np.mean(e ** 2))), rel=1e-12)
    assert doc["best_classical"] == "orbit_fit" and doc["best_classical_down"] == "wind_triangle"
    cmp = doc["bootstrap"]["cnn_vs_best"]
    for name in ("north", "east", "down"):
        assert cmp["trim_cnn"][name]["verdict"] == "wins"
        assert cmp["windowed_cnn"][name]["verdict"] == "loses"
    assert cmp["trim_cnn"]["down"]["against"] == "wind_triangle"


def test_verdicts(lc):
    assert lc.verdict(-0.2, -0.01) == "wins" and lc.verdict(0.01, 0.2) == "loses"
    assert lc.verdict(-0.1, 0.1) == "no evidence of a difference"


def test_committed_result_is_consistent():
    doc = json.loads(RESULT.read_text())
    rmse = doc["rmse_per_orbit_mps"]
    classical = [m for m in ("orbit_fit", "wind_triangle", "ekf_px4", "ekf_ardupilot", "ekf_px4_3d",
                             "ekf_px4_scale") if m in rmse]
    assert doc["best_classical"] == min(classical, key=lambda m: rmse[m]["north"] + rmse[m]["east"])
    assert doc["flights"] == doc["run"]["test_flights"] and doc["orbits"] > doc["flights"]
    assert "bash benchmarks/loiter_cnn.sh" in doc["run"]["command"]
    for m, comp in doc["bootstrap"]["cnn_vs_best"].items():
        assert m in ("trim_cnn", "windowed_cnn")
        for name, c in comp.items():
            lo, hi = c["interval_95_mps"]
            assert lo <= hi
            expect = "wins" if hi < 0 else "loses" if lo > 0 else "no evidence of a difference"
            assert c["verdict"] == expect, (m, name)
            ref = rmse[c["against"]][name]
            assert c["minus_best_mps"] == pytest.approx(rmse[m][name] - ref, abs=1e-9)
