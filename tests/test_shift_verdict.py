"""The domain-shift verdict (issue 10 items 7 and 8): a test counts only when it is
significant *and* its effect reaches the documented minimum (shift/verdict.py), and
``--fail-if-shifted`` exits 1 exactly when the verdict is a shift.

References, independent of the code under test:
- the report that started it: two same-distribution in-house datasets (paper level, seeds
  404 and 405, 1,500 samples each, ``--unpaired``) showed a throttle KS p = 5e-4 at D = 0.079,
  AUC 0.524 and an RMSE ratio of 1.00, and the old verdict said SHIFT;
- datasets of one spec distribution (seeds 404 to 443, same sampling): at most one pair in
  20 may be flagged (today's verdict, p-values only, flags 3 of these 20);
- a known injected error: every throttle 5 % high (B = 1.05 A on the same specs), which
  the AUC alone does not see (AUC ~0.53) and which costs the CNN ~30 % of its RMSE.
"""

import contextlib
import io
import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest
from shift_data import build_inhouse, read_report, run_cli, with_throttle_gain

from shift import cli
from shift.cost import ratio_test
from shift.distribution import ClassifierResult, DistributionShift, DomainClassifier, KSFeature, KSTests, Rows
from shift.sources import FEATURES, load_source
from shift.verdict import MIN_AUC, MIN_COST_RATIO, MIN_KS_D, Thresholds, cost_criterion, flags

N = 1500
EPOCHS = 50  # half the default: a CNN a 5 % throttle error visibly costs (ratio ~1.1-1.3), in seconds
PAIRS = 20


@pytest.fixture(scope="module")
def seeds(tmp_path_factory):
    """Same-distribution datasets: seeds 404 .. 404 + 2 PAIRS - 1, the reported two first."""
    d = tmp_path_factory.mktemp("seeds")
    return {s: build_inhouse(d / f"s{s}.parquet", samples=N, seed=s) for s in range(404, 404 + 2 * PAIRS)}


@pytest.fixture(scope="module")
def sets(seeds, tmp_path_factory):
    d = tmp_path_factory.mktemp("verdict")
    return {404: seeds[404], 405: seeds[405],
            "404x1.05": with_throttle_gain(seeds[404], d / "s404_thr105.parquet", 1.05)}


def _pair_statistics(a_path, b_path, out):
    """One pair through the pipeline (`cli.run` without training): (verdict says shift, its
    below-minimum notes). Module level: it runs in a pool process."""
    rep, _ = cli.run(a_path, b_path, cli.ShiftOptions(out=out, paired=False, skip_training=True,
                                                      figures=False))
    return bool(rep.flags.shift_detected), list(rep.flags.below_minimum_effect)


@pytest.fixture(scope="module")
def pair_statistics(seeds, tmp_path_factory):
    """The statistics of the 20 same-distribution pairs (`_pair_statistics`, each
    single-threaded), futures in pair order, on two spawned processes started before the
    reported pair's CNN trains (`null_run`, single-threaded): they use the core it leaves,
    there and in the module's other trainings."""
    d = tmp_path_factory.mktemp("pairs")
    pool = ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("spawn"))
    try:
        yield [pool.submit(_pair_statistics, seeds[404 + 2 * k], seeds[405 + 2 * k], d / f"p{k}")
               for k in range(PAIRS)]
    finally:  # pairs not started yet are dropped when no test of this run waited for them
        pool.shutdown(wait=True, cancel_futures=True)


@pytest.fixture(scope="module")
def null_run(sets, pair_statistics, tmp_path_factory):
    """The reported pair through the command line, with training and the verdict gate (after
    `pair_statistics` started: they run beside it)."""
    out = tmp_path_factory.mktemp("null_run")
    so, se = io.StringIO(), io.StringIO()  # capsys is function-scoped: capture by hand
    with contextlib.redirect_stdout(so), contextlib.redirect_stderr(se):
        rc = cli.main([str(a) for a in ("--a", sets[404], "--b", sets[405], "--unpaired", "--epochs", EPOCHS,
                                        "--no-figures", "--fail-if-shifted", "--out", out)])
    return rc, so.getvalue(), se.getvalue(), out


# --------------------------------------------------------------------------- item 7

