"""Aerodynamic forces and moments: the paper's Eqs. 11, 17, 19-21, 24 and the moment
coefficients it needs but does not give (docs/paper-departures.md §2). Pure functions, SI, radians,
unit in every argument's name, vectorised over leading axes."""

from __future__ import annotations

import numpy as np

from .airframe import Airframe
from .scalar import ops


def coefficients(airframe: Airframe, *, alpha_rad, beta_rad, airspeed_mps, p_radps, q_radps,
                 r_radps, alphadot_radps, betadot_radps, elevator_rad, aileron_rad, rudder_rad):
    """(CL, CD, CY, Cl, Cm, Cn), dimensionless. Body rates and alpha-dot / beta-dot enter
    non-dimensionally as p b/2V, q c/2V, r b/2V, alphadot c/2V, betadot b/2V (Eqs. 19, 21),
    with V the true airspeed."""
    a, g = airframe.aero, airframe.geometry
    c2v = g.c_m / (2.0 * airspeed_mps)
    b2v = g.b_m / (2.0 * airspeed_mps)
    p, q, r = p_radps, q_radps, r_radps
    CL = (a.CL0 + a.CLalpha * alpha_rad + a.CLde * elevator_rad + a.CLq * q * c2v
          + a.CLalphadot * alphadot_radps * c2v)
    CD = a.CD0 + airframe.k_induced * CL * CL
    CY = (a.CY0 + a.CYda * aileron_rad + a.CYdr * rudder_rad + a.CYbeta * beta_rad
          + a.CYp * p * b2v + a.CYr * r * b2v + a.CYbetadot * betadot_radps * b2v)
    Cl = (a.Cl0 + a.Clbeta * beta_rad + a.Clp * p * b2v + a.Clr * r * b2v
          + a.Clda * aileron_rad + a.Cldr * rudder_rad)
    Cm = (a.Cm0 + a.Cmalpha * alpha_rad + a.Cmq * q * c2v + a.Cmalphadot * alphadot_radps * c2v
          + a.Cmde * elevator_rad)
    Cn = (a.Cn0 + a.Cnbeta * beta_rad + a.Cnp * p * b2v + a.Cnr * r * b2v
          + a.Cnda * aileron_rad + a.Cndr * rudder_rad)
    return CL, CD, CY, Cl, Cm, Cn


def forces_moments_components(airframe: Airframe, *, rho_kgpm3, airspeed_mps, alpha_rad, beta_rad,
                              p_radps, q_radps, r_radps, alphadot_radps, betadot_radps,
                              elevator_rad, aileron_rad, rudder_rad):
    """(Fx, Fy, Fz [N], l, m, n [N m]), body axes, as separate arrays (or floats).
    F_b = R_BW (-D, Y, -L), written out as in Eq. 11; (D, Y, L) = q S (CD, CY, CL) (Eq. 17)."""
    CL, CD, CY, Cl, Cm, Cn = coefficients(
        airframe, alpha_rad=alpha_rad, beta_rad=beta_rad, airspeed_mps=airspeed_mps,
        p_radps=p_radps, q_radps=q_radps, r_radps=r_radps, alphadot_radps=alphadot_radps,
        betadot_radps=betadot_radps, elevator_rad=elevator_rad, aileron_rad=aileron_rad,
        rudder_rad=rudder_rad)
    g = airframe.geometry
    qS = 0.5 * rho_kgpm3 * airspeed_mps * airspeed_mps * g.S_m2
    L, D, Y = qS * CL, qS * CD, qS * CY
    x = ops(alpha_rad, beta_rad)
    ca, sa = x.cos(alpha_rad), x.sin(alpha_rad)
    cb, sb = x.cos(beta_rad), x.sin(beta_rad)
    Fx = L * sa - D * ca * cb - Y * ca * sb
    Fy = -D * sb + Y * cb
    Fz = -D * sa * cb - Y * sa * sb - L * ca
    return Fx, Fy, Fz, qS * g.b_m * Cl, qS * g.c_m * Cm, qS * g.b_m * Cn


def forces_moments(airframe: Airframe, **state):
    """Aerodynamic force F_b [N] and moment M_b [N m] in body axes, each shape (..., 3).
    Keyword arguments as `forces_moments_components`."""
    Fx, Fy, Fz, l_roll, m, n = forces_moments_components(airframe, **state)
    return (np.stack(np.broadcast_arrays(Fx, Fy, Fz), -1),
            np.stack(np.broadcast_arrays(l_roll, m, n), -1))
