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

from dataclasses import dataclass

import numpy as np

from . import atmosphere
from .aerodynamics import forces_moments_components
from .airframe import Airframe
from .atmosphere import G0_MPS2
from .frames import body_to_ned, dcm_apply, euler_rates, ned_to_body_components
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


@dataclass(frozen=True, slots=True)
class BodyState:
    """What the body accelerations depend on of the state (floats or arrays that
    broadcast): earth-relative velocity in body axes, body rates, attitude, altitude."""
    u_b_mps: float | np.ndarray
    v_b_mps: float | np.ndarray
    w_b_mps: float | np.ndarray
    p_radps: float | np.ndarray
    q_radps: float | np.ndarray
    r_radps: float | np.ndarray
    phi_rad: float | np.ndarray
    theta_rad: float | np.ndarray
    psi_rad: float | np.ndarray
    altitude_m: float | np.ndarray


@dataclass(frozen=True, slots=True)
class Controls:
    """Surface deflections [rad] and throttle [0-1] (floats or arrays that broadcast)."""
    elevator_rad: float | np.ndarray
    aileron_rad: float | np.ndarray
    rudder_rad: float | np.ndarray
    throttle: float | np.ndarray


@dataclass(frozen=True, slots=True)
class AttitudeTrig:
    """cos and sin of a state's phi and theta and the nine elements of its C_bn
    (`frames.dcm_elements_trig`), for a caller that has them already (the batched trim:
    computed once for the velocity, the wind and gravity). The same numbers as computing
    them from the state's angles."""
    cos_phi: float | np.ndarray
    sin_phi: float | np.ndarray
    cos_theta: float | np.ndarray
    sin_theta: float | np.ndarray
    dcm: tuple


def _air_relative(s: BodyState, wind_ned_mps, literal_paper_wind: bool, trig: AttitudeTrig | None = None):
    """The air-relative velocity in body axes (ua, va, wa): the wind rotated into body axes
    (or, ``literal_paper_wind``, subtracted component by component as the paper writes it)."""
    wind_n, wind_e, wind_d = wind_ned_mps
    if literal_paper_wind:
        return s.u_b_mps - wind_n, s.v_b_mps - wind_e, s.w_b_mps - wind_d
    if trig is not None:
        wx, wy, wz = dcm_apply(trig.dcm, wind_n, wind_e, wind_d)
    else:
        wx, wy, wz = ned_to_body_components(wind_n, wind_e, wind_d, s.phi_rad, s.theta_rad, s.psi_rad)
    return s.u_b_mps - wx, s.v_b_mps - wy, s.w_b_mps - wz


def _body_forces_moments(airframe: Airframe, s: BodyState, c: Controls, air, rho_kgpm3, lags_radps,
                         trig: AttitudeTrig | None = None, g_mps2=None):
    """The total force (Fx, Fy, Fz) [N] and moment (L_roll, M, n) [N m] in body axes about the
    CG: aerodynamics (with the arms of a CG off the reference point), thrust, gravity.
    ``air``: (airspeed [m/s], alpha, beta [rad]); ``lags_radps``: (alpha-dot, beta-dot) in the forces."""
    Vt, alpha, beta = air
    alphadot_radps, betadot_radps = lags_radps
    Fx, Fy, Fz, L_roll, M, n = forces_moments_components(
        airframe, rho_kgpm3=rho_kgpm3, airspeed_mps=Vt, alpha_rad=alpha, beta_rad=beta,
        p_radps=s.p_radps, q_radps=s.q_radps, r_radps=s.r_radps, alphadot_radps=alphadot_radps,
        betadot_radps=betadot_radps, elevator_rad=c.elevator_rad, aileron_rad=c.aileron_rad,
        rudder_rad=c.rudder_rad)
    m = airframe.mass.m_kg
    g = gravity_mps2(airframe, s.altitude_m) if g_mps2 is None else g_mps2
    # Eq. 13: gravity in body axes, R_phi R_theta (0, 0, m g); Eq. 16: thrust along x
    if trig is None:
        theta, phi = s.theta_rad, s.phi_rad
        x = ops(theta, phi)
        ct, st, cf, sf = x.cos(theta), x.sin(theta), x.cos(phi), x.sin(phi)
    else:
        ct, st, cf, sf = trig.cos_theta, trig.sin_theta, trig.cos_phi, trig.sin_phi
    T = thrust_N(airframe, c.throttle, Vt, rho_kgpm3)
    ra, rt = airframe.aero_arm_b_m, airframe.thrust_arm_b_m
    if any(ra):   # moment of the aerodynamic force about a CG off the reference point
        L_roll = L_roll + ra[1] * Fz - ra[2] * Fy
        M = M + ra[2] * Fx - ra[0] * Fz
        n = n + ra[0] * Fy - ra[1] * Fx
    if any(rt):   # thrust (T, 0, 0) applied off the CG
        M = M + rt[2] * T
        n = n - rt[1] * T
    Fx = Fx - m * g * st + T
    Fy = Fy + m * g * sf * ct
    Fz = Fz + m * g * cf * ct
    return Fx, Fy, Fz, L_roll, M, n