@pytest.mark.slow
def test_the_reported_pair_is_significant_but_not_a_shift(null_run):
    rc, stdout, err, out = null_run
    assert rc == 0, err  # --fail-if-shifted passes: no shift
    rep = read_report(out)
    ks = rep["distribution"]["ks"]["per_feature"]["throttle"]
    # the observation of the report, reproduced: significant, small
    assert ks["pvalue"] == pytest.approx(5e-4, rel=0.1) and ks["significant"]
    assert ks["statistic"] == pytest.approx(0.079, abs=0.001) and ks["statistic"] < MIN_KS_D
    assert rep["distribution"]["classifier"]["auc"] == pytest.approx(0.524, abs=0.001)
    assert abs(rep["cost"]["gate_ratio"] - 1.0) < MIN_COST_RATIO - 1.0
    fl = rep["flags"]
    assert fl["shift_detected"] is False and fl["distribution_shift"] is False
    assert fl["cost_shift"] is False and fl["ks_shifted_inputs"] == []
    assert any("KS throttle" in s for s in fl["below_minimum_effect"])
    assert "verdict: no shift detected (significant but below the minimum effect" in stdout
    assert rep["gates"]["shifted"]["failed"] is False


def _ratio_flag(model, a_path, b_path, gain=1.0):
    """The cost criterion for one pair: the A-trained model's RMSE ratio on the two test
    splits (drawn as the command draws them), B's throttle times `gain`."""
    from cnn.data import split_by_sample_id

    se = []
    for path, g in ((a_path, 1.0), (b_path, gain)):
        src = load_source(path, "A")
        ids = src.ids[src.usable]
        test = split_by_sample_id(ids, seed=0).masks(ids)[2]
        x, y = src.x(src.usable)[test], src.y(src.usable)[test]
        x[:, FEATURES.index("throttle")] *= g
        se.append(np.mean((np.asarray(model.predict(x), dtype=np.float64) - y) ** 2, axis=1))
    t = ratio_test(se[0], se[1], paired=False, seed=0)
    th = Thresholds()
    return cost_criterion(t.ratio, t.pvalue, th, th.alpha / 3), t  # 3 criteria: KS, classifier, cost


@pytest.mark.slow
def test_five_percent_throttle_gain_is_a_shift_the_auc_gate_misses(sets, tmp_path, capsys):
    a, b = sets[404], sets["404x1.05"]
    base = ["--a", a, "--b", b, "--skip-training", "--no-figures"]
    # the AUC alone does not see it
    rc, _, err = run_cli(capsys, *base, "--out", tmp_path / "auc", "--fail-if-auc-above", MIN_AUC)
    assert rc == 0, err
    rep = read_report(tmp_path / "auc")
    assert rep["distribution"]["classifier"]["auc"] < MIN_AUC
    # the verdict does (the paired test), and so does the gate on it
    assert rep["flags"]["shift_detected"] and rep["flags"]["paired_shifted_inputs"] == ["throttle"]
    rc, stdout, err = run_cli(capsys, *base, "--out", tmp_path / "gate", "--fail-if-shifted")
    assert rc == 1
    assert err.count("\n") == 1 and "--fail-if-shifted" in err and "throttle" in err, err
    assert "verdict: SHIFT DETECTED (paired differences in throttle" in stdout
    assert read_report(tmp_path / "gate")["gates"]["shifted"] == {
        "option": "--fail-if-shifted", "what": "verdict", "threshold": None, "value": True, "failed": True}


@pytest.mark.slow
def test_fail_if_shifted_on_the_cost_alone_unpaired(sets, null_run, tmp_path, capsys):
    """Unpaired, the 5 % throttle error is below every distribution floor (0.09 sigma of
    throttle); the CNN trained on A pays for it, and the gate trips on that."""
    thr405 = with_throttle_gain(sets[405], tmp_path / "s405_thr105.parquet", 1.05)
    rc, stdout, err = run_cli(capsys, "--a", sets[404], "--b", thr405, "--unpaired", "--epochs", EPOCHS,
                            "--no-figures", "--fail-if-shifted", "--out", tmp_path / "cost")
    assert rc == 1, err
    fl = read_report(tmp_path / "cost")["flags"]
    assert fl["cost_shift"] and not fl["distribution_shift"]
    assert "CNN cost (RMSE ratio" in stdout and "most to blame: not identified" in stdout


