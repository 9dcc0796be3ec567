"""Apply a noise profile to a polars frame of trims or flight-log samples, by column name.

    noisy = apply_noise(frame, "typical", seed=7)                 # trims: each row a flight
    noisy = apply_noise(log, "typical", seed=7, flight_column="flight_id")
    noisy = apply_noise(frame, profile, seed=7, scale=0.5)        # every sigma halved

What it does, in this order:

1. the ground velocity ``v_n/v_e/v_d_mps`` is added from the body velocity and attitude when
   the frame lacks it (frames older than dataset schema version 3);
2. every column of the profile that the frame has is perturbed (columns it lacks are left
   alone; `noised_columns` says which ones are touched):
   ``white``: + s sigma n per sample; ``offset``: + s sigma b per flight; ``scale``:
   x (1 + s sigma b) per flight, with n a standard normal, b a standard normal truncated at
   3 sd (the per-flight biases are drawn by the airframe randomisation's distribution code,
   `NoiseTerm.bias`) and s the noise scale;
   then a column's field terms (`sensors.field`: per-flight uniform scale, Gauss-Markov
   error, sample rate and latency), for profiles that have them;
   ``psi_rad`` is wrapped to [-pi, pi) afterwards;
3. the columns derived from measured ones are recomputed from the noisy values, so that a
   frame stays self-consistent: ``gamma_rad`` (ground flight-path angle), ``track_rad``
   (ground track, [0, 2 pi)) and ``ground_speed_mps`` from the GNSS velocity;
   ``u_b/v_b/w_b_mps`` (ground velocity in body axes) from the GNSS velocity and the attitude.
   The normalised commands ``*_cmd`` are what the autopilot sent and are exact: the servo
   offsets act on the deflection columns ``*_rad`` (the command is known; the deflection
   it gives is not).

Reproducibility: every draw is a function of (seed, column, flight key, sample index within
the flight) only (`draws`), so a row gets the same noise whatever other rows the frame
holds and in whatever order. The flight key is ``flight_column`` (default: ``flight_id`` when
the frame has it, else ``sample_id``, else the row position: each row its own flight).
The sample index within a flight is the row's rank among that flight's rows in frame order
(for a log: time order). Same seed, same data: same noise.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import polars as pl

from ..dataset import GROUND_VELOCITY_COLUMNS, ground_velocity_exprs
from ..model.frames import ned_to_body_components, wrap_angle
from . import draws
from .field import apply_field_terms
from .profile import NoiseProfile, load_profile

WHITE_STREAM, BIAS_STREAM = 1, 2
_BODY_VELOCITY = ("u_b_mps", "v_b_mps", "w_b_mps")
_ATTITUDE = ("phi_rad", "theta_rad", "psi_rad")


def default_flight_column(frame: pl.DataFrame) -> str | None:
    for c in ("flight_id", "sample_id"):
        if c in frame.columns:
            return c
    return None


def with_ground_velocity(frame: pl.DataFrame) -> pl.DataFrame:
    """``frame`` with ``v_n/v_e/v_d_mps`` added from the body velocity and attitude when it
    lacks them (and has those); otherwise unchanged."""
    if all(c in frame.columns for c in GROUND_VELOCITY_COLUMNS):
        return frame
    if not all(c in frame.columns for c in _BODY_VELOCITY + _ATTITUDE):
        return frame
    return frame.with_columns(ground_velocity_exprs())


def noised_columns(frame: pl.DataFrame, profile: NoiseProfile) -> list[str]:
    """The profile's columns that ``frame`` (with its ground velocity derived) holds."""
    cols = set(with_ground_velocity(frame).columns)
    return [c for c in profile.columns if c in cols]


