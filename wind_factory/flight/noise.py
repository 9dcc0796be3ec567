"""Sensor noise on a flight log: the estimation issue's noise profiles
(`wind_factory.sensors`: one definition for trims and flights) applied to the measured
columns by name, seeded by the run seed with the flight index as the flight key (so
flight k's noise depends only on the seed and k), the derived columns recomputed from the
noisy ones by the same module. Of the bundled profiles only ``field`` has gyro terms (white
noise and a per-flight bias on ``p/q/r_radps``), GNSS sampling and latency (needs the
log's ``time_s``) and Gauss-Markov errors; with the others ``p/q/r_radps`` stay exact."""

from __future__ import annotations

import polars as pl

from ..sensors import apply_noise as _apply_noise
from ..sensors import load_profile
from ..sensors.noise import _rederive  # the one definition of the derived columns
from . import log as flog


def check_profile(name: str) -> None:
    """`sensors.NoiseProfileError` (an InputError, one line) unless `name` is a usable profile."""
    load_profile(name)


def apply_noise(df: pl.DataFrame, name: str, *, seed: int, scale: float = 1.0) -> pl.DataFrame:
    """The log with the profile's noise on its measured columns (derived ones recomputed)."""
    out = _apply_noise(df, name, seed, scale=scale, flight_column="flight_id")
    return out.select(df.columns)


def with_derived(df: pl.DataFrame) -> pl.DataFrame:
    """``df`` with `log.DERIVED_COLUMNS` computed from its measured columns."""
    missing = [c for c in flog.DERIVED_COLUMNS if c not in df.columns]
    if missing:
        df = df.with_columns([pl.lit(0.0).alias(c) for c in missing])
    return _rederive(df, set(flog.MEASURED_COLUMNS))
