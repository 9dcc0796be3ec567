"""Column names shared by the CNN code (no heavy imports: torch, polars, onnxruntime stay out).

The 8 inputs are in the order the paper lists them (Section 3.2, Fig. 3): elevator,
aileron, rudder, throttle, airspeed, altitude, flight-path angle, ground speed ``u``.
The outputs are the NED wind components. All in SI units (rad, m/s, m, throttle 0-1).
"""
from __future__ import annotations

INPUT_COLUMNS: tuple[str, ...] = (
    "elevator_rad",
    "aileron_rad",
    "rudder_rad",
    "throttle",
    "airspeed_mps",
    "altitude_m",
    "gamma_rad",
    "u_b_mps",
)
OUTPUT_COLUMNS: tuple[str, ...] = ("wind_n_mps", "wind_e_mps", "wind_d_mps")
COMPONENTS: tuple[str, ...] = ("north", "east", "down")
#: the same components as the flight logs' columns spell them (``wind_n_mps``, ``v_e_mps``)
COMPONENT_LETTERS: tuple[str, ...] = tuple(c[0] for c in COMPONENTS)
PREDICTION_COLUMNS: tuple[str, ...] = tuple(f"{c}_pred" for c in OUTPUT_COLUMNS)
ID_COLUMN = "sample_id"
CONVERGED_COLUMN = "converged"
