"""Sensor noise for trims and flight logs (same column names): profiles with a cited
standard deviation for every term (`profile`), seeded draws independent of row order
(`draws`), and `apply_noise` (`noise`).

    from wind_factory.sensors import apply_noise, load_profile
    noisy = apply_noise(trims, "typical", seed=0)

Bundled profiles (``wind_factory/sensors/profiles/*.toml``): ``none``; ``typical`` (the
default for realistic evaluation: simulator and datasheet figures for a Pixhawk-class
autopilot); ``conservative`` (the measurement-noise defaults of PX4 EKF2 / ArduPilot EKF3).
This package imports nothing from the learning side.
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
