"""Sensor noise for trims and flight logs (same column names): profiles with a cited
standard deviation for every term (`profile`), seeded draws independent of row order
(`draws`), and `apply_noise` (`noise`).

    from wind_factory.sensors import apply_noise, load_profile
    noisy = apply_noise(trims, "typical", seed=0)

Bundled profiles (``wind_factory/sensors/profiles/*.toml``): ``none``; ``typical`` (the
default for realistic evaluation: simulator and datasheet figures for a Pixhawk-class
autopilot); ``conservative`` (the measurement-noise defaults of PX4 EKF2 / ArduPilot EKF3);
``field`` (what field logs show: pitot scale U[0.75, 1.25] per flight, 5-Hz GNSS velocity
with Gauss-Markov error and latency, gyro noise and bias; `field` applies its terms).
This package imports nothing from the learning side.

May import: numpy, polars, `wind_factory.errors`, `fileio`, `dataset` (column names),
`model` (frames) and `randomise` (the distribution spec). Not the trims, factory, flights,
runners or learning side.
"""

from .draws import derive_seed, standard_normal
from .noise import apply_noise, default_flight_column, noised_columns, rederive, with_ground_velocity
from .profile import (
                      BUNDLED,
                      DEFAULT_PROFILE,
                      KINDS,
                      PERTURBABLE_COLUMNS,
                      NoiseProfile,
                      NoiseProfileError,
                      NoiseTerm,
                      load_profile,
                      profile_from_dict,
)

__all__ = ["apply_noise", "rederive", "noised_columns", "with_ground_velocity", "default_flight_column",
           "load_profile", "profile_from_dict", "NoiseProfile", "NoiseTerm", "NoiseProfileError",
           "BUNDLED", "DEFAULT_PROFILE", "KINDS", "PERTURBABLE_COLUMNS", "derive_seed", "standard_normal"]
