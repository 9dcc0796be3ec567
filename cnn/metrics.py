"""Error metrics in m/s (Eqs. 30-31) and the paper's Table 3 for comparison.

RMSE = sqrt(mean(e^2)) and MAE = mean(|e|) over the test samples, per wind component and
over all components together ("all": every component of every sample, pooled). For any
set of errors MAE <= RMSE (Cauchy-Schwarz); the paper's Table 3 prints MAE > RMSE in
every row, so its two column labels are probably swapped (docs/paper-departures.md §9).
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from cnn.columns import COMPONENTS

__all__ = ["rmse", "mae", "error_metrics", "sector_rmse", "horizontal_rmse", "PAPER_TABLE3"]

#: Table 3 of the paper as printed (units not stated there; m/s assumed). Note MAE > RMSE.
PAPER_TABLE3: dict = {
    "rmse_mps": {"all": 7.03, "north": 6.98, "east": 5.88, "down": 8.22},
    "mae_mps": {"all": 8.71, "north": 8.28, "east": 6.29, "down": 11.57},
    "note": ("as printed in the paper; MAE > RMSE is impossible for one set of errors "
             "(docs/paper-departures.md §9: the column labels are probably swapped; units not stated)"),
}


def rmse(errors: np.ndarray, axis: int | None = None) -> np.ndarray | float:
    """Root mean square of ``errors`` (float64)."""
    e = np.asarray(errors, dtype=np.float64)
    return np.sqrt(np.mean(e * e, axis=axis))


def mae(errors: np.ndarray, axis: int | None = None) -> np.ndarray | float:
    """Mean absolute value of ``errors`` (float64)."""
    return np.mean(np.abs(np.asarray(errors, dtype=np.float64)), axis=axis)


def error_metrics(y_true: np.ndarray, y_pred: np.ndarray, *, components: Sequence[str] = COMPONENTS) -> dict:
    """RMSE, MAE and mean error (bias = mean of prediction - truth), m/s, per component
    and ``"all"``; ``y_true``/``y_pred`` are ``[N, len(components)]``."""
    t = np.asarray(y_true, dtype=np.float64)
    p = np.asarray(y_pred, dtype=np.float64)
    if t.shape != p.shape or t.ndim != 2 or t.shape[1] != len(components):
        raise ValueError(f"shapes {t.shape} and {p.shape} do not match [N, {len(components)}]")
    if t.shape[0] == 0:
        raise ValueError("no samples")
    e = p - t
    out: dict = {}
    for key, fn in (("rmse_mps", rmse), ("mae_mps", mae), ("bias_mps", np.mean)):
        per = fn(e, axis=0)
        out[key] = {c: float(per[i]) for i, c in enumerate(components)}
        out[key]["all"] = float(fn(e))
    out["n_samples"] = int(t.shape[0])
    return out


def sector_rmse(heading_rad: np.ndarray, errors: np.ndarray, *, width_deg: float = 60.0,
                components: Sequence[str] = COMPONENTS) -> list[dict]:
    """RMSE per heading sector ([0, 60), [60, 120), ... deg, headings wrapped to [0, 360)):
    ``[{"sector_deg": [lo, hi], "n": n, "rmse_mps": {component: ..., "all": ...,
    "horizontal": ...}}, ...]``; ``errors`` is ``[N, len(components)]`` (prediction - truth).
    Heading invariance is judged on ``horizontal`` and ``down`` (`horizontal_rmse`)."""
    h = np.mod(np.degrees(np.asarray(heading_rad, dtype=np.float64)), 360.0)
    e = np.asarray(errors, dtype=np.float64)
    out = []
    for lo in np.arange(0.0, 360.0, width_deg):
        m = (h >= lo) & (h < lo + width_deg)
        entry = {"sector_deg": [float(lo), float(lo + width_deg)], "n": int(m.sum())}
        if m.any():
            per = rmse(e[m], axis=0)
            entry["rmse_mps"] = {c: float(per[i]) for i, c in enumerate(components)}
            entry["rmse_mps"]["all"] = float(rmse(e[m]))
            if e.shape[1] >= 2:
                entry["rmse_mps"]["horizontal"] = float(rmse(e[m][:, :2]))
        out.append(entry)
    return out


def horizontal_rmse(errors: np.ndarray) -> float:
    """RMSE of the north and east components pooled: invariant under a rotation of the
    scenario about the vertical, unlike either component alone (an error that is mostly
    along the nose shows in 'north' at heading 0 and in 'east' at heading 90)."""
    return float(rmse(np.asarray(errors, dtype=np.float64)[:, :2]))