def _keys(frame: pl.DataFrame, flight_column: str | None) -> tuple[np.ndarray, np.ndarray]:
    """(flight key, sample index within the flight) per row, as int64."""
    n = frame.height
    if flight_column is None:
        return np.arange(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
    if flight_column not in frame.columns:
        raise ValueError(f"flight column {flight_column!r} is not in the frame")
    col = frame.get_column(flight_column)
    if col.dtype.is_integer():
        key = col.cast(pl.Int64).fill_null(-1).to_numpy()
    else:
        key = np.array([draws.label_key(str(v)) for v in col.to_list()], dtype=np.int64)
    key = key.astype(np.int64)
    # rank of each row among its flight's rows, in frame order (a stable sort by flight)
    order = np.argsort(key, kind="stable")
    sk = key[order]
    idx = np.arange(n)
    first = np.maximum.accumulate(np.where(np.r_[True, sk[1:] != sk[:-1]], idx, 0))
    occ = np.empty(n, dtype=np.int64)
    occ[order] = idx - first
    return key, occ


def apply_noise(frame: pl.DataFrame, profile: "NoiseProfile | str", seed: int, *, scale: float = 1.0,
                flight_column: str | None = "auto") -> pl.DataFrame:
    """A copy of ``frame`` with the profile's noise applied (see the module docstring).
    ``profile``: a `NoiseProfile`, a bundled name or a TOML path; ``scale`` multiplies every
    standard deviation; ``flight_column``: the column whose value identifies a flight
    ("auto": `default_flight_column`; None: each row its own flight)."""
    profile = load_profile(profile)
    if not (scale >= 0 and math.isfinite(scale)):
        raise ValueError(f"noise scale must be a finite number >= 0, got {scale}")
    if flight_column == "auto":
        flight_column = default_flight_column(frame)
    frame = with_ground_velocity(frame)
    columns = [c for c in profile.columns if c in frame.columns]
    if scale == 0.0 or profile.is_zero() or not columns or frame.height == 0:
        return frame
    flight, occ = _keys(frame, flight_column)
    seed = int(seed)
    new: dict[str, np.ndarray] = {}
    for column in columns:
        x = frame.get_column(column).cast(pl.Float64).to_numpy().copy()
        ch = draws.label_key(column)
        w, o, s = (profile.sigma(column, k) for k in ("white", "offset", "scale"))
        # per-flight biases: the airframe randomisation's distributions and draw code (one
        # uniform per flight through the inverse CDF of a normal truncated at 3 sd)
        if s:
            bias = replace(profile.term(column, "scale"), sigma=scale * s).bias
            x = bias.draw(x, draws.uniform(seed, BIAS_STREAM, ch, 1, flight))
        if o:
            bias = replace(profile.term(column, "offset"), sigma=scale * o).bias
            x = bias.draw(x, draws.uniform(seed, BIAS_STREAM, ch, 2, flight))
        if w:
            x = x + scale * w * draws.standard_normal(seed, WHITE_STREAM, ch, flight, occ)
        field_terms = profile.field_terms(column)
        if field_terms:
            t = frame.get_column("time_s").cast(pl.Float64).to_numpy() if "time_s" in frame.columns else None
            if column == "psi_rad":
                x = np.unwrap(x)                      # a held / delayed heading must not jump at +-pi
            x = apply_field_terms(x, field_terms, scale=scale, seed=seed, channel=ch, flight=flight, occ=occ,
                                  time_s=t)
        if column == "psi_rad":
            x = wrap_angle(x)
        new[column] = x
    frame = frame.with_columns([pl.Series(c, v, dtype=pl.Float64) for c, v in new.items()])
    return rederive(frame, set(new))


def rederive(frame: pl.DataFrame, changed: set[str]) -> pl.DataFrame:
    """Recompute the derived columns present in ``frame`` whose sources are among ``changed``
    (gamma, track, ground speed from the GNSS velocity; the body-axis ground velocity from it
    and the attitude): the one definition, used by `apply_noise` and the flight logs."""
    cols = set(frame.columns)
    out: dict[str, np.ndarray] = {}
    if all(c in cols for c in GROUND_VELOCITY_COLUMNS) and changed & set(GROUND_VELOCITY_COLUMNS):
        vn, ve, vd = (frame.get_column(c).to_numpy() for c in GROUND_VELOCITY_COLUMNS)
        horizontal = np.hypot(vn, ve)
        if "gamma_rad" in cols:
            out["gamma_rad"] = np.arctan2(-vd, horizontal)
        if "track_rad" in cols:
            out["track_rad"] = np.mod(np.arctan2(ve, vn), 2.0 * np.pi)
        if "ground_speed_mps" in cols:
            out["ground_speed_mps"] = np.sqrt(horizontal ** 2 + vd ** 2)
    if (all(c in cols for c in _BODY_VELOCITY + _ATTITUDE + GROUND_VELOCITY_COLUMNS)
            and changed & set(GROUND_VELOCITY_COLUMNS + _ATTITUDE)):
        v = [frame.get_column(c).to_numpy() for c in GROUND_VELOCITY_COLUMNS + _ATTITUDE]
        out.update(zip(_BODY_VELOCITY, ned_to_body_components(*v), strict=True))
    if not out:
        return frame
    return frame.with_columns([pl.Series(c, np.asarray(v, dtype=np.float64), dtype=pl.Float64)
                               for c, v in out.items()])


_rederive = rederive  # the name wind_factory.flight.noise imports
