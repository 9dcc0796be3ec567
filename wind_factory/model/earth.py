"""JSBSim's default Earth (FGInertial with the WGS84 ellipsoid and J2 gravitation, rotating),
as the accelerations it adds to a trim relative to a flat, still Earth: gravity with the
centrifugal term, and Coriolis. The in-house model has neither (its planet is the paper
level's, `airframe.Planet`); the JSBSim root-finder uses these to predict JSBSim's residual
at the in-house warm start (`wind_factory.trim.jsbsim_fast`), nothing else does.

Constants: FGInertial's (GM, J2, the ellipsoid's semi-axes, the rotation rate), converted to SI.
"""

from __future__ import annotations

import numpy as np

GM_M3PS2 = 3.986004417998554e14
J2 = 1.08262982e-3
A_M = 6378137.0
B_M = 6356752.314186481
OMEGA_RADPS = 7.292115e-5
_E2 = 1.0 - (B_M / A_M) ** 2


def gravity_ned_mps2(latitude_deg, longitude_deg, altitude_m):
    """Gravity (J2 gravitation plus the centrifugal term) in the local NED frame at a
    geodetic position [m/s^2], arrays or floats: (north, east, down)."""
    la, lo = np.radians(latitude_deg), np.radians(longitude_deg)
    sl, cl, so, co = np.sin(la), np.cos(la), np.sin(lo), np.cos(lo)
    n = A_M / np.sqrt(1.0 - _E2 * sl * sl)
    x = (n + altitude_m) * cl * co
    y = (n + altitude_m) * cl * so
    z = (n * (1.0 - _E2) + altitude_m) * sl
    r2 = x * x + y * y + z * z
    k = 1.5 * J2 * A_M * A_M / r2
    zr = z * z / r2
    c = -GM_M3PS2 / (r2 * np.sqrt(r2))
    gx = c * x * (1.0 - k * (5.0 * zr - 1.0)) + OMEGA_RADPS ** 2 * x
    gy = c * y * (1.0 - k * (5.0 * zr - 1.0)) + OMEGA_RADPS ** 2 * y
    gz = c * z * (1.0 - k * (5.0 * zr - 3.0))
    return (-sl * co * gx - sl * so * gy + cl * gz, -so * gx + co * gy,
            -cl * co * gx - cl * so * gy - sl * gz)


def coriolis_ned_mps2(latitude_deg, v_n_mps, v_e_mps, v_d_mps):
    """-2 Omega x v in the local NED frame [m/s^2] for the earth-relative velocity v (NED)."""
    la = np.radians(latitude_deg)
    on, od = OMEGA_RADPS * np.cos(la), -OMEGA_RADPS * np.sin(la)
    return (2.0 * od * v_e_mps, -2.0 * (od * v_n_mps - on * v_d_mps), -2.0 * on * v_e_mps)
