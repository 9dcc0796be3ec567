"""The wind triangle: wind = ground velocity - air velocity, both in NED.

    w_ned = v_ground_ned - C_nb(phi, theta, psi) V [cos a cos b, sin b, sin a cos b]

- `wind_triangle`: alpha = beta = 0, the body x axis taken as the air-velocity direction:
  what ArduPlane's DCM does in straight flight with a pitot (``AP_AHRS_DCM.cpp``) and how
  PX4 initialises its wind states (zero sideslip). In level trim its errors are along the
  nose V (1 - cos alpha), vertical V sin alpha (a spurious sink when alpha > 0) and lateral
  V sin beta (see ``tests/test_estimation_triangle.py`` for the hand case). Needs only the
  airspeed, the GNSS velocity and the attitude; roll does not enter the body x axis, so the
  form holds at any attitude, but in a bank phi the neglected alpha tilts with the wings:
  its error's horizontal part is V sin alpha sin phi across the nose (0.87 m/s at 25 m/s,
  alpha 4 deg, bank 30 deg), turning with the heading and averaging out over an orbit.
- Both use the full body->NED rotation (roll, pitch, yaw; `model.frames`), checked at
  30 deg of bank against an independent rotation in ``tests/test_estimation_triangle.py``.
- `wind_triangle_ideal`: with the true alpha and beta (what flow vanes would give): exact
  on noise-free trims; a reference, not a competitor.

Pure functions of arrays (any broadcastable shapes; radians, m/s); the ``*_frame`` forms
take a polars frame with the dataset's column names and return ``[N, 3]`` (north, east,
down). No torch, no learning side.
"""

from __future__ import annotations

import numpy as np

from ..model.frames import body_to_ned_components

#: Columns the frame forms read.
TRIANGLE_COLUMNS: tuple[str, ...] = ("airspeed_mps", "v_n_mps", "v_e_mps", "v_d_mps",
                                     "phi_rad", "theta_rad", "psi_rad")
IDEAL_COLUMNS: tuple[str, ...] = TRIANGLE_COLUMNS + ("alpha_rad", "beta_rad")


def air_velocity_ned(airspeed, alpha, beta, phi, theta, psi):
    """(n, e, d) of the air-relative velocity for airspeed V and flow angles alpha, beta."""
    ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
    return body_to_ned_components(airspeed * ca * cb, airspeed * sb, airspeed * sa * cb, phi, theta, psi)


def wind_triangle(airspeed, v_n, v_e, v_d, phi, theta, psi) -> np.ndarray:
    """Wind (..., 3) NED [m/s] with alpha = beta = 0: ``v_ground - V x_body``."""
    V = np.asarray(airspeed, dtype=float)
    ct = np.cos(theta)
    return np.stack(np.broadcast_arrays(v_n - V * ct * np.cos(psi), v_e - V * ct * np.sin(psi),
                                        v_d + V * np.sin(theta)), -1)


def wind_triangle_ideal(airspeed, alpha, beta, v_n, v_e, v_d, phi, theta, psi) -> np.ndarray:
    """Wind (..., 3) NED [m/s] with the true flow angles."""
    an, ae, ad = air_velocity_ned(np.asarray(airspeed, dtype=float), alpha, beta, phi, theta, psi)
    return np.stack(np.broadcast_arrays(v_n - an, v_e - ae, v_d - ad), -1)


def _columns(frame, names):
    missing = [c for c in names if c not in frame.columns]
    if missing:
        raise ValueError(f"missing column(s) for the wind triangle: {', '.join(missing)}")
    return [frame.get_column(c).cast(float).to_numpy() for c in names]


def wind_triangle_frame(frame) -> np.ndarray:
    """`wind_triangle` on a polars frame (columns `TRIANGLE_COLUMNS`) -> [N, 3]."""
    return wind_triangle(*_columns(frame, TRIANGLE_COLUMNS))


def wind_triangle_ideal_frame(frame) -> np.ndarray:
    """`wind_triangle_ideal` on a polars frame (columns `IDEAL_COLUMNS`) -> [N, 3]."""
    V, vn, ve, vd, phi, theta, psi, alpha, beta = _columns(frame, IDEAL_COLUMNS)
    return wind_triangle_ideal(V, alpha, beta, vn, ve, vd, phi, theta, psi)
