"""Distribution shift of the CNN's inputs: per-input two-sample KS tests and a domain
classifier telling B's rows from A's.

KS: `scipy.stats.ks_2samp` per input, Bonferroni over the 8 inputs. Classifier:
scikit-learn `HistGradientBoostingClassifier` and logistic regression on standardised
inputs, stratified k-fold cross-validated ROC AUC (0.5 = indistinguishable), a one-sided
Mann-Whitney p-value of the out-of-fold scores (Bonferroni over the classifiers) and
permutation importances (the drop of AUC when one input is shuffled: the input it blames).
Whether a significant result is also large enough to act on is `shift.verdict`'s call.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .sources import FEATURES, ShiftInputError, Source

__all__ = ["Rows", "KSFeature", "KSTests", "ClassifierResult", "DomainClassifier",
           "DistributionShift", "domain_rows", "ks_tests", "domain_classifier",
           "distribution_shift", "auc_label", "DEFAULT_CV_FOLDS", "DEFAULT_MAX_ROWS"]

DEFAULT_CV_FOLDS = 5
DEFAULT_MAX_ROWS = 20_000  # per source, for the classifier and KS


@dataclass
class Rows:
    """Which rows the distribution tests compare."""

    how: str
    n_a: int
    n_b: int
    max_rows_per_source: int


@dataclass
class KSFeature:
    statistic: float
    pvalue: float
    pvalue_bonferroni: float
    significant: bool


@dataclass
class KSTests:
    alpha: float
    correction: str
    per_feature: dict[str, KSFeature]
    significant: list[str]
    largest: str


@dataclass
class ClassifierResult:
    auc_mean: float
    auc_std: float
    auc_folds: list[float]
    auc_out_of_fold: float
    mannwhitney_pvalue: float
    permutation_importance_auc: dict[str, float]
    blamed: str


@dataclass
class DomainClassifier:
    """`auc`, `auc_std`, `blamed`: the headline classifier's (the best mean fold AUC);
    `pvalue`: its Mann-Whitney p-value, Bonferroni over the classifiers tried."""

    folds: int
    label_1: str
    classifiers: dict[str, ClassifierResult] = field(default_factory=dict)
    headline: str = ""
    auc: float = float("nan")
    auc_std: float = float("nan")
    pvalue: float = float("nan")
    blamed: str = ""


@dataclass
class DistributionShift:
    rows: Rows
    ks: KSTests
    classifier: DomainClassifier


def domain_rows(a: Source, b: Source, *, paired: bool, seed: int,
                max_rows: int = DEFAULT_MAX_ROWS) -> tuple[np.ndarray, np.ndarray, Rows]:
    """The rows the distribution tests compare: X_A, X_B and how they were chosen. Paired:
    the specs usable in both, split into two random halves (A's rows from one, B's from the
    other), so neither KS nor the classifier can exploit pairs. Unpaired: every usable row
    of each. At most `max_rows` per source."""
    rng = np.random.default_rng(seed)
    if paired:
        idx = np.flatnonzero(a.usable & b.usable)
        idx = idx[rng.permutation(idx.size)]
        half = idx.size // 2
        ia, ib = np.sort(idx[:half][:max_rows]), np.sort(idx[half:2 * half][:max_rows])
        how = "paired: specs usable in both, split into two random halves (A rows from one, B from the other)"
    else:
        ia, ib = np.flatnonzero(a.usable), np.flatnonzero(b.usable)
        if ia.size > max_rows:
            ia = np.sort(rng.choice(ia, max_rows, replace=False))
        if ib.size > max_rows:
            ib = np.sort(rng.choice(ib, max_rows, replace=False))
        how = "unpaired: every usable row of each source"
    if ia.size < 10 or ib.size < 10:
        raise ShiftInputError(f"too few usable rows to compare (A {ia.size}, B {ib.size}; need 10 each)")
    return a.x()[ia], b.x()[ib], Rows(how=how, n_a=int(ia.size), n_b=int(ib.size),
                                      max_rows_per_source=int(max_rows))


def ks_tests(xa: np.ndarray, xb: np.ndarray, alpha: float) -> KSTests:
    from scipy.stats import ks_2samp

    m = xa.shape[1]
    per = {}
    for j, c in enumerate(FEATURES):
        r = ks_2samp(xa[:, j], xb[:, j])
        p = float(r.pvalue)
        per[c] = KSFeature(statistic=float(r.statistic), pvalue=p, pvalue_bonferroni=min(1.0, p * m),
                           significant=bool(min(1.0, p * m) < alpha))
    return KSTests(alpha=alpha, correction=f"Bonferroni over {m} inputs", per_feature=per,
                   significant=[c for c in FEATURES if per[c].significant],
                   largest=max(FEATURES, key=lambda c: per[c].statistic))


def _classifiers(seed: int) -> dict[str, Any]:
    from sklearn.ensemble import HistGradientBoostingClassifier
    from sklearn.linear_model import LogisticRegression
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    return {
        "hist_gradient_boosting": HistGradientBoostingClassifier(random_state=seed),
        "logistic_regression": make_pipeline(StandardScaler(), LogisticRegression(max_iter=2000)),
    }


def domain_classifier(xa: np.ndarray, xb: np.ndarray, *, seed: int, folds: int = DEFAULT_CV_FOLDS,
                      importance_repeats: int = 3, threads: int = 1) -> DomainClassifier:
    """Cross-validated ROC AUC of classifiers telling B (label 1) from A (label 0), a
    Mann-Whitney p-value of the out-of-fold scores, and permutation importances (mean drop
    of fold AUC when one input is shuffled in the test fold). `threads`: OpenMP / BLAS
    threads of scikit-learn (the results do not depend on it; on a busy machine more
    threads than free cores spin and cost several times the CPU). The estimators are imported
    before the limit is set: threadpoolctl limits only the runtimes already loaded, and
    scikit-learn's OpenMP runtime loads with them (imported inside the limit, the first
    classifier of a process ran one OpenMP thread per core: 22.6 s of CPU for one 1,300-row
    pair on a busy 2-core machine instead of 1.8 s)."""
    from threadpoolctl import threadpool_limits

    _classifiers(seed)   # scikit-learn's modules and its OpenMP runtime loaded before the limit
    with threadpool_limits(limits=threads):
        return _domain_classifier(xa, xb, seed=seed, folds=folds, importance_repeats=importance_repeats)


def _domain_classifier(xa: np.ndarray, xb: np.ndarray, *, seed: int, folds: int,
                       importance_repeats: int) -> DomainClassifier:
    from scipy.stats import mannwhitneyu
    from sklearn.base import clone
    from sklearn.inspection import permutation_importance
    from sklearn.metrics import roc_auc_score
    from sklearn.model_selection import StratifiedKFold

    x = np.vstack([xa, xb])
    y = np.concatenate([np.zeros(len(xa), dtype=int), np.ones(len(xb), dtype=int)])
    folds = int(max(2, min(folds, len(xa), len(xb))))
    cv = StratifiedKFold(n_splits=folds, shuffle=True, random_state=seed)
    out = DomainClassifier(folds=folds, label_1="B")
    for name, proto in _classifiers(seed).items():
        oof = np.zeros(len(y))
        aucs, imps = [], []
        for k, (tr, te) in enumerate(cv.split(x, y)):
            clf = clone(proto)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                clf.fit(x[tr], y[tr])
            s = clf.predict_proba(x[te])[:, 1]
            oof[te] = s
            aucs.append(float(roc_auc_score(y[te], s)))
            pi = permutation_importance(clf, x[te], y[te], scoring=_auc_scorer,
                                        n_repeats=importance_repeats, random_state=seed + k)
            imps.append(pi.importances_mean)
        imp = np.mean(imps, axis=0)
        out.classifiers[name] = ClassifierResult(
            auc_mean=float(np.mean(aucs)), auc_std=float(np.std(aucs)), auc_folds=aucs,
            auc_out_of_fold=float(roc_auc_score(y, oof)),
            mannwhitney_pvalue=float(mannwhitneyu(oof[y == 1], oof[y == 0], alternative="greater").pvalue),
            permutation_importance_auc={c: float(v) for c, v in zip(FEATURES, imp, strict=False)},
            blamed=FEATURES[int(np.argmax(imp))])
    best = max(out.classifiers, key=lambda n: out.classifiers[n].auc_mean)
    head = out.classifiers[best]
    out.headline, out.auc, out.auc_std, out.blamed = best, head.auc_mean, head.auc_std, head.blamed
    # the best of several classifiers: Bonferroni over them
    out.pvalue = min(1.0, head.mannwhitney_pvalue * len(out.classifiers))
    return out


def _roc_auc(y: np.ndarray, score: np.ndarray) -> float:
    """scikit-learn's ``roc_auc_score(y, score)`` for 0/1 labels of both classes, bit for bit
    (its ROC curve: thresholds at the distinct scores, collinear points dropped, (0, 0)
    prepended, the trapezoid rule), without its input checks, which cost ~5 ms a call on
    ~600 rows and a domain classifier makes 250 calls for its permutation importances
    (tests/test_shift_auc.py compares the two). The order within tied scores does not
    matter: the counts at each threshold are sums of whole tie blocks, exact in float."""
    from scipy.integrate import trapezoid

    order = np.argsort(score, kind="stable")[::-1]
    s, t = score[order], y[order].astype(np.float64)
    thr = np.r_[np.flatnonzero(np.diff(s)), s.size - 1]
    tps = np.cumsum(t)[thr]
    fps = 1 + thr.astype(np.float64) - tps
    if fps.size > 2:
        keep = np.flatnonzero(np.r_[True, np.logical_or(np.diff(fps, 2), np.diff(tps, 2)), True])
        fps, tps = fps[keep], tps[keep]
    fps, tps = np.r_[0.0, fps], np.r_[0.0, tps]
    return float(trapezoid(tps / tps[-1], fps / fps[-1]))


def _auc_scorer(estimator, x: np.ndarray, y: np.ndarray) -> float:
    """What scikit-learn's ``scoring="roc_auc"`` computes for a binary classifier (label 1
    positive): the ROC AUC of its decision function."""
    return _roc_auc(y, estimator.decision_function(x))


def distribution_shift(a: Source, b: Source, *, paired: bool, seed: int, alpha: float,
                       folds: int = DEFAULT_CV_FOLDS, max_rows: int = DEFAULT_MAX_ROWS,
                       threads: int = 1) -> tuple[DistributionShift, dict[str, np.ndarray]]:
    """The section, and the compared rows {"a": X_A, "b": X_B} (for the figures)."""
    xa, xb, rows = domain_rows(a, b, paired=paired, seed=seed, max_rows=max_rows)
    sec = DistributionShift(rows=rows, ks=ks_tests(xa, xb, alpha),
                            classifier=domain_classifier(xa, xb, seed=seed, folds=folds, threads=threads))
    return sec, {"a": xa, "b": xb}


def auc_label(auc: float) -> str:
    """Size of the separation (its significance is the classifier's p-value)."""
    if auc < 0.55:
        return "weak"
    if auc < 0.7:
        return "mild"
    if auc < 0.9:
        return "clear"
    return "near-perfect separation"
