"""wf-robustness end to end on tiny data (1 epoch): every section of the report is there and
consistent; RMSE is the hand formula; bad input is one line and exit 2."""

import json

import numpy as np
import pytest

from evaluation import robustness as rb
from wind_factory.factory import BuildConfig, build_dataset
from wind_factory.factory.aircraft import REPO_ROOT
from wind_factory.runner import InProcessRunner

RAND = str(REPO_ROOT / "aircraft" / "maraal" / "randomise.toml")
NEIGHBOUR = str(REPO_ROOT / "aircraft" / "maraal" / "neighbour.toml")
OUT_OF_SUPPORT = str(REPO_ROOT / "aircraft" / "maraal" / "out_of_support.toml")


@pytest.fixture(scope="module")
def paths(tmp_path_factory):
    d = tmp_path_factory.mktemp("rob")
    specs = {"train_randomised": dict(samples=120, backend="inhouse", randomise=RAND),
             "train_nominal": dict(samples=120, backend="inhouse"),
             "jsbsim_full": dict(samples=20, seed=2, backend="jsbsim", fidelity="full"),
             "held_out": dict(samples=60, seed=1, backend="inhouse", randomise=RAND),
             "neighbour": dict(samples=20, seed=3, backend="jsbsim", fidelity="full", randomise=NEIGHBOUR),
             "out_of_support": dict(samples=30, seed=4, backend="jsbsim", fidelity="full",
                                    randomise=OUT_OF_SUPPORT)}
    out = {}
    for role, kw in specs.items():
        out[role] = str(d / f"{role}.parquet")
        # solved in this process: the report, not the runners, is under test here (a pool
        # worker's start-up costs ~1 s of CPU a build; InProcessRunner gives a pool's rows:
        # tests/test_factory_build.py)
        build_dataset(BuildConfig(workers=1, chunk_size=60, **kw), out[role], progress=False,
                      runner=InProcessRunner())
    return out


@pytest.mark.slow
def test_report_sections(paths, tmp_path, capsys):
    out = tmp_path / "rep"
    args = [f"--{k.replace('_', '-')}={v}" for k, v in paths.items()]
    assert rb.main(args + ["--inputs", "paper", "--epochs", "1", "--out", str(out)]) == 0
    rep = json.loads((out / "report.json").read_text())
    assert {(s["model"], s["test"]) for s in rep["scores"]} == {
        (m, t) for m in rb.MODELS for t in ("in_domain", *rb.TESTS, "out_of_support")}
    # each goal's value is the ratio of the scores it names, and met says value <= target
    sc = {(s["model"], s["test"]): s["rmse_mps"]["all"] for s in rep["scores"]}
    full, ind = sc[("randomised", "jsbsim_full")], sc[("randomised", "in_domain")]
    expect = [full, full / ind, ind / sc[("nominal", "in_domain")]]
    assert [g["value"] for g in rep["goals"]] == pytest.approx(expect, rel=1e-12)
    assert [g["target"] for g in rep["goals"]] == [rb.GOAL_RMSE_MPS, rb.GOAL_RATIO_TO_IN_DOMAIN,
                                                   rb.GOAL_IN_DOMAIN_COST]
    met = [v <= g["target"] for v, g in zip(expect, rep["goals"], strict=True)]
    assert [g["met"] for g in rep["goals"]] == met
    # the held-out set draws every parameter of the file: one sensitivity row each, per model
    from wind_factory.model.airframe import load_airframe
    from wind_factory.randomise import load_randomise
    drawn = set(load_randomise(RAND, load_airframe("maraal")).paths)
    assert {s["parameter"] for s in rep["sensitivity"]} == drawn and len(rep["sensitivity"]) == 2 * len(drawn)
    assert {i["uses_throttle"] for i in rep["inversion"]} == {False, True}
    randomised = [d["randomise_sha256"] is not None for d in rep["datasets"]]
    assert randomised == [True, False, False, True, True, True]
    # in and out of support side by side: both CNNs and the inversion on the nominal model, with and
    # without noise; the nominal model is right on JSBSim full (the inversion to 1e-2 m/s noise-free,
    # README: 2.0e-3) and wrong out of support (measured on 72 such rows: 1.2 / 0.36 / 1.9 m/s)
    sup = rep["support"]
    assert {(s["test"], s["in_support"]) for s in sup} == {("jsbsim_full", True), ("neighbour", True),
                                                           ("out_of_support", False)}
    assert {(s["method"], s["noise"]) for s in sup if s["test"] == "out_of_support"} == {
        (m, n) for m in ("cnn randomised", "cnn nominal", "model inversion (nominal model)")
        for n in ("none", "typical")}
    inv = {(s["test"], s["noise"]): s for s in sup if s["method"].startswith("model inversion")}
    assert inv[("jsbsim_full", "none")]["rmse_mps"]["all"] < 1e-2
    in_support = inv[("jsbsim_full", "none")]["rmse_mps"]["all"]
    assert inv[("out_of_support", "none")]["rmse_mps"]["all"] > 10 * in_support
    assert "## In support and out of support" in (out / "report.md").read_text()
    md = (out / "report.md").read_text()
    assert "## Goals" in md and "propeller-fraction" in md
    # reuse of the runs; --strict exits 1 exactly when a goal is missed; --results: the small file
    res = tmp_path / "results.json"
    rc = rb.main(args + ["--inputs", "paper", "--epochs", "1", "--out", str(out), "--skip-training",
                         "--strict", "--results", str(res)])
    assert rc == (1 if not all(met) else 0)
    assert json.loads((out / "report.json").read_text())["scores"] == rep["scores"]
    small = json.loads(res.read_text())
    assert small["scores"] == rep["scores"] and small["goals"] == rep["goals"] and small["support"] == sup
    assert small["command"].startswith("python scripts/robustness.py") and small["epochs"] == [1]


def test_rmse_is_the_hand_formula():
    y = np.zeros((4, 3))
    p = np.array([[1.0, 0, 0], [1, 0, 0], [0, 2, 0], [0, 0, 0]])
    r = rb.rmse(y, p)
    assert r == {"north": np.sqrt(0.5), "east": 1.0, "down": 0.0, "all": np.sqrt(6 / 12)}


def _report_with(all_rmse: dict) -> rb.RobustnessReport:
    scores = [rb.Score(m, "paper", t, 10, {"north": v, "east": v, "down": v, "all": v})
              for (m, t), v in all_rmse.items()]
    return rb.RobustnessReport(datasets=[], runs=[], scores=scores, goals=[], sensitivity=[], inversion=[])


def test_goals_can_be_met_and_missed():
    """Hand-made scores on either side of each target: the goals read met, then missed."""
    good = rb.goals_for(_report_with({("randomised", "in_domain"): 0.30, ("randomised", "jsbsim_full"): 0.40,
                                      ("nominal", "in_domain"): 0.20}), "paper")
    assert [g.met for g in good] == [True, True, True]
    assert [g.value for g in good] == pytest.approx([0.40, 0.40 / 0.30, 1.5])
    bad = rb.goals_for(_report_with({("randomised", "in_domain"): 0.30, ("randomised", "jsbsim_full"): 0.60,
                                     ("nominal", "in_domain"): 0.10}), "paper")
    assert [g.met for g in bad] == [False, False, False]


def test_bad_input_one_line_exit_2(paths, tmp_path, capsys):
    args = [f"--{k.replace('_', '-')}={v}" for k, v in paths.items()]
    args[2] = f"--jsbsim-full={tmp_path / 'missing.parquet'}"
    assert rb.main(args + ["--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--jsbsim-full: no such file" in err[0]
    assert not (tmp_path / "x").exists()
