"""Is there a shift a user should act on? A test counts only when it is significant *and*
its effect reaches a documented minimum: a p-value alone grows significant with the sample
size for differences too small to matter (two same-distribution datasets of 1,500 in-house
trims, seeds 404 and 405, gave a throttle KS p = 5e-4 at D = 0.079 with a domain AUC of
0.524 and an RMSE ratio of 1.00: no shift, and the old verdict said SHIFT DETECTED).

The criteria (any one is a shift):

- **paired**: an input whose paired difference B - A is significant (Wilcoxon signed-rank,
  Bonferroni over the inputs) with a bulk rms >= `Thresholds.paired_sigma` sigma_A
  (`shift.paired.DEFAULT_MIN_EFFECT_SIGMA`, reasoning there);
- **KS**: an input whose two-sample KS test is significant (Bonferroni over the inputs)
  with D >= `ks_d`;
- **classifier**: the headline domain classifier significant (Mann-Whitney on its
  out-of-fold scores, Bonferroni over the classifiers) with a mean fold AUC >= `auc`;
- **cost** (when the CNN is trained): RMSE(A-model on B) / RMSE(A-model on A) >=
  `cost_ratio`, its errors on B significantly larger (`shift.cost.ratio_test`).

"SHIFT DETECTED" is one claim, so its false-alarm rate is held at `alpha`: each of the k
criteria that were computed is tested at alpha / k (Bonferroni). Without that, three or four
families each at alpha flag one pair of same-distribution datasets in ten on p-values
alone. The sections of the report keep their own per-family significance at alpha (what
the statistics say); the verdict is the stricter reading.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from .cost import Cost
from .distribution import DistributionShift, auc_label
from .paired import DEFAULT_MIN_EFFECT_SIGMA, PairedDifferences

__all__ = ["Thresholds", "Flags", "flags", "cost_criterion", "DEFAULT_ALPHA", "MIN_KS_D", "MIN_AUC",
           "MIN_COST_RATIO"]

DEFAULT_ALPHA = 0.05

#: KS D is the largest gap between the two empirical CDFs: D = 0.1 means 10 % of an input's
#: samples lie on the other side of some value than they would in A. For a normal input
#: that is a location shift of 0.25 sigma (D = 2 Phi(d / 2) - 1), just above Cohen's "small"
#: effect (d = 0.2, D = 0.08), or a 25 % change of its spread. The sample size decides which
#: half of the criterion binds: a Bonferroni-significant D over 8 inputs needs about
#: 1.8 sqrt(2 / n) for n rows per source, 0.18 at n = 200 (significance binds) and 0.07 at
#: n = 1,300 (this floor binds). On 20 pairs of same-distribution 1,500-trim datasets the
#: largest D over the 8 inputs was 0.036-0.079.
MIN_KS_D = 0.1

#: Mean fold ROC AUC of the headline classifier. A single input shifted by d sigma gives
#: AUC = Phi(d / sqrt 2): 0.556 at Cohen's small effect d = 0.2. 0.55 is also where
#: `auc_label` stops calling a separation "weak". The AUC's standard error is
#: ~sqrt((n_a + n_b + 1) / (12 n_a n_b)): 0.011 at 1,300 rows a side (0.55 is 4.4 of them
#: above 0.5, so the floor binds), 0.029 at 200 (the significance binds). On 20 pairs of
#: same-distribution 1,500-trim datasets the AUC was 0.490-0.539, and the Mann-Whitney
#: p-value of the out-of-fold scores fell below 0.002 twice: it is not well calibrated
#: (the folds' models are not one scorer), one more reason not to read it alone.
MIN_AUC = 0.55

#: RMSE(A-model on B) / RMSE(A-model on A): a CNN trained on A that is 10 % worse on B has
#: lost accuracy a user notices; a 5 % throttle gain error costs the CNN 15-43 % (ratio
#: 1.15-1.43 over 20 pairs of 1,500-trim datasets, 100 epochs). The floor is what matters,
#: not the noise: with the ~195 test rows a 1,500-trim dataset leaves per side, ratios on
#: same-distribution data spread with a standard deviation of ~0.06 (0.91-1.17 over 20
#: pairs), which the rank test's significance, not this floor, has to absorb.
MIN_COST_RATIO = 1.1


@dataclass(frozen=True)
class Thresholds:
    alpha: float = DEFAULT_ALPHA
    paired_sigma: float = DEFAULT_MIN_EFFECT_SIGMA
    ks_d: float = MIN_KS_D
    auc: float = MIN_AUC
    cost_ratio: float = MIN_COST_RATIO


@dataclass
class Flags:
    """The verdict. `criteria`: how many were computed (each tested at `alpha_per_criterion`
    = alpha / criteria). `*_shift`: that criterion holds (significant and material; None
    when it was not computed). `below_minimum_effect`: tests that were significant at
    `alpha_per_criterion` but whose effect is below the floor (said, not counted)."""

    thresholds: Thresholds
    criteria: int
    alpha_per_criterion: float
    distribution_shift: bool
    distribution_blamed: str | None
    auc: float
    auc_label: str
    classifier_shift: bool
    ks_shifted_inputs: list[str]
    paired_shift: bool | None = None
    paired_shifted_inputs: list[str] | None = None
    paired_blamed: str | None = None
    cost_shift: bool | None = None
    cost_blamed: str | None = None
    below_minimum_effect: list[str] = field(default_factory=list)
    shift_detected: bool = False
    blamed: str | None = None


def _finite(v: float | None) -> bool:
    return v is not None and math.isfinite(v)


def cost_criterion(ratio: float, pvalue: float, th: Thresholds, alpha: float | None = None) -> bool:
    """The A-trained model is worse on B than on A by at least the floor, significantly
    (at `alpha`, default the thresholds' own)."""
    a = th.alpha if alpha is None else alpha
    return bool(_finite(pvalue) and pvalue < a and _finite(ratio) and ratio >= th.cost_ratio)


def _paired(paired: PairedDifferences, th: Thresholds, alpha: float, out: "Flags") -> None:
    sig = [c for c, s in paired.features.items()
           if s.wilcoxon_pvalue_bonferroni is not None and s.wilcoxon_pvalue_bonferroni < alpha]
    shifted = [c for c in sig if _finite(paired.features[c].bulk_rms_over_std_a)
               and paired.features[c].bulk_rms_over_std_a >= th.paired_sigma]
    out.below_minimum_effect += [f"paired {c} at bulk rms {paired.features[c].bulk_rms_over_std_a:.2g} "
                                 f"sigma_A < {th.paired_sigma}" for c in sig if c not in shifted]
    out.paired_shift = bool(shifted)
    out.paired_shifted_inputs = shifted
    out.paired_blamed = (max(shifted, key=lambda c: paired.features[c].bulk_rms_over_std_a) if shifted
                         else None)


def flags(dist: DistributionShift, paired: PairedDifferences | None, cost: Cost | None,
          th: Thresholds = Thresholds()) -> Flags:
    """Which criteria hold (see the module docstring), and which input is most to blame:
    the paired test's, else the attribution's, else the distribution tests'."""
    k = 2 + (paired is not None) + (cost is not None)
    a = th.alpha / k
    clf, ks = dist.classifier, dist.ks
    small: list[str] = []
    clf_sig = clf.pvalue < a
    clf_shift = bool(clf_sig and clf.auc >= th.auc)
    if clf_sig and not clf_shift:
        small.append(f"domain classifier p = {clf.pvalue:.2g} at AUC {clf.auc:.3f} < {th.auc}")
    ks_sig = [c for c, r in ks.per_feature.items() if r.pvalue_bonferroni < a]
    ks_shift = [c for c in ks_sig if ks.per_feature[c].statistic >= th.ks_d]
    small += [f"KS {c} p = {ks.per_feature[c].pvalue_bonferroni:.2g} (Bonferroni) at D "
              f"{ks.per_feature[c].statistic:.3f} < {th.ks_d}" for c in ks_sig if c not in ks_shift]
    if clf_shift:
        d_blamed = clf.blamed
    elif ks_shift:
        d_blamed = max(ks_shift, key=lambda c: ks.per_feature[c].statistic)
    else:
        d_blamed = None
    out = Flags(thresholds=th, criteria=k, alpha_per_criterion=a,
                distribution_shift=bool(clf_shift or ks_shift), distribution_blamed=d_blamed, auc=clf.auc,
                auc_label=auc_label(clf.auc), classifier_shift=clf_shift, ks_shifted_inputs=ks_shift,
                below_minimum_effect=small)
    if paired is not None:
        _paired(paired, th, a, out)
    if cost is not None:
        t = cost.gate_ratio_test
        out.cost_shift = cost_criterion(cost.gate_ratio, t.pvalue, th, a)
        if _finite(t.pvalue) and t.pvalue < a and not out.cost_shift:
            small.append(f"RMSE ratio {cost.gate_ratio:.3f} < {th.cost_ratio} (p = {t.pvalue:.2g})")
        if cost.attribution is not None and cost.attribution.blamed:
            out.cost_blamed = cost.attribution.blamed
    out.shift_detected = bool(out.distribution_shift or out.paired_shift or out.cost_shift)
    out.blamed = next((b for b in (out.paired_blamed, out.cost_blamed, d_blamed) if b), None)
    return out
