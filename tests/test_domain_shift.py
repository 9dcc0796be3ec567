"""wf-domain-shift: the checks must not flag two samples of one source, must flag (and
blame the right input for) a known injected shift, and must refuse bad input with exit 2.

Datasets: the in-house model (batched trims, a few thousand rows, seconds to build), built in
fixtures: a solver or factory that cannot build them is a failure, not a skip.
"""

import contextlib
import io
import multiprocessing
import subprocess
import sys
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import polars as pl
import pytest
from shift_data import build_inhouse, read_report, run_cli, with_throttle_gain

from shift.sources import FEATURES
from wind_factory import dataset as ds

ROOT = Path(__file__).resolve().parents[1]
N = 3000  # specs per dataset (~87 % trim on the in-house paper model)


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    d = tmp_path_factory.mktemp("shift")
    paths = {f"s{seed}": build_inhouse(d / f"s{seed}.parquet", samples=N, seed=seed) for seed in (0, 1)}
    df0, meta0 = ds.read_dataset(paths["s0"]), ds.read_metadata(paths["s0"])
    # a known shift: throttle gain 5 % high (same specs, same metadata)
    paths["thr"] = with_throttle_gain(paths["s0"], d / "s0_throttle105.parquet", 1.05)
    # same metadata, one spec changed
    paths["spec"] = d / "s0_spec_changed.parquet"
    ds.write_dataset(df0.with_columns(
        pl.when(pl.col("sample_id") == 7).then(pl.col("airspeed_mps") + 1.0)
        .otherwise(pl.col("airspeed_mps")).alias("airspeed_mps")), paths["spec"], meta0)
    # schema error: a column missing
    paths["noschema"] = d / "no_throttle.parquet"
    df0.drop("throttle").write_parquet(paths["noschema"])
    return paths


def _cli_runs(runs):
    """wf-domain-shift runs one after the other, in this process: (exit code, stdout, stderr)
    each, stderr as the tests' capsys sees it (warnings recorded, not printed). Module level:
    it runs in a pool process."""
    from shift import cli

    out = []
    for args in runs:
        so, se = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(so), contextlib.redirect_stderr(se), \
                warnings.catch_warnings(record=True):
            rc = cli.main([str(a) for a in args])
        out.append((rc, so.getvalue(), se.getvalue()))
    return out


@pytest.fixture(scope="module")
def trainings(data, tmp_path_factory):
    """The CNN-training runs of the cost tests, started on one spawned process when the
    first statistics test asks for this (each run is single-threaded, so they use the core
    the statistics tests leave); {test: (its folder, future of `_cli_runs`)}. The same
    command lines the tests ran in this process before; each test asserts on its own."""
    d = {k: tmp_path_factory.mktemp(k) for k in ("cost_table", "no_shift")}
    t = d["cost_table"]
    train = ["--epochs", "20", "--cv-folds", "2"]
    runs = {
        "cost_table": [
            ["--a", data["s0"], "--b", data["thr"], *train, "--out", t / "cost", "--fail-if-rmse-ratio-above",
             "1000"],
            ["--a", data["s0"], "--b", data["thr"], *train, "--no-figures", "--out", t / "cost2",
             "--fail-if-rmse-ratio-above", "1.0"],
            ["--a", data["s0"], "--b", data["thr"], "--epochs", "1", "--no-figures", "--cv-folds", "2",
             "--model", t / "cost" / "model_a.onnx", "--out", t / "cost3"]],
        "no_shift": [
            ["--a", data["s0"], "--b", data["s0"], "--epochs", "2", "--cv-folds", "2", "--no-figures",
             "--out", d["no_shift"] / "same", "--fail-if-rmse-ratio-above", "1.0"],
            ["--a", data["s0"], "--b", data["s1"], "--unpaired", "--epochs", "2", "--cv-folds", "2",
             "--no-figures", "--out", d["no_shift"] / "unpaired"]],
    }
    pool = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"))
    try:
        yield {k: (d[k], pool.submit(_cli_runs, r)) for k, r in runs.items()}
    finally:  # runs not started yet are dropped when no test of this run waited for them
        pool.shutdown(wait=True, cancel_futures=True)


# --------------------------------------------------------------------------- sanity

@pytest.mark.slow
def test_same_source_different_seeds_is_not_flagged(data, trainings, tmp_path, capsys):
    out = tmp_path / "null"
    rc, stdout, err = run_cli(capsys, "--a", data["s0"], "--b", data["s1"], "--unpaired",
                           "--skip-training", "--out", out, "--fail-if-auc-above", "0.57")
    assert rc == 0, err
    rep = read_report(out)
    clf, ks = rep["distribution"]["classifier"], rep["distribution"]["ks"]
    assert clf["auc"] < 0.57
    for name, c in clf["classifiers"].items():
        assert abs(c["auc_mean"] - 0.5) < 0.07, name
    assert clf["pvalue"] >= 0.05
    assert all(v["pvalue_bonferroni"] >= 0.05 for v in ks["per_feature"].values()), ks
    assert ks["significant"] == []
    assert rep["flags"]["shift_detected"] is False
    assert "no shift detected" in stdout
    assert rep["paired"] is False and rep["paired_differences"] is None and rep["convergence"] is None
    assert (out / "report.md").is_file() and (out / "fig_marginals.png").is_file()


