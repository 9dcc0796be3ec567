"""Random frozen states spanning the envelope, for the in-house vs JSBSim comparisons."""

import numpy as np

from wind_factory.jsbsim.state import FrozenState
from wind_factory.model import frames


def random_state(rng, i) -> FrozenState:
    V = rng.uniform(20.0, 35.0)
    h = rng.uniform(100.0, 2000.0)
    phi, theta = rng.uniform(-0.5, 0.5), rng.uniform(-0.3, 0.3)
    # headings: the eight principal ones, each with a little noise, then anything
    psi = (i % 8) * np.pi / 4 + rng.normal(0, 0.02) if i < 80 else rng.uniform(0.0, 2 * np.pi)
    alpha, beta = rng.uniform(-0.1, 0.2), rng.uniform(-0.2, 0.2)
    v_air = V * np.array([np.cos(alpha) * np.cos(beta), np.sin(beta), np.sin(alpha) * np.cos(beta)])
    if i % 10 == 9:
        wind = np.zeros(3)
    else:   # up to 15 m/s horizontal from any direction, +-3 m/s vertical
        ang, spd = rng.uniform(0, 2 * np.pi), 15.0 * np.sqrt(rng.uniform())
        wind = np.array([spd * np.cos(ang), spd * np.sin(ang), rng.uniform(-3.0, 3.0)])
    v_b = v_air + frames.ned_to_body(wind, phi, theta, psi)
    p, q, r = rng.uniform(-0.3, 0.3, 3)
    de, da, dr = rng.uniform(-0.8, 0.8, 3)
    return FrozenState(phi_rad=phi, theta_rad=theta, psi_rad=psi, u_b_mps=v_b[0], v_b_mps=v_b[1],
                           w_b_mps=v_b[2], p_radps=p, q_radps=q, r_radps=r, altitude_m=h,
                           wind_ned_mps=tuple(wind),
                           elevator_cmd=de, aileron_cmd=da, rudder_cmd=dr,
                           throttle=rng.uniform(0.0, 1.0))