@pytest.mark.slow
def test_same_distribution_pairs_are_flagged_at_most_once_in_twenty(seeds, null_run, pair_statistics):
    """20 disjoint pairs of seeds (404, 405), (406, 407), ...: the statistics through the whole
    pipeline (KS, classifier, the verdict without training, so at alpha / 2 where a trained run
    would use alpha / 3), and the cost criterion with the CNN the reported pair trained on 404's
    train split (every other dataset is new to it, 404's test split too); a pair counts as
    flagged when either says shift (measured: none; today's verdict flags 3). The same pairs
    with B's throttle 5 % high: the cost criterion is the only one that can see that error
    without pairs, and with ~195 test rows a side and a 50-epoch CNN its power is well below 1
    (measured: 15 of 20); at least half must be flagged. (Last in this section: the pairs'
    statistics run in two processes beside the module's trainings, `pair_statistics`.)"""
    from cnn.export import load_exported

    model = load_exported(null_run[3] / "model_a.onnx")
    flagged, small, thr_flagged, ratios = [], 0, 0, []
    for k, statistics in enumerate(pair_statistics):
        shift_detected, below_minimum_effect = statistics.result()
        a, b = seeds[404 + 2 * k], seeds[405 + 2 * k]
        cost_flag, t = _ratio_flag(model, a, b)
        ratios.append(float(t.ratio))
        if shift_detected or cost_flag:
            flagged.append((k, below_minimum_effect, float(t.ratio)))
        small += bool(below_minimum_effect)
        thr_flagged += bool(_ratio_flag(model, a, b, gain=1.05)[0])
    assert len(flagged) <= 1, (flagged, ratios)
    assert small >= 1  # the floors are what keeps some of them unflagged (p-values alone flag them)
    assert thr_flagged >= PAIRS // 2, thr_flagged


# --------------------------------------------------------------------------- the rule itself

def _dist(ks_d=0.0, ks_p=1.0, auc=0.5, auc_p=1.0, alpha=0.05):
    per = {f: KSFeature(0.01, 1.0, 1.0, False) for f in FEATURES}
    per["throttle"] = KSFeature(ks_d, ks_p / 8, ks_p, ks_p < alpha)
    res = ClassifierResult(auc, 0.01, [auc], auc, auc_p, {f: 0.0 for f in FEATURES}, "throttle")
    clf = DomainClassifier(folds=5, label_1="B", classifiers={"lr": res}, headline="lr", auc=auc,
                           auc_std=0.01, pvalue=auc_p, blamed="throttle")
    ks = KSTests(alpha, "Bonferroni over 8 inputs", per, [c for c in FEATURES if per[c].significant],
                 "throttle")
    return DistributionShift(Rows("test", 1000, 1000, 20000), ks, clf)


@pytest.mark.parametrize("stats, shift", [
    (dict(ks_d=0.079, ks_p=0.004), False),     # the reported pair: significant, small
    (dict(ks_d=0.30, ks_p=0.2), False),        # large but not significant (few rows)
    (dict(ks_d=0.12, ks_p=1e-6), True),
    (dict(auc=0.53, auc_p=1e-3), False),       # the 5 % throttle error, unpaired
    (dict(auc=0.62, auc_p=0.3), False),
    (dict(auc=0.56, auc_p=1e-4), True),
])
def test_distribution_needs_significance_and_effect(stats, shift):
    fl = flags(_dist(**stats), None, None)
    assert fl.shift_detected is shift and fl.distribution_shift is shift
    assert bool(fl.below_minimum_effect) is (not shift
                                             and min(stats.get("ks_p", 1), stats.get("auc_p", 1)) < 0.05)


@pytest.mark.parametrize("ratio, p, shift", [(1.05, 1e-4, False), (1.30, 0.2, False), (1.12, 0.01, True)])
def test_cost_needs_significance_and_effect(ratio, p, shift):
    assert cost_criterion(ratio, p, Thresholds()) is shift


def test_ratio_test_is_calibrated_and_has_power():
    """Heavy-tailed errors (chi-square, 3 d.o.f., like the squared error of a 3-component
    wind) of one distribution on both sides: the one-sided rank test rejects at most about
    alpha of the time (exact in theory; bound 2 alpha for 100 draws); a true RMSE ratio of
    1.3 (what a 5 % throttle error costs the CNN) is found nearly always at 200 rows a
    side. Paired identical errors give ratio 1 exactly and p = 1; errors 1.21 x larger on
    every spec give ratio 1.1 exactly and a tiny p, and a bootstrap interval around 1.1."""
    rng = np.random.default_rng(1)
    null = [ratio_test(rng.chisquare(3, 200), rng.chisquare(3, 200), paired=False, seed=k,
                       resamples=500).pvalue < 0.05 for k in range(100)]
    alt = [ratio_test(rng.chisquare(3, 200), 1.3 ** 2 * rng.chisquare(3, 200), paired=False, seed=k,
                      resamples=500).pvalue < 0.05 for k in range(50)]
    assert np.mean(null) <= 0.10, np.mean(null)
    assert np.mean(alt) >= 0.9, np.mean(alt)
    e = rng.chisquare(3, 300)
    same = ratio_test(e, e.copy(), paired=True, seed=0)
    assert same.ratio == 1.0 and same.pvalue == 1.0
    scaled = ratio_test(e, 1.21 * e, paired=True, seed=0)
    assert scaled.ratio == pytest.approx(1.1) and scaled.pvalue < 1e-20
    assert scaled.ci95 == pytest.approx([1.1, 1.1])