def _rigid_body(airframe: Airframe, s: BodyState, Fx, Fy, Fz, L_roll, M, n):
    """Eqs. 1-6: (udot, vdot, wdot, pdot, qdot, rdot) from the force and moment."""
    u, v, w = s.u_b_mps, s.v_b_mps, s.w_b_mps
    p, q, r = s.p_radps, s.q_radps, s.r_radps
    m = airframe.mass.m_kg
    udot = r * v - q * w + Fx / m          # Eq. 1
    vdot = p * w - r * u + Fy / m          # Eq. 2
    wdot = q * u - p * v + Fz / m          # Eq. 3
    G1, G2, G3, G4, G5, G6 = airframe.mass.gammas()
    mp = airframe.mass
    pdot = G1 * p * q - G2 * q * r + G3 * L_roll + G4 * n                                   # Eq. 4
    qdot = (M - p * r * (mp.Ixx_kgm2 - mp.Izz_kgm2) - mp.Ixz_kgm2 * (p * p - r * r)) / mp.Iyy_kgm2  # Eq. 5
    rdot = G5 * p * q - G1 * q * r + G4 * L_roll + G6 * n                                   # Eq. 6
    return udot, vdot, wdot, pdot, qdot, rdot


def body_accelerations_components(airframe: Airframe, state: BodyState, controls: Controls, wind_ned_mps,
                                  *, alphadot_radps=0.0, betadot_radps=0.0,
                                  literal_paper_wind: bool = False, rho_kgpm3=None,
                                  trig: AttitudeTrig | None = None, fns=None, g_mps2=None):
    """Eqs. 1-6 component by component (arrays or floats): returns
    (udot, vdot, wdot [m/s^2], pdot, qdot, rdot [rad/s^2], alphadot, betadot [rad/s]),
    where the last two are the rates implied by these accelerations (given the alpha-dot
    and beta-dot that enter the forces). ``state.(u, v, w)_b``: earth-relative velocity in
    body axes; ``wind_ned_mps``: its components (W_n, W_e, W_d), each a float or an array,
    the direction the air moves. ``rho_kgpm3``: the US76 density at ``state.altitude_m``,
    when the caller has it already; ``trig``: the state's attitude's cos, sin and C_bn
    (`AttitudeTrig`), when the caller has them. ``fns``: the elementary functions to use
    (`scalar.TWIN` for a one-row twin of a batch; default: `scalar.ops`'s choice); ``g_mps2``:
    g at ``state.altitude_m`` when the caller has it (`gravity_mps2`)."""
    ua, va, wa = _air_relative(state, wind_ned_mps, literal_paper_wind, trig)
    x = ops(ua, va, wa) if fns is None else fns
    mUW = ua * ua + wa * wa
    Vt = x.sqrt(mUW + va * va)
    alpha = x.atan2(wa, ua)
    beta = x.atan2(va, x.sqrt(mUW))
    if rho_kgpm3 is None:
        rho_kgpm3 = atmosphere.density_kgpm3(state.altitude_m)
    loads = _body_forces_moments(airframe, state, controls, (Vt, alpha, beta), rho_kgpm3,
                                 (alphadot_radps, betadot_radps), trig, g_mps2)
    udot, vdot, wdot, pdot, qdot, rdot = _rigid_body(airframe, state, *loads)
    # the alpha-dot and beta-dot these accelerations imply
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
    state_b = BodyState(x[..., U], x[..., V_], x[..., W], x[..., P_], x[..., Q], x[..., R],
                        x[..., PHI], x[..., THETA], x[..., PSI], -x[..., D])
    ctl = Controls(ctrl[..., 0], ctrl[..., 1], ctrl[..., 2], ctrl[..., 3])
    wind_c = (wind[..., 0], wind[..., 1], wind[..., 2])

    def accelerations(adot, bdot):
        return body_accelerations_components(airframe, state_b, ctl, wind_c, alphadot_radps=adot,
                                             betadot_radps=bdot, literal_paper_wind=literal_paper_wind)

    adot = bdot = 0.0
    for _ in range(alphadot_iterations):
        out = accelerations(adot, bdot)
        done = np.all(np.abs(out[6] - adot) <= 1e-15 * (1 + np.abs(out[6]))) and \
            np.all(np.abs(out[7] - bdot) <= 1e-15 * (1 + np.abs(out[7])))
        adot, bdot = out[6], out[7]
        if done:
            break
    out = accelerations(adot, bdot)
    if alphadot_iterations == 0:
        out = out[:6] + (np.zeros_like(out[6]), np.zeros_like(out[7]))
    phi, theta, psi = state_b.phi_rad, state_b.theta_rad, state_b.psi_rad
    phidot, thetadot, psidot = euler_rates(state_b.p_radps, state_b.q_radps, state_b.r_radps, phi, theta)
    pos_dot = body_to_ned(x[..., 0:3], phi, theta, psi)
    shape = np.broadcast_shapes(x.shape[:-1], ctrl.shape[:-1], wind.shape[:-1])
    cols = [np.broadcast_to(c, shape) for c in out[:6] + (phidot, thetadot, psidot)]
    cols += [np.broadcast_to(pos_dot[..., k], shape) for k in range(3)]
    cols += [np.broadcast_to(out[6], shape), np.broadcast_to(out[7], shape)]
    return np.stack(cols, -1)
