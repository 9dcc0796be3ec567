"""Paired differences B - A: the same specs trimmed by two sources, compared row by row.

Per CNN input (and per other trim state, which explain the inputs' differences): size and
spread of B - A, pairs far outside the bulk (usually another trim branch), the spec
variable the bulk follows (a linear fit on the standardised spec variables), and, for the
inputs, a Wilcoxon signed-rank test.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from .sources import FEATURES, Source

__all__ = ["DiffStats", "Drivers", "WorstPair", "ColumnDiff", "OutlierSpecs", "PairedDifferences",
           "paired_differences", "EXTRA_STATES", "DRIVERS", "DEFAULT_MIN_EFFECT_SIGMA"]

#: Trim states that are not CNN inputs, compared too (they explain the input differences).
EXTRA_STATES: tuple[str, ...] = ("alpha_rad", "beta_rad", "theta_rad", "phi_rad", "psi_rad",
                                 "v_b_mps", "w_b_mps", "ground_speed_mps")
#: Spec variables the paired differences are regressed on.
DRIVERS: tuple[str, ...] = ("airspeed_mps", "altitude_m", "gamma_rad", "wind_n_mps", "wind_e_mps",
                            "wind_d_mps")
#: An input's paired difference is material when its bulk rms reaches this many standard
#: deviations of the input in A. Paired differences carry no sampling noise (the same spec
#: on both sides), so the floor only has to sit above round-off: the in-house model and
#: JSBSim at the paper level agree to ~1e-9 relative (bulk rms ~1e-6 sigma), while a 5 %
#: throttle gain error is 0.1 sigma and costs the CNN ~30 % of its RMSE.
DEFAULT_MIN_EFFECT_SIGMA = 0.01


@dataclass
class DiffStats:
    """Summary of differences d = B - A; `std_a` is the column's spread in A."""

    n: int
    mean: float
    std: float
    max_abs: float
    p99_abs: float
    p01: float
    p99: float
    rms: float
    std_a: float
    mean_over_std_a: float
    rms_over_std_a: float

    @classmethod
    def of(cls, d: np.ndarray, a: np.ndarray) -> "DiffStats":
        ad = np.abs(d)
        sa = float(np.std(a, ddof=1)) if a.size > 1 else float("nan")
        rms = float(np.sqrt(np.mean(d * d)))
        return cls(n=int(d.size), mean=float(np.mean(d)),
                   std=float(np.std(d, ddof=1)) if d.size > 1 else float("nan"),
                   max_abs=float(ad.max()), p99_abs=float(np.percentile(ad, 99)),
                   p01=float(np.percentile(d, 1)), p99=float(np.percentile(d, 99)), rms=rms,
                   std_a=sa, mean_over_std_a=float(np.mean(d) / sa) if sa > 0 else float("nan"),
                   rms_over_std_a=rms / sa if sa > 0 else float("nan"))


@dataclass
class Drivers:
    """OLS of the differences on the standardised spec variables: coefficients in units of
    the difference per 1 sigma of the spec variable, intercept, R^2, the 3 largest."""

    r2: float | None
    intercept: float | None
    coef_per_sigma: dict[str, float] = field(default_factory=dict)
    top: list[str] | None = None
    n: int | None = None


@dataclass
class WorstPair:
    sample_id: int
    a: float
    b: float


@dataclass
class ColumnDiff(DiffStats):
    """One column's paired differences. `bulk` (the statistics without the outlier pairs)
    and `worst` are set when there are outliers; the Wilcoxon fields and `shifted` for the
    CNN inputs only."""

    n_outliers: int = 0
    worst: list[WorstPair] | None = None
    bulk: DiffStats | None = None
    drivers: Drivers | None = None
    wilcoxon_pvalue: float | None = None
    wilcoxon_pvalue_bonferroni: float | None = None
    bulk_rms_over_std_a: float | None = None
    shifted: bool | None = None

    @property
    def bulk_or_all(self) -> DiffStats:
        return self.bulk if self.bulk is not None else self


@dataclass
class OutlierSpecs:
    n: int
    sample_ids_first_50: list[int]


@dataclass
class PairedDifferences:
    n_both: int
    alpha: float
    min_effect_sigma: float
    features: dict[str, ColumnDiff] = field(default_factory=dict)
    other_states: dict[str, ColumnDiff] = field(default_factory=dict)
    shifted: list[str] = field(default_factory=list)
    blamed: str | None = None
    outlier_specs: OutlierSpecs | None = None


def _outliers(d: np.ndarray, std_a: float, k: float = 10.0) -> np.ndarray:
    """Pairs far outside the bulk of the differences: |d - median| > k x the robust sigma
    (1.4826 MAD) and > 1 % of the input's spread in A (so round-off is never an outlier).
    They are usually another trim branch, not a smooth model difference."""
    med = np.median(d)
    mad = 1.4826 * np.median(np.abs(d - med))
    floor = 0.01 * std_a if math.isfinite(std_a) and std_a > 0 else 0.0
    return (np.abs(d - med) > k * mad) & (np.abs(d - med) > floor)


