"""A synthetic trim table with the dataset factory's schema and a known wind function.

Not physics: the 8 inputs are drawn independently over the paper's ranges (docs/paper-departures.md §8)
and the wind is a smooth, mildly non-linear function of them (:func:`wind_function`) plus
Gaussian noise, so that tests and benchmarks can train on it without the factory. A
fraction of rows is marked ``converged = False`` (with NaN controls) like failed trims.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import polars as pl

from cnn.columns import INPUT_COLUMNS
from cnn.data import TRIM_SCHEMA
from wind_factory.model.frames import body_to_ned_components

__all__ = ["wind_function", "make_synthetic_trims", "write_synthetic_trims"]


def wind_function(inputs: np.ndarray) -> np.ndarray:
    """The synthetic truth: ``[N, 8]`` inputs (paper order) -> ``[N, 3]`` wind N, E, D (m/s)."""
    x = np.asarray(inputs, dtype=np.float64)
    de, da, dr, dt, v, h, gamma, u = (x[:, i] for i in range(8))
    wind_n = (u - v) * np.cos(gamma) + 0.8 * np.sin(6.0 * de)
    wind_e = 60.0 * dr - 25.0 * da + 2.0 * np.tanh(40.0 * da * dr / 0.05)
    wind_d = 8.0 * np.sin(gamma) * (v / 27.5) + 3.0 * (dt - 0.5) ** 2 + 0.5e-3 * (h - 1000.0)
    return np.stack([wind_n, wind_e, wind_d], axis=1)


def make_synthetic_trims(n_rows: int, *, seed: int = 0, failed_fraction: float = 0.05,
                         noise_mps: float = 0.1, aircraft: str = "synthetic") -> pl.DataFrame:
    """A table with every column of :data:`cnn.data.TRIM_SCHEMA` (``sample_id`` = 0..n-1)."""
    rng = np.random.default_rng(seed)
    n = int(n_rows)
    cols: dict[str, np.ndarray] = {
        "elevator_rad": rng.uniform(-0.25, 0.05, n),
        "aileron_rad": rng.uniform(-0.05, 0.05, n),
        "rudder_rad": rng.uniform(-0.1, 0.1, n),
        "throttle": rng.uniform(0.1, 0.95, n),
        "airspeed_mps": rng.uniform(20.0, 35.0, n),
        "altitude_m": rng.uniform(100.0, 2000.0, n),
        "gamma_rad": np.deg2rad(rng.uniform(-10.0, 10.0, n)),
        "u_b_mps": np.zeros(n),
    }
    cols["u_b_mps"] = cols["airspeed_mps"] + rng.uniform(-12.0, 12.0, n)
    x = np.stack([cols[c] for c in INPUT_COLUMNS], axis=1)
    wind = wind_function(x) + rng.normal(0.0, noise_mps, (n, 3))
    converged = rng.uniform(size=n) >= failed_fraction
    alpha = 0.06 - 0.3 * cols["elevator_rad"]
    data: dict[str, object] = {
        "sample_id": np.arange(n, dtype=np.int64),
        "aircraft": [aircraft] * n,
        "backend": ["synthetic"] * n,
        "fidelity": ["none"] * n,
        "lateral_mode": ["wing_low"] * n,
        "track_rad": np.zeros(n),
        "wind_n_mps": wind[:, 0],
        "wind_e_mps": wind[:, 1],
        "wind_d_mps": wind[:, 2],
        "elevator_cmd": cols["elevator_rad"] / 0.35,
        "aileron_cmd": cols["aileron_rad"] / 0.35,
        "rudder_cmd": cols["rudder_rad"] / 0.35,
        "alpha_rad": alpha,
        "beta_rad": 0.5 * cols["rudder_rad"],
        "theta_rad": alpha + cols["gamma_rad"],
        "phi_rad": 0.2 * cols["aileron_rad"],
        "psi_rad": np.zeros(n),
        "v_b_mps": -wind[:, 1] * 0.1,
        "w_b_mps": cols["u_b_mps"] * np.tan(alpha),
        "ground_speed_mps": np.abs(cols["u_b_mps"]),
        "latitude_deg": np.full(n, 52.07),
        "longitude_deg": np.full(n, -0.63),
        "converged": converged,
        "residual_max": np.where(converged, 1e-9, 1e-2),
        "fail_reason": [None if c else "max_iterations" for c in converged],
        "solve_time_s": rng.uniform(0.01, 0.05, n),
        **{f"residual_{a}": np.where(converged, 1e-10, 1e-2)
           for a in ("udot_mps2", "vdot_mps2", "wdot_mps2", "pdot_radps2", "qdot_radps2", "rdot_radps2")},
        "iterations": np.where(converged, 5, 40).astype(np.int64),
        "method": ["synthetic"] * n,
        **cols,
    }
    data["v_n_mps"], data["v_e_mps"], data["v_d_mps"] = body_to_ned_components(
        data["u_b_mps"], data["v_b_mps"], data["w_b_mps"], data["phi_rad"], data["theta_rad"],
        data["psi_rad"])
    # straight trims (schema version 4's turn columns): no rates, gamma_air from the velocities
    an, ae, ad = (data[f"v_{k}_mps"] - data[f"wind_{k}_mps"] for k in ("n", "e", "d"))
    data["gamma_air_rad"] = np.arctan2(-ad, np.hypot(an, ae))
    for c in ("turn_rate_radps", "p_radps", "q_radps", "r_radps"):
        data[c] = np.zeros(n)
    for c in ("elevator_rad", "aileron_rad", "rudder_rad", "throttle", "alpha_rad"):
        data[c] = np.where(converged, data[c], np.nan)
    missing = [c for c in TRIM_SCHEMA if c not in data]
    if missing:
        raise NotImplementedError(f"the synthetic table does not model column(s) {missing} of "
                                  f"the dataset schema yet: add them here")
    return pl.DataFrame({c: data[c] for c in TRIM_SCHEMA}, schema=TRIM_SCHEMA)


def write_synthetic_trims(path: str | Path, n_rows: int, **kwargs) -> Path:
    """Write :func:`make_synthetic_trims` to ``path`` (Parquet, or CSV if it ends in .csv)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    df = make_synthetic_trims(n_rows, **kwargs)
    if path.suffix.lower() == ".csv":
        df.write_csv(path)
    else:
        df.write_parquet(path)
    return path
