"""The 6-DOF equations of motion with a steady wind (the paper's Eqs. 1-24, with the wind
rotated into body axes correctly, docs/paper-departures.md §1). A pure function of state, controls,
wind and airframe; SI units, radians; vectorised over leading axes.

State x (12): u, v, w [m/s] (earth-relative velocity, body axes), p, q, r [rad/s],
phi, theta, psi [rad], north, east, down [m] (down = -altitude).
Controls (4): elevator, aileron, rudder [rad] (surface deflections), throttle [0-1].
Wind (3): W_n, W_e, W_d [m/s], NED, the direction the air moves.

`derivatives` returns 14 numbers: the 12 state derivatives, then alpha-dot and beta-dot
[rad/s]. alpha-dot and beta-dot follow from the body accelerations of the earth-relative
velocity (the convention of JSBSim's FGAuxiliary; it equals the air-relative rate
whenever p = q = r = 0 or the wind is zero), and the forces depend on them through
CL_alphadot and CY_betadot (Eqs. 19, 21): the implicit pair is solved by fixed-point
iteration, which contracts by ~1e-2 per pass for Maraal.
"""

from __future__ import annotations

import numpy as np

from . import atmosphere
from .aerodynamics import forces_moments_components
from .airframe import Airframe
from .atmosphere import G0_MPS2
from .frames import body_to_ned, euler_rates, ned_to_body_components
from .propulsion import thrust_N
from .scalar import ops

STATE_NAMES = ("u", "v", "w", "p", "q", "r", "phi", "theta", "psi", "north", "east", "down")
U, V_, W, P_, Q, R, PHI, THETA, PSI, N, E, D = range(12)
UDOT, VDOT, WDOT, PDOT, QDOT, RDOT = range(6)
ALPHADOT, BETADOT = 12, 13


def gravity_mps2(airframe: Airframe, altitude_m):
    """g [m/s^2]: the planet's inverse-square law when the airframe file has a spherical
    planet (the paper level's, constant to 6e-7 over the envelope), else g0."""
    if airframe.planet is None:
        if isinstance(altitude_m, (float, int)):
            return G0_MPS2
        return np.full_like(np.asarray(altitude_m, dtype=float), G0_MPS2)
    return airframe.planet.gravity(altitude_m)


def body_accelerations_components(airframe: Airframe, *, u_b_mps, v_b_mps, w_b_mps, p_radps,
                                  q_radps, r_radps, phi_rad, theta_rad, psi_rad, altitude_m,
                                  elevator_rad, aileron_rad, rudder_rad, throttle, wind_n_mps,
                                  wind_e_mps, wind_d_mps, alphadot_radps=0.0, betadot_radps=0.0,
                                  literal_paper_wind: bool = False, rho_kgpm3=None):
    """Eqs. 1-6 component by component (arrays or floats): returns
    (udot, vdot, wdot [m/s^2], pdot, qdot, rdot [rad/s^2], alphadot, betadot [rad/s]),
    where the last two are the rates implied by these accelerations (given the alpha-dot
    and beta-dot that enter the forces). (u, v, w)_b: earth-relative velocity in body axes;
    wind NED, the direction the air moves. ``rho_kgpm3``: the US76 density at
    ``altitude_m``, when the caller has it already."""
    u, v, w = u_b_mps, v_b_mps, w_b_mps
    p, q, r = p_radps, q_radps, r_radps
    phi, theta, psi = phi_rad, theta_rad, psi_rad
    if literal_paper_wind:
        ua, va, wa = u - wind_n_mps, v - wind_e_mps, w - wind_d_mps
    else:
        wx, wy, wz = ned_to_body_components(wind_n_mps, wind_e_mps, wind_d_mps, phi, theta, psi)
        ua, va, wa = u - wx, v - wy, w - wz
    x = ops(ua, va, wa)
    mUW = ua * ua + wa * wa
    Vt = x.sqrt(mUW + va * va)
    alpha = x.atan2(wa, ua)
    beta = x.atan2(va, x.sqrt(mUW))
    if rho_kgpm3 is None:
        rho_kgpm3 = atmosphere.density_kgpm3(altitude_m)
    Fx, Fy, Fz, l, M, n = forces_moments_components(
        airframe, rho_kgpm3=rho_kgpm3, airspeed_mps=Vt, alpha_rad=alpha, beta_rad=beta,
        p_radps=p, q_radps=q, r_radps=r, alphadot_radps=alphadot_radps,
        betadot_radps=betadot_radps, elevator_rad=elevator_rad, aileron_rad=aileron_rad,
        rudder_rad=rudder_rad)
    m = airframe.mass.m_kg
    g = gravity_mps2(airframe, altitude_m)
    # Eq. 13: gravity in body axes, R_phi R_theta (0, 0, m g); Eq. 16: thrust along x
    x = ops(theta, phi)
    ct = x.cos(theta)
    T = thrust_N(airframe, throttle, Vt, rho_kgpm3)
    ra, rt = airframe.aero_arm_b_m, airframe.thrust_arm_b_m
    if any(ra):   # moment of the aerodynamic force about a CG off the reference point
        l = l + ra[1] * Fz - ra[2] * Fy
        M = M + ra[2] * Fx - ra[0] * Fz
        n = n + ra[0] * Fy - ra[1] * Fx
    if any(rt):   # thrust (T, 0, 0) applied off the CG
        M = M + rt[2] * T
        n = n - rt[1] * T
    Fx = Fx - m * g * x.sin(theta) + T
    Fy = Fy + m * g * x.sin(phi) * ct
    Fz = Fz + m * g * x.cos(phi) * ct
    udot = r * v - q * w + Fx / m          # Eq. 1
    vdot = p * w - r * u + Fy / m          # Eq. 2
    wdot = q * u - p * v + Fz / m          # Eq. 3
    G1, G2, G3, G4, G5, G6 = airframe.mass.gammas()
    mp = airframe.mass
    pdot = G1 * p * q - G2 * q * r + G3 * l + G4 * n                                   # Eq. 4
    qdot = (M - p * r * (mp.Ixx_kgm2 - mp.Izz_kgm2) - mp.Ixz_kgm2 * (p * p - r * r)) / mp.Iyy_kgm2  # Eq. 5
    rdot = G5 * p * q - G1 * q * r + G4 * l + G6 * n                                   # Eq. 6
    new_adot = (ua * wdot - wa * udot) / mUW
    Vtdot = (ua * udot + va * vdot + wa * wdot) / Vt
    new_bdot = (vdot * Vt - va * Vtdot) / (Vt * x.sqrt(mUW))
    return udot, vdot, wdot, pdot, qdot, rdot, new_adot, new_bdot


