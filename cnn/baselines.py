"""Baselines on the same split and the same (noisy) rows as the CNN:

- fitted on the training split: the training mean, and ordinary least squares (with an
  intercept) on the network's own features, in its frame;
- classical, nothing fitted (`wind_factory.estimation`): the wind triangle with alpha =
  beta = 0 (what autopilots do), with the true flow angles (a reference), and the model
  inversion on the in-house model (weighted with the noise profile's covariance);
- the first-order floor of the inversion's measurements (`floor_metrics`).

The classical estimators need the GNSS velocity and the heading: for an input set with
them they use the set's measured columns; for one without (the paper's) they use the
autopilot's, and say so (``uses``): they then see more than the network does.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wind_factory.estimation import (
    IDEAL_COLUMNS,
    TRIANGLE_COLUMNS,
    error_covariance,
    floor_rmse,
    model_inversion,
    wind_triangle_frame,
    wind_triangle_ideal_frame,
)
from wind_factory.estimation.inversion import MEASURABLE, model_for_rows
from wind_factory.sensors import load_profile

__all__ = ["MeanBaseline", "OLSBaseline", "CLASSICAL_METHODS", "classical_predictions", "inversion_columns",
           "floor_metrics"]

CLASSICAL_METHODS: tuple[str, ...] = ("wind_triangle", "wind_triangle_ideal", "model_inversion")
#: What the wind step of the classical estimators needs beside their fit.
_WIND_STEP = ("v_n_mps", "v_e_mps", "v_d_mps", "psi_rad")



@dataclass
class MeanBaseline:
    """Predicts the training-split mean of each output."""

    mean: np.ndarray | None = None

    def fit(self, x: np.ndarray, y: np.ndarray) -> "MeanBaseline":
        self.mean = np.asarray(y, dtype=np.float64).mean(axis=0)
        return self

    def predict(self, x: np.ndarray) -> np.ndarray:
        return np.broadcast_to(self.mean, (np.asarray(x).shape[0], self.mean.size)).copy()


@dataclass
class OLSBaseline:
    """``y = [1, x] @ B`` by least squares (inputs standardised first for conditioning;
    the fit is the same affine function)."""

    x_mean: np.ndarray | None = None
    x_std: np.ndarray | None = None
    coef: np.ndarray | None = None  # [1 + n_inputs, n_outputs]

    def fit(self, x: np.ndarray, y: np.ndarray) -> "OLSBaseline":
        x = np.asarray(x, dtype=np.float64)
        self.x_mean = x.mean(axis=0)
        std = x.std(axis=0)
        self.x_std = np.where(std > 1e-12, std, 1.0)
        self.coef, *_ = np.linalg.lstsq(self._design(x), np.asarray(y, dtype=np.float64), rcond=None)
        return self

    def _design(self, x: np.ndarray) -> np.ndarray:
        z = (np.asarray(x, dtype=np.float64) - self.x_mean) / self.x_std
        return np.hstack([np.ones((z.shape[0], 1)), z])

    def predict(self, x: np.ndarray) -> np.ndarray:
        return self._design(x) @ self.coef


def inversion_columns(input_columns) -> tuple[list[str], str | None]:
    """The measured columns the inversion (and the floor) use for an input set, and a note
    when they are not the set's own."""
    if all(c in input_columns for c in _WIND_STEP):
        return [c for c in MEASURABLE if c in input_columns], None
    return list(MEASURABLE), ("the input set lacks the GNSS velocity or heading the classical estimators "
                              "need: they use the autopilot's measurements")


def classical_predictions(frame, profile=None, *, input_columns=None) -> dict:
    """Method -> wind estimates [N, 3] (NED, m/s) on the rows of ``frame`` (a polars frame,
    noisy as the CNN sees it), or a one-line reason when a method cannot run on it. The
    ideal triangle takes the true alpha and beta from the frame (the noise profiles do not
    perturb them); the inversion weights with ``profile`` and uses `inversion_columns`.
    Also ``"uses"``: method -> the columns it read."""
    out: dict = {"uses": {}}
    for name, columns, fn in (("wind_triangle", TRIANGLE_COLUMNS, wind_triangle_frame),
                              ("wind_triangle_ideal", IDEAL_COLUMNS, wind_triangle_ideal_frame)):
        missing = [c for c in columns if c not in frame.columns]
        out[name] = fn(frame) if not missing else f"the data lacks {', '.join(missing)}"
        out["uses"][name] = list(columns)
    use, _ = inversion_columns(input_columns if input_columns is not None else frame.columns)
    use = [c for c in use if c in frame.columns]
    out["uses"]["model_inversion"] = use + list(_WIND_STEP)
    try:
        res = model_inversion(frame, load_profile(profile or "typical"), columns=use)
        out["model_inversion"] = res.wind
        out["model_inversion_converged"] = float(res.converged.mean())
        out["uses"]["model_inversion"] = list(res.columns) + list(_WIND_STEP)
        if res.note:
            out["model_inversion_note"] = res.note
    except Exception as exc:  # no in-house model of the aircraft, missing columns: a reason, not a crash
        out["model_inversion"] = " ".join(str(exc).split())[:200] or type(exc).__name__
    return out


def floor_metrics(truth_frame, profile, *, input_columns=None, scale: float = 1.0) -> dict:
    """The first-order RMSE floor (`wind_factory.estimation.floor`) on the noise-free rows
    ``truth_frame`` for ``profile`` x ``scale``, with the measurements of
    `inversion_columns`: ``{"rmse_mps": {...}, "measurements": [...], "note": ...}`` or
    ``{"unavailable": reason}``."""
    use, note = inversion_columns(input_columns if input_columns is not None else truth_frame.columns)
    try:
        cov = error_covariance(truth_frame, load_profile(profile).scaled(scale), columns=use)
    except Exception as exc:
        return {"unavailable": " ".join(str(exc).split())[:200] or type(exc).__name__}
    chosen = model_for_rows(truth_frame, columns=use)
    trusted, why = chosen.columns, chosen.note
    out = {"rmse_mps": floor_rmse(cov), "noise_scale": float(scale),
           "measurements": trusted + list(_WIND_STEP)}
    notes = [n for n in (note, why) if n]
    if notes:
        out["note"] = "; ".join(notes)
    return out
