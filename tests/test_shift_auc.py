"""The domain classifier's permutation-importance scorer (`shift.distribution._auc_scorer`)
is scikit-learn's ``scoring="roc_auc"`` without its input checks: the same float, bit for
bit, so the shift reports do not move.

Reference: scikit-learn itself (`sklearn.metrics.roc_auc_score`, `sklearn.metrics.get_scorer`),
compared exactly (==) on random labels and scores with and without ties, tiny and unbalanced
samples, and on the two classifiers the domain classifier fits. The check of the check: the
same AUC written as the Mann-Whitney U over n0 n1 (equal in exact arithmetic) is not equal
in float on some of the same draws, so == does see a change of formula.
"""

import numpy as np
from sklearn.metrics import get_scorer, roc_auc_score
from threadpoolctl import threadpool_limits

from shift.distribution import _auc_scorer, _classifiers, _roc_auc


def _draws(n_sets=300, seed=0):
    rng = np.random.default_rng(seed)
    for k in range(n_sets):
        n = int(rng.integers(2, 700))
        y = (rng.random(n) < rng.uniform(0.05, 0.95)).astype(int)
        y[0], y[-1] = 0, 1                       # both classes present
        s = rng.normal(size=n)
        if k % 3 == 1:
            s = np.round(s, 1)                   # ties
        elif k % 3 == 2:
            s = rng.integers(0, 4, n).astype(float)  # few distinct scores
        yield y, s


def _mann_whitney_auc(y, s):
    from scipy.stats import rankdata
    r = rankdata(s)
    n1, n0 = int(y.sum()), int((1 - y).sum())
    return float((r[y == 1].sum() - n1 * (n1 + 1) / 2) / (n1 * n0))


def test_roc_auc_equals_scikit_learns_bit_for_bit():
    for y, s in _draws():
        assert _roc_auc(y, s) == roc_auc_score(y, s), (y.size, int(y.sum()))


def test_the_comparison_sees_another_formula():
    differ = sum(_mann_whitney_auc(y, s) != roc_auc_score(y, s) for y, s in _draws(60))
    assert differ > 0
    # and they are the same AUC up to round-off
    assert all(abs(_mann_whitney_auc(y, s) - roc_auc_score(y, s)) < 1e-12 for y, s in _draws(60))


def test_scorer_equals_scikit_learns_roc_auc_on_the_domain_classifiers():
    rng = np.random.default_rng(3)
    x = rng.normal(size=(600, 8))
    y = (x[:, 2] + 0.8 * rng.normal(size=600) > 0).astype(int)
    ref = get_scorer("roc_auc")
    with threadpool_limits(limits=1):            # as domain_classifier runs them
        for name, clf in _classifiers(0).items():
            clf.fit(x[:400], y[:400])
            xt = x[400:].copy()
            for j in range(8):                   # as permutation_importance shuffles a column
                xt[:, j] = xt[rng.permutation(200), j]
                assert _auc_scorer(clf, xt, y[400:]) == ref(clf, xt, y[400:]), (name, j)