def derivatives(state, controls, wind, airframe: Airframe, *, literal_paper_wind: bool = False,
                alphadot_iterations: int = 30) -> np.ndarray:
    """State derivative (12) plus alpha-dot and beta-dot, shape (..., 14).
    ``alphadot_iterations=0`` evaluates with alpha-dot = beta-dot = 0 in the forces."""
    x = np.asarray(state, dtype=float)
    ctrl = np.asarray(controls, dtype=float)
    wind = np.asarray(wind, dtype=float)
    kw = dict(u_b_mps=x[..., U], v_b_mps=x[..., V_], w_b_mps=x[..., W], p_radps=x[..., P_],
              q_radps=x[..., Q], r_radps=x[..., R], phi_rad=x[..., PHI], theta_rad=x[..., THETA],
              psi_rad=x[..., PSI], altitude_m=-x[..., D], elevator_rad=ctrl[..., 0],
              aileron_rad=ctrl[..., 1], rudder_rad=ctrl[..., 2], throttle=ctrl[..., 3],
              wind_n_mps=wind[..., 0], wind_e_mps=wind[..., 1], wind_d_mps=wind[..., 2],
              literal_paper_wind=literal_paper_wind)
    adot = bdot = 0.0
    for _ in range(alphadot_iterations):
        out = body_accelerations_components(airframe, alphadot_radps=adot, betadot_radps=bdot, **kw)
        done = np.all(np.abs(out[6] - adot) <= 1e-15 * (1 + np.abs(out[6]))) and \
            np.all(np.abs(out[7] - bdot) <= 1e-15 * (1 + np.abs(out[7])))
        adot, bdot = out[6], out[7]
        if done:
            break
    out = body_accelerations_components(airframe, alphadot_radps=adot, betadot_radps=bdot, **kw)
    if alphadot_iterations == 0:
        out = out[:6] + (np.zeros_like(out[6]), np.zeros_like(out[7]))
    phi, theta, psi = kw["phi_rad"], kw["theta_rad"], kw["psi_rad"]
    phidot, thetadot, psidot = euler_rates(kw["p_radps"], kw["q_radps"], kw["r_radps"], phi, theta)
    pos_dot = body_to_ned(x[..., 0:3], phi, theta, psi)
    shape = np.broadcast_shapes(x.shape[:-1], ctrl.shape[:-1], wind.shape[:-1])
    cols = [np.broadcast_to(c, shape) for c in out[:6] + (phidot, thetadot, psidot)]
    cols += [np.broadcast_to(pos_dot[..., k], shape) for k in range(3)]
    cols += [np.broadcast_to(out[6], shape), np.broadcast_to(out[7], shape)]
    return np.stack(cols, -1)