@pytest.mark.slow
def test_injected_throttle_shift_is_flagged_and_blamed_paired(data, trainings, tmp_path, capsys):
    out = tmp_path / "thr"
    rc, stdout, err = run_cli(capsys, "--a", data["s0"], "--b", data["thr"], "--skip-training",
                           "--out", out)
    assert rc == 0, err
    rep = read_report(out)
    pdiff = rep["paired_differences"]
    feats = pdiff["features"]
    # B - A is exactly 0.05 x throttle, and nothing else moves
    a = ds.read_dataset(data["s0"]).filter(pl.col("converged"))
    assert feats["throttle"]["mean"] == pytest.approx(0.05 * a["throttle"].mean(), rel=1e-9)
    assert feats["throttle"]["max_abs"] == pytest.approx(0.05 * a["throttle"].max(), rel=1e-9)
    for f in FEATURES:
        if f != "throttle":
            assert feats[f]["max_abs"] == 0.0 and not feats[f]["shifted"], f
    assert pdiff["shifted"] == ["throttle"] and pdiff["blamed"] == "throttle"
    conv = rep["convergence"]
    assert conv["only_a"] == conv["only_b"] == 0 and conv["fraction_only_one"] == 0.0
    # the classifier sees it too, and blames throttle, but its AUC is below the minimum
    # effect (0.09 sigma of throttle): the paired test is what flags it
    clf = rep["distribution"]["classifier"]
    assert clf["pvalue"] < 0.05 and clf["blamed"] == "throttle" and clf["auc"] < 0.55
    fl = rep["flags"]
    assert fl["shift_detected"] and fl["blamed"] == "throttle" and fl["paired_shift"]
    assert not fl["distribution_shift"] and fl["distribution_blamed"] is None
    assert any(s.startswith("domain classifier") for s in fl["below_minimum_effect"])
    assert "SHIFT DETECTED" in stdout and "throttle" in stdout
    # spec inputs are equal by construction: the halves make them look alike
    ks = rep["distribution"]["ks"]["per_feature"]
    for f in ("airspeed_mps", "altitude_m", "gamma_rad"):
        assert not ks[f]["significant"]


@pytest.mark.slow
def test_injected_throttle_shift_unpaired_statistics_only_is_below_the_minimum_effect(data, trainings,
                                                                                      tmp_path, capsys):
    # unpaired and without the CNN only the marginals speak; a 5 % throttle gain moves
    # throttle by 0.09 sigma (KS D ~0.04, AUC ~0.53): significant perhaps, not material.
    # (With training the cost criterion flags it: tests/test_shift_verdict.py.)
    out = tmp_path / "thr_unpaired"
    rc, stdout, err = run_cli(capsys, "--a", data["s1"], "--b", data["thr"], "--unpaired", "--skip-training",
                           "--out", out, "--no-figures")
    assert rc == 0, err
    rep = read_report(out)
    fl = rep["flags"]
    assert not fl["shift_detected"] and not fl["distribution_shift"]
    assert rep["distribution"]["ks"]["per_feature"]["throttle"]["statistic"] < 0.1
    assert rep["distribution"]["classifier"]["auc"] < 0.55
    assert "no shift detected" in stdout


@pytest.mark.slow
def test_auc_gate_fails_on_a_large_shift(data, trainings, tmp_path, capsys):
    # throttle x 1.5 is far outside the spread the winds give it: AUC well above 0.5
    df = ds.read_dataset(data["s0"])
    big = tmp_path / "thr150.parquet"
    ds.write_dataset(df.with_columns(pl.col("throttle") * 1.5), big, ds.read_metadata(data["s0"]))
    rc, _, err = run_cli(capsys, "--a", data["s0"], "--b", big, "--skip-training", "--no-figures",
                      "--out", tmp_path / "big", "--fail-if-auc-above", "0.6")
    assert rc == 1
    assert err.count("\n") == 1 and "domain AUC" in err and "--fail-if-auc-above" in err
    rep = read_report(tmp_path / "big")
    assert rep["gates"]["auc"]["failed"] and rep["distribution"]["classifier"]["blamed"] == "throttle"
    assert rep["distribution"]["ks"]["significant"] == ["throttle"]


# --------------------------------------------------------------------------- cost

