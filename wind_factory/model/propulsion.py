"""Thrust along body x (the paper's Eq. 16), the family of ``aircraft/maraal/thrust.xml``
that holds both fidelity levels' laws:

    T = (1 - f) throttle T_max + f 0.5 rho S_prop C_prop ((k_motor throttle)^2 - V^2)

f = 0 (the paper level): T = throttle x T_max, exactly; f = 1 (the full level): the Beard &
McLain propeller (Eq. 4.18 of "Small Unmanned Aircraft"), falling with airspeed V (true,
air-relative) and density rho. JSBSim's file converts its density from slug/ft^3 with
515.3788255 where the exact factor is 515.3788184 (1.4e-8 relative, far below the trims'
tolerance); this copy uses the density in kg/m^3 as the in-house atmosphere gives it.
"""

from __future__ import annotations

import numpy as np

from .airframe import Airframe


def thrust_N(airframe: Airframe, throttle, airspeed_mps=None, rho_kgpm3=None):
    """Thrust [N] for throttle in [0, 1] (arrays or floats); airspeed and density are needed
    only when the airframe's propeller fraction is not 0."""
    t = airframe.thrust
    f = t.propeller_fraction
    linear = throttle * t.T_max_N
    if f == 0.0:
        return linear
    k = t.k_motor_mps * throttle
    prop = 0.5 * rho_kgpm3 * t.disk_area_m2 * t.C_prop * (k * k - airspeed_mps * airspeed_mps)
    return (1.0 - f) * linear + f * prop


def throttle_for_thrust(airframe: Airframe, thrust_n, airspeed_mps, rho_kgpm3):
    """The throttle that gives ``thrust_n`` (the larger root of the family's quadratic; an
    initial guess for the trims, not clipped)."""
    t = airframe.thrust
    f = t.propeller_fraction
    c = 0.5 * np.asarray(rho_kgpm3, dtype=float) * t.disk_area_m2 * t.C_prop
    a = f * c * t.k_motor_mps ** 2
    b = (1.0 - f) * t.T_max_N
    rhs = np.asarray(thrust_n, dtype=float) + f * c * np.asarray(airspeed_mps, dtype=float) ** 2
    if np.all(a == 0):
        return rhs / max(b, 1e-9)
    return np.where(a > 0, (-b + np.sqrt(np.maximum(b * b + 4 * a * rhs, 0.0))) / np.where(a > 0, 2 * a, 1.0),
                    rhs / max(b, 1e-9))
