"""``wf-evaluate-estimators`` (evaluation.report): the report's shape, its agreement with the
training run's own metrics on the same noisy draw, the exact methods at noise scale 0,
figures, and one-line errors (exit code 2)."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import polars as pl
import pytest

from cnn.train import main as train_main
from evaluation.report import METHODS, main
from wind_factory import dataset as ds
from wind_factory.factory.sampling import SamplingConfig, sample_specs
from wind_factory.trim import make_solver

REPO = Path(__file__).resolve().parents[1]


def crab_trims(*, seed: int, n: int):
    """In-house (paper level, batched) crab trims of the factory's sampling, samples 0..n-1 of
    ``seed``, as dataset rows."""
    specs = sample_specs(SamplingConfig(track_mode="uniform", lateral="crab"), seed, range(n))
    rows = []
    for i, r in enumerate(make_solver(backend="inhouse", method="batched").solve_many(specs)):
        row = r.as_row()
        row.update(sample_id=i, aircraft="maraal", backend="inhouse", fidelity="paper")
        rows.append(row)
    return ds.frame_from_rows(rows)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    root = tmp_path_factory.mktemp("evaluate")
    data = root / "trims.parquet"
    crab_trims(seed=2, n=1500).write_parquet(data)
    out = root / "run"
    assert train_main(["--data", str(data), "--out", str(out), "--epochs", "2", "--no-progress",
                       "--no-figures", "--inputs", "autopilot", "--noise", "typical",
                       "--noise-seed", "5"]) == 0
    rep = root / "report"
    assert main(["--data", str(data), "--model", str(out / "model.onnx"), "--noise", "typical",
                 "--noise-scale", "0", "1", "--noise-seed", "5", "--out", str(rep)]) == 0
    return data, out, rep


@pytest.mark.slow
def test_report_shape_and_figures(run):
    _, _, rep = run
    r = json.loads((rep / "report.json").read_text())
    assert r["noise"] == "typical"
    got = {(x["method"], x["noise_scale"]) for x in r["results"]}
    assert got == {(m, s) for m in METHODS for s in (0.0, 1.0)}
    for x in r["results"]:
        assert set(x["rmse_mps"]) == set(x["mae_mps"]) == {"north", "east", "down", "all"}
        assert all(x["rmse_mps"][c] >= x["mae_mps"][c] for c in x["rmse_mps"])
    assert [f["noise_scale"] for f in r["floor"]] == [0.0, 1.0]
    assert r["floor"][0]["rmse_mps"]["down"] == 0.0 and r["floor"][1]["rmse_mps"]["down"] > 0.05
    for name in ("report.md", "rmse_vs_noise_scale.png", "error_vs_heading.png"):
        assert (rep / name).stat().st_size > 100


def test_exact_methods_at_scale_zero_and_agreement_with_the_run(run):
    """At scale 0 the inversion and the ideal triangle return the trimmed wind; at scale 1
    with the run's noise seed the test draw is the one wf-train-cnn evaluated on, so the
    CNN's and the triangle's RMSE must equal metrics.json's; the floor is the inversion's
    Monte-Carlo RMSE to first order."""
    _, out, rep = run
    r = json.loads((rep / "report.json").read_text())
    res = {(x["method"], x["noise_scale"]): x for x in r["results"]}
    for m in ("model_inversion", "wind_triangle_ideal"):
        assert res[(m, 0.0)]["rmse_mps"]["all"] < 1e-6
    metrics = json.loads((out / "metrics.json").read_text())
    for m, key in (("cnn", None), ("wind_triangle", "wind_triangle"), ("model_inversion", "model_inversion")):
        ref = metrics["test"] if key is None else metrics["baselines"][key]["test"]
        for c in ("north", "east", "down"):
            assert res[(m, 1.0)]["rmse_mps"][c] == pytest.approx(ref["rmse_mps"][c], rel=1e-6,
                                                                 abs=1e-6), (m, c)
    # the floor against an independent Monte-Carlo figure: the model inversion is the estimator
    # the first-order floor describes, and on these 196 test rows its measured RMSE agrees
    # within 20 % (RMSE sampling error ~5 % at n = 196, three of them, plus second-order
    # terms; measured at this commit: N/E/D floor 0.409/0.410/0.146, inversion 0.369/0.405/0.155)
    for c in ("north", "east", "down"):
        assert r["floor"][1]["rmse_mps"][c] == pytest.approx(res[("model_inversion", 1.0)]["rmse_mps"][c],
                                                             rel=0.2), c


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0], err
    return err[0]


def test_bad_input_is_one_line_exit_2(run, tmp_path, capsys):
    data, out, _ = run
    base = ["--model", str(out / "model.onnx"), "--out", str(tmp_path / "rep")]
    assert main(["--data", str(data), "--noise", "typcal", *base]) == 2
    assert "unknown noise profile 'typcal'" in _one_line(capsys)
    lacking = tmp_path / "lacking.parquet"
    pl.read_parquet(data).drop("throttle").write_parquet(lacking)
    assert main(["--data", str(lacking), *base]) == 2
    assert "throttle" in _one_line(capsys)
    assert main(["--data", str(data), "--split", str(tmp_path / "none.json"), *base]) == 2
    assert "no split file" in _one_line(capsys)
    assert main(["--data", str(data), "--noise-scale", "-1", *base]) == 2
    assert "--noise-scale" in _one_line(capsys)
    assert not (tmp_path / "rep").exists()


def test_script_wrapper_exit_code(tmp_path):
    proc = subprocess.run([sys.executable, str(REPO / "scripts" / "evaluate_estimators.py"), "--data",
                           str(tmp_path / "missing.parquet"), "--model", str(tmp_path / "m.onnx"), "--out",
                           str(tmp_path / "r")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1


def test_goal_table_classifies_and_can_say_missed(run, tmp_path):
    from evaluation.goals import check

    _, _, rep = run
    lines = check(rep / "report.json")      # autopilot trained under typical noise: goal 2 lines
    assert len(lines) == 4 and all(line.startswith(("- goal 2 MET", "- goal 2 MISSED")) for line in lines)
    r = json.loads((rep / "report.json").read_text())
    for x in r["results"]:                   # a CNN ten times worse than the triangle must miss
        if x["method"] == "cnn":
            x["rmse_mps"] = {k: 10 * v for k, v in next(
                y for y in r["results"]
                if y["method"] == "wind_triangle" and y["noise_scale"] == x["noise_scale"]
            )["rmse_mps"].items()}
    p = tmp_path / "bad" / "report.json"
    p.parent.mkdir()
    p.write_text(json.dumps(r))
    assert all("MISSED" in line for line in check(p))
    # --strict: exit 1 on a missed goal (after writing the table), 0 when every goal is met
    from evaluation.goals import main as goals_main

    out = tmp_path / "goals.json"
    assert goals_main([str(p), "--json", str(out)]) == 0
    assert goals_main([str(p), "--strict", "--json", str(out)]) == 1
    table = json.loads(out.read_text())
    assert [g["met"] for g in table["lines"]] == [False] * 4 and table["reports"][0]["report"] == "bad"
    floor = {f["noise_scale"]: f["rmse_mps"] for f in r["floor"]}
    tri = {x["noise_scale"]: x["rmse_mps"] for x in r["results"] if x["method"] == "wind_triangle"}
    for x in r["results"]:                   # a CNN at half the floor and a quarter of the triangle meets all
        if x["method"] == "cnn" and x["noise_scale"] in floor:
            s = x["noise_scale"]
            x["rmse_mps"] = {k: min(0.5 * floor[s][k], 0.25 * tri[s][k]) for k in floor[s]}
    good = tmp_path / "good" / "report.json"
    good.parent.mkdir()
    good.write_text(json.dumps(r))
    assert goals_main([str(good), "--strict"]) == 0 and all("MET" in line for line in check(good))


def _rows_scored(rep_dir: Path) -> tuple[dict, dict]:
    r = json.loads((rep_dir / "report.json").read_text())
    return r["data"]["rows_scored"], {(x["method"], x["noise_scale"]): x for x in r["results"]}


def test_training_data_scores_the_split_test_rows(run):
    """On the data the run trained on (its content hash matches) only the split's test ids
    are scored, as many as wf-train-cnn tested on."""
    _, out, rep = run
    rows, _ = _rows_scored(rep)
    metrics = json.loads((out / "metrics.json").read_text())
    assert rows["held_out"] is False and rows["which"] == "the split's test ids"
    assert rows["n"] == metrics["n_test"] and "training data" in rows["reason"]
    assert metrics["data"]["content_sha256"] in json.dumps(metrics)


def test_held_out_data_scores_every_row(run, tmp_path):
    """Another dataset (other seed, same sample_ids 0..299: the old rule scored only the
    ids that happen to be test ids) is held out: every converged row is scored, and the
    CNN's noise-free RMSE equals the exported model's on all of them (computed here
    independently, 1e-9); the baselines fitted on training rows are unavailable."""
    from cnn.export import load_exported

    _, out, _ = run
    other = tmp_path / "other.parquet"
    frame = crab_trims(seed=3, n=300)
    frame.write_parquet(other)
    rep = tmp_path / "rep"
    assert main(["--data", str(other), "--model", str(out / "model.onnx"), "--noise", "typical",
                 "--noise-scale", "0", "--out", str(rep)]) == 0
    scored, res = _rows_scored(rep)
    ok = frame.filter(pl.col("converged"))
    assert scored["held_out"] is True and scored["which"] == "all rows" and scored["n"] == ok.height
    assert "not the run's training data" in scored["reason"]
    em = load_exported(out / "model.onnx")
    pred = em.predict(ok.select(em.input_columns).to_numpy().astype(np.float32)).astype(float)
    err = pred - ok.select(["wind_n_mps", "wind_e_mps", "wind_d_mps"]).to_numpy()
    down = float(np.sqrt(np.mean(err[:, 2] ** 2)))
    assert res[("cnn", 0.0)]["rmse_mps"]["down"] == pytest.approx(down, rel=1e-9)
    r = json.loads((rep / "report.json").read_text())
    assert {"ols", "train_mean"} <= set(r["unavailable"]) and ("ols", 0.0) not in res
    assert "all rows" in (rep / "report.md").read_text()


def test_all_rows_flag_on_the_training_data(run, tmp_path):
    data, out, _ = run
    rep = tmp_path / "rep"
    assert main(["--data", str(data), "--model", str(out / "model.onnx"), "--noise", "typical",
                 "--noise-scale", "0", "--all-rows", "--out", str(rep)]) == 0
    scored, _ = _rows_scored(rep)
    n_ok = pl.read_parquet(data).filter(pl.col("converged")).height
    assert scored["held_out"] is True and scored["n"] == n_ok and scored["reason"].startswith("--all-rows")


@pytest.mark.slow
def test_same_draws_leave_the_training_samples_out(tmp_path):
    """A larger dataset of the same seed and ranges holds the training samples under the same
    sample_ids (sample i depends only on seed and i): its hash differs, and the rows of the
    run's training and validation ids are left out, exactly those."""
    from wind_factory.factory import BuildConfig, build_dataset
    from wind_factory.runner import InProcessRunner

    small, big = tmp_path / "small.parquet", tmp_path / "big.parquet"
    for path, n in ((small, 200), (big, 260)):
        cfg = BuildConfig(workers=1, samples=n, backend="inhouse", sampling={"lateral": "crab"})
        # in this process: no worker start-up (~1 s of CPU a build), a pool's rows
        build_dataset(cfg, path, progress=False, runner=InProcessRunner())
    out = tmp_path / "run"
    assert train_main(["--data", str(small), "--out", str(out), "--epochs", "1", "--no-progress",
                       "--no-figures", "--inputs", "autopilot"]) == 0
    rep = tmp_path / "rep"
    assert main(["--data", str(big), "--model", str(out / "model.onnx"), "--noise", "none",
                 "--noise-scale", "0", "--out", str(rep)]) == 0
    scored, _ = _rows_scored(rep)
    split = json.loads((out / "split.json").read_text())
    seen = set(split["train"]) | set(split["val"])
    ids = pl.read_parquet(big).filter(pl.col("converged"))["sample_id"].to_list()
    assert scored["held_out"] is True and scored["which"].startswith("all rows less")
    assert scored["n"] == sum(i not in seen for i in ids) and scored["n"] < len(ids)