@pytest.mark.slow
def test_cost_table_attribution_and_ratio_gate(trainings):
    tmp_path, runs = trainings["cost_table"]
    (rc, stdout, err), gate, loaded = runs.result()
    out = tmp_path / "cost"
    assert rc == 0, err
    rep = read_report(out)
    cost = rep["cost"]
    for key in ("A->A", "A->B", "B->A", "B->B"):
        assert set(cost["rmse_mps"][key]) == {"all", "north", "east", "down"}
        assert all(np.isfinite(v) and v > 0 for v in cost["rmse_mps"][key].values())
    # the same specs in both test splits
    assert cost["n_test"]["A"] == cost["n_test"]["B"] > 0
    r = cost["rmse_mps"]
    assert cost["gate_ratio"] == pytest.approx(r["A->B"]["all"] / r["A->A"]["all"])
    assert cost["gate_ratio"] > 1.0  # a 5 % throttle error costs the A-trained model
    at = cost["attribution"]
    # setting throttle back to A's value gives A's rows exactly: it closes the whole gap
    assert at["blamed"] == "throttle"
    assert at["per_feature"]["throttle"]["closed_fraction"] == pytest.approx(1.0, abs=1e-9)
    for f in FEATURES:
        if f != "throttle":
            assert at["per_feature"][f]["identical"] and at["per_feature"][f]["closed_mps"]["all"] == 0
    assert rep["flags"]["cost_blamed"] == "throttle"
    assert (out / "model_a.onnx").is_file() and (out / "fig_cost.png").is_file()
    assert "RMSE all" in stdout

    # the ratio gate
    rc, _, err = gate
    assert rc == 1 and err.count("\n") == 1 and "RMSE ratio" in err
    # the same config gives the same numbers
    assert read_report(tmp_path / "cost2")["cost"]["rmse_mps"] == cost["rmse_mps"]

    # --model: the A-trained model exported above, evaluated on the same test split
    rc, _, err = loaded
    assert rc == 0, err
    c3 = read_report(tmp_path / "cost3")["cost"]
    assert c3["models"]["A"]["origin"].startswith("loaded from")
    assert c3["rmse_mps"]["A->A"]["all"] == pytest.approx(r["A->A"]["all"], rel=1e-4)
    assert c3["rmse_mps"]["A->B"]["all"] == pytest.approx(r["A->B"]["all"], rel=1e-4)
    assert any("split.json" in n for n in c3["notes"])


# --------------------------------------------------------------------------- bad input

def _one_line_error(err):
    assert err.count("\n") == 1 and err.startswith("wf-domain-shift: error:"), err


@pytest.mark.parametrize("case", ["missing", "schema", "seed", "spec_column", "ratio_without_training",
                                  "bad_threshold"])
def test_bad_input_exits_2_with_one_line(case, data, tmp_path, capsys):
    out = tmp_path / "bad"
    base = ["--out", out, "--skip-training", "--no-figures"]
    args = {
        "missing": ["--a", tmp_path / "nope.parquet", "--b", data["s0"]],
        "schema": ["--a", data["s0"], "--b", data["noschema"]],
        "seed": ["--a", data["s0"], "--b", data["s1"]],
        "spec_column": ["--a", data["s0"], "--b", data["spec"]],
        "ratio_without_training": ["--a", data["s0"], "--b", data["s0"], "--fail-if-rmse-ratio-above", "2"],
        "bad_threshold": ["--a", data["s0"], "--b", data["s0"], "--fail-if-auc-above", "1.5"],
    }[case]
    rc, _, err = run_cli(capsys, *args, *base)
    assert rc == 2
    _one_line_error(err)
    expect = {"missing": "nope.parquet", "schema": "throttle", "seed": "seed",
              "spec_column": "airspeed_mps", "ratio_without_training": "--skip-training",
              "bad_threshold": "--fail-if-auc-above"}[case]
    assert expect in err
    if case in ("seed", "spec_column"):
        assert "--unpaired" in err
    assert not (out / "report.json").exists()


def test_script_wrapper_help():
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "domain_shift.py"), "--help"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and "--fail-if-auc-above" in r.stdout and "--unpaired" in r.stdout


@pytest.mark.slow
def test_cost_of_no_shift_and_unpaired_cost(trainings):
    # one dataset against itself: the two models are the same, the gap is 0, nothing to blame
    tmp_path, runs = trainings["no_shift"]
    (rc, stdout, err), unpaired = runs.result()
    assert rc == 0, err
    rep = read_report(tmp_path / "same")
    assert rep["cost"]["gate_ratio"] == pytest.approx(1.0, abs=1e-12)
    at = rep["cost"]["attribution"]
    assert not at["attributable"] and at["blamed"] is None
    assert rep["paired_differences"]["shifted"] == [] and not rep["flags"]["shift_detected"]
    assert "nothing to attribute" in stdout
    # unpaired: each source split by its own ids, no attribution
    rc, _, err = unpaired
    assert rc == 0, err
    cost = read_report(tmp_path / "unpaired")["cost"]
    assert cost["attribution"] is None and cost["n_test"]["A"] > 0 and cost["n_test"]["B"] > 0
    assert all(np.isfinite(v) for v in cost["rmse_mps"]["A->B"].values())