def _drivers(d: np.ndarray, spec: np.ndarray, names: Sequence[str]) -> Drivers:
    sd = spec.std(0)
    keep = sd > 0
    if d.size < len(names) + 2 or np.std(d) == 0:
        return Drivers(r2=None, intercept=float(np.mean(d)) if d.size else None)
    z = (spec[:, keep] - spec[:, keep].mean(0)) / sd[keep]
    x = np.column_stack([np.ones(d.size), z])
    beta, *_ = np.linalg.lstsq(x, d, rcond=None)
    resid = d - x @ beta
    r2 = 1.0 - float(resid @ resid) / float(((d - d.mean()) ** 2).sum())
    kept = [n for n, k in zip(names, keep, strict=False) if k]
    coef = {n: float(c) for n, c in zip(kept, beta[1:], strict=True)}
    top = sorted(coef, key=lambda n: -abs(coef[n]))
    return Drivers(r2=r2, intercept=float(beta[0]), coef_per_sigma=coef, top=top[:3], n=int(d.size))


def _signed_rank_p(d: np.ndarray) -> float:
    """Two-sided Wilcoxon signed-rank p-value of d (1 when every difference is 0)."""
    from scipy.stats import wilcoxon

    if d.size == 0 or not np.any(d != 0):
        return 1.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return float(wilcoxon(d, zero_method="wilcox").pvalue)


def _column_diff(d: np.ndarray, va: np.ndarray, ids: np.ndarray, vb: np.ndarray,
                 spec: np.ndarray) -> tuple[ColumnDiff, np.ndarray]:
    """One column's statistics and the mask of its bulk (non-outlier) pairs."""
    st = DiffStats.of(d, va)
    bulk = ~_outliers(d, st.std_a)
    col = ColumnDiff(**vars(st), n_outliers=int((~bulk).sum()))
    if col.n_outliers:
        worst = np.argsort(-np.abs(d))[:5]
        col.worst = [WorstPair(int(ids[k]), float(va[k]), float(vb[k])) for k in worst]
        col.bulk = DiffStats.of(d[bulk], va[bulk])
    col.drivers = _drivers(d[bulk], spec[bulk], DRIVERS)
    return col, bulk


def paired_differences(a: Source, b: Source, *, alpha: float,
                       min_effect: float = DEFAULT_MIN_EFFECT_SIGMA) -> tuple[PairedDifferences, np.ndarray]:
    """B - A per column over specs both sources trimmed (usable in both). Per CNN input a
    Wilcoxon signed-rank test (Bonferroni over the inputs); an input is *shifted* when that
    test is significant and the bulk rms of B - A is at least `min_effect` sigma_A.
    Returns the section and the sample ids of the specs whose difference in some input is
    an outlier."""
    both = a.usable & b.usable
    out = PairedDifferences(n_both=int(both.sum()), alpha=alpha, min_effect_sigma=min_effect)
    if not both.any():
        return out, np.zeros(0, dtype=np.int64)
    spec = a.df.select(DRIVERS).to_numpy().astype(np.float64)[both]
    ids = a.ids[both]
    outlier_ids: set[int] = set()
    for group, cols in ((out.features, FEATURES), (out.other_states, EXTRA_STATES)):
        for c in cols:
            va, vb = a.column(c)[both], b.column(c)[both]
            ok = np.isfinite(va) & np.isfinite(vb)
            if not ok.any():
                continue
            d = vb[ok] - va[ok]
            if c == "psi_rad":  # an angle: wrap the difference
                d = (d + math.pi) % (2 * math.pi) - math.pi
            col, bulk = _column_diff(d, va[ok], ids[ok], vb[ok], spec[ok])
            if group is out.features:
                outlier_ids.update(int(i) for i in ids[ok][~bulk])
                p = _signed_rank_p(d)
                col.wilcoxon_pvalue = p
                col.wilcoxon_pvalue_bonferroni = min(1.0, p * len(FEATURES))
                eff = col.bulk_or_all.rms_over_std_a
                col.bulk_rms_over_std_a = eff
                col.shifted = bool(col.wilcoxon_pvalue_bonferroni < alpha
                                   and eff is not None and math.isfinite(eff) and eff >= min_effect)
            group[c] = col
    feats = out.features
    oid = np.array(sorted(outlier_ids), dtype=np.int64)
    out.outlier_specs = OutlierSpecs(n=int(oid.size), sample_ids_first_50=oid[:50].tolist())
    out.shifted = [c for c in FEATURES if c in feats and feats[c].shifted]
    ranked = sorted((c for c in feats if math.isfinite(feats[c].bulk_rms_over_std_a)),
                    key=lambda c: -feats[c].bulk_rms_over_std_a)
    out.blamed = ranked[0] if ranked and feats[ranked[0]].bulk_rms_over_std_a > 0 else None
    return out, oid
