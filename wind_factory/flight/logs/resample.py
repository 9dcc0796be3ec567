"""One time grid for the signals of a log: linear interpolation (angles unwrapped first and
wrapped back to [-pi, pi) after), or a zero-order hold for GNSS fixes, which are
measurements at their own instants (interpolating between two fixes would invent velocities
the receiver never reported). Outside a signal's own span it is NaN (a held fix stands for one
median fix interval after the last one)."""

from __future__ import annotations

import math

import numpy as np

from ...errors import InputError

ANGLE_COLUMNS: tuple[str, ...] = ("phi_rad", "theta_rad", "psi_rad")
GNSS_COLUMNS: tuple[str, ...] = ("v_n_mps", "v_e_mps", "v_d_mps")
LINEAR, ANGLE, HOLD = "linear", "angle", "hold"
_EPS_S = 1e-9


def median_rate_hz(t: np.ndarray) -> float:
    """1 / the median sample interval."""
    d = np.diff(np.asarray(t, float))
    if not len(d):
        raise InputError("a log needs at least two samples")
    return float(1.0 / np.median(d))


def time_grid(t0: float, t1: float, rate_hz: float) -> np.ndarray:
    """t0, t0 + 1/rate, ... up to t1 (inclusive to 1 ns)."""
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise InputError(f"rate must be a finite number > 0 Hz, got {rate_hz}")
    n = int(math.floor((t1 - t0) * rate_hz + _EPS_S)) + 1
    return t0 + np.arange(n) / rate_hz


def resample(grid: np.ndarray, t: np.ndarray, x: np.ndarray, mode: str = LINEAR) -> np.ndarray:
    """``x(t)`` on ``grid``: linear, angle (unwrapped, then wrapped to [-pi, pi)) or hold (the
    last sample at or before each grid time). Non-finite samples are left out; NaN outside
    [first, last] finite sample."""
    t = np.asarray(t, float)
    x = np.asarray(x, float)
    ok = np.isfinite(t) & np.isfinite(x)
    t, x = t[ok], x[ok]
    out = np.full(len(grid), np.nan)
    if not len(t):
        return out
    inside = (grid >= t[0] - _EPS_S) & (grid <= t[-1] + _EPS_S)
    if mode == HOLD:   # a fix stands until the next one is due: up to one median fix interval past the last
        if len(t) > 1:
            inside = (grid >= t[0] - _EPS_S) & (grid < t[-1] + np.median(np.diff(t)) - _EPS_S)
        i = np.searchsorted(t, grid + _EPS_S, side="right") - 1
        out[inside] = x[np.clip(i, 0, len(x) - 1)][inside]
        return out
    if mode == ANGLE:
        y = np.interp(grid, t, np.unwrap(x))
        y = (y + math.pi) % (2 * math.pi) - math.pi
    elif mode == LINEAR:
        y = np.interp(grid, t, x)
    else:
        raise ValueError(f"unknown resampling mode {mode!r}")
    out[inside] = y[inside]
    return out


def mode_of(column: str, gnss_marked: bool) -> str:
    if column in ANGLE_COLUMNS:
        return ANGLE
    if gnss_marked and column in GNSS_COLUMNS:
        return HOLD
    return LINEAR
