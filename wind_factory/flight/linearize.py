"""Derivatives of a JSBSim model at a trim, measured on the model itself (central
differences of the six body accelerations at frozen states, `wind_factory.jsbsim.state.evaluate`): what
`autopilot.design_gains` needs to turn closed-loop targets into gains, for any airframe.

Also the dead width (hysteresis) of each control path, command to surface
(`wind_factory.jsbsim.actuators`): frozen evaluations do not see it.

Air-relative perturbations (alpha, beta, airspeed) are made on the air-relative body
velocity and rotated back to the earth-relative one, so that the wind stays as trimmed.
"""

from __future__ import annotations

import math

import numpy as np

from ..jsbsim import engines as jeng
from ..jsbsim import state as jst
from ..jsbsim.actuators import command_backlash
from ..jsbsim.properties import P, get
from ..model.frames import C_bn
from ..trim.spec import TrimResult
from .autopilot import Linearization

#: central-difference steps: rates [rad/s], angles [rad], airspeed [m/s], commands [-]
STEP_RATE = 0.01
STEP_ANGLE = math.radians(0.5)
STEP_SPEED = 0.2
STEP_CMD = 0.01


def linearize(fdm, trim: TrimResult, *, latitude_deg: float = 0.0,
              longitude_deg: float = 0.0) -> Linearization:
    """Derivatives at ``trim`` (a converged `TrimResult`) on the open FDM ``fdm``."""
    if not trim.converged:
        raise ValueError(f"linearize: the trim did not converge ({trim.fail_reason})")
    s = trim.spec
    engines = jeng.propulsion_info(fdm)
    steady = jeng.engines_need_steady_state(fdm)
    wind = np.asarray(s.wind_ned_mps, float)
    C = C_bn(trim.phi_rad, trim.theta_rad, trim.psi_rad)
    w_b = C @ wind
    base = dict(phi_rad=trim.phi_rad, theta_rad=trim.theta_rad, psi_rad=trim.psi_rad, u_b_mps=trim.u_b_mps,
                v_b_mps=trim.v_b_mps, w_b_mps=trim.w_b_mps, p_radps=0.0, q_radps=0.0, r_radps=0.0,
                altitude_m=s.altitude_m, latitude_deg=latitude_deg, longitude_deg=longitude_deg,
                wind_ned_mps=tuple(wind),
                elevator_cmd=trim.elevator_cmd, aileron_cmd=trim.aileron_cmd,
                rudder_cmd=trim.rudder_cmd, throttle=trim.throttle)

    def acc(**over) -> np.ndarray:
        st = jst.FrozenState(**{**base, **over})
        return jst.evaluate(fdm, st, steady_engines=steady, engines=engines)

    def air_state(V, alpha, beta) -> dict:
        v_air = np.array([V * math.cos(alpha) * math.cos(beta), V * math.sin(beta),
                          V * math.sin(alpha) * math.cos(beta)])
        v = v_air + w_b
        return dict(u_b_mps=float(v[0]), v_b_mps=float(v[1]), w_b_mps=float(v[2]))

    def d(key: str, h: float, idx: int, **kw) -> float:
        x0 = base[key]
        return float((acc(**{key: x0 + h})[idx] - acc(**{key: x0 - h})[idx]) / (2 * h))

    V, a0, b0 = s.airspeed_mps, trim.alpha_rad, trim.beta_rad

    def d_air(which: str, h: float, idx: int) -> float:
        lo = {"V": (V - h, a0, b0), "alpha": (V, a0 - h, b0), "beta": (V, a0, b0 - h)}[which]
        hi = {"V": (V + h, a0, b0), "alpha": (V, a0 + h, b0), "beta": (V, a0, b0 + h)}[which]
        return float((acc(**air_state(*hi))[idx] - acc(**air_state(*lo))[idx]) / (2 * h))

    u, v, w, p, q, r = range(6)
    lin = dict(
        L_p=d("p_radps", STEP_RATE, p), L_da=d("aileron_cmd", STEP_CMD, p),
        M_q=d("q_radps", STEP_RATE, q), M_alpha=d_air("alpha", STEP_ANGLE, q),
        M_de=d("elevator_cmd", STEP_CMD, q),
        N_r=d("r_radps", STEP_RATE, r), N_beta=d_air("beta", STEP_ANGLE, r),
        N_dr=d("rudder_cmd", STEP_CMD, r),
        Y_beta=d_air("beta", STEP_ANGLE, v), Y_dr=d("rudder_cmd", STEP_CMD, v),
        X_u=d_air("V", STEP_SPEED, u), X_dt=d("throttle", STEP_CMD, u),
        airspeed_mps=V, qbar_pa=0.5 * get(fdm, P.rho) * V * V, alpha_rad=a0, theta_rad=trim.theta_rad,
        elevator_cmd=trim.elevator_cmd, aileron_cmd=trim.aileron_cmd, rudder_cmd=trim.rudder_cmd,
        throttle=trim.throttle)
    # last: it runs the FDM in time (rigid body frozen) for the actuators' dead widths
    width = command_backlash(fdm, jst.FrozenState(**base))
    return Linearization(**lin, elevator_backlash=width["elevator"], aileron_backlash=width["aileron"],
                         rudder_backlash=width["rudder"])
