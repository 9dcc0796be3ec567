"""Reference frames and rotations (the paper's Eqs. 12-15, plus the yaw rotation the paper
leaves out). Pure functions, radians, vectorised over leading axes.

Frames: NED (north-east-down, local earth), body (x forward, y right, z down), wind
(x along the air-relative velocity). ``C_bn`` maps NED components to body components.
"""

from __future__ import annotations

import numpy as np

from .scalar import ops


def R_phi(phi):
    """Roll rotation, Eq. 14 (NED-side vector to body), shape (..., 3, 3)."""
    c, s = np.cos(phi), np.sin(phi)
    o, z = np.ones_like(c), np.zeros_like(c)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, s], -1), np.stack([z, -s, c], -1)], -2)


def R_theta(theta):
    """Pitch rotation, Eq. 15."""
    c, s = np.cos(theta), np.sin(theta)
    o, z = np.ones_like(c), np.zeros_like(c)
    return np.stack([np.stack([c, z, -s], -1), np.stack([z, o, z], -1), np.stack([s, z, c], -1)], -2)


def R_psi(psi):
    """Yaw rotation (not printed in the paper; docs/paper-departures.md §1)."""
    c, s = np.cos(psi), np.sin(psi)
    o, z = np.ones_like(c), np.zeros_like(c)
    return np.stack([np.stack([c, s, z], -1), np.stack([-s, c, z], -1), np.stack([z, z, o], -1)], -2)


def _dcm_elements(phi, theta, psi):
    """The nine elements of C_bn = R_phi R_theta R_psi, multiplied out (row-major)."""
    x = ops(phi, theta, psi)
    return dcm_elements_trig(x.cos(phi), x.sin(phi), x.cos(theta), x.sin(theta), x.cos(psi), x.sin(psi))


def dcm_elements_trig(cf, sf, ct, st, cs, ss):
    """The nine elements of C_bn (row-major) from the cosines and sines of phi, theta, psi
    (for a caller that has them already, e.g. of a fixed heading)."""
    return (ct * cs, ct * ss, -st,
            sf * st * cs - cf * ss, sf * st * ss + cf * cs, sf * ct,
            cf * st * cs + sf * ss, cf * st * ss - sf * cs, cf * ct)


def C_bn(phi, theta, psi):
    """Direction cosine matrix NED -> body: C_bn = R_phi R_theta R_psi (3-2-1 Euler)."""
    phi, theta, psi = np.broadcast_arrays(np.asarray(phi, float), np.asarray(theta, float),
                                          np.asarray(psi, float))
    e = _dcm_elements(phi, theta, psi)
    out = np.empty(phi.shape + (9,))
    for k in range(9):
        out[..., k] = e[k]
    return out.reshape(phi.shape + (3, 3))


def ned_to_body_components(n, e, d, phi, theta, psi):
    """Body components (x, y, z) of the NED vector (n, e, d), as separate arrays."""
    return dcm_apply(_dcm_elements(phi, theta, psi), n, e, d)


def dcm_apply(c, n, e, d):
    """Body components (x, y, z) of the NED vector (n, e, d) for the elements ``c`` of C_bn
    (`dcm_elements_trig`)."""
    return (c[0] * n + c[1] * e + c[2] * d, c[3] * n + c[4] * e + c[5] * d, c[6] * n + c[7] * e + c[8] * d)


def body_to_ned_components(x, y, z, phi, theta, psi):
    """NED components (n, e, d) of the body vector (x, y, z), as separate arrays (or floats):
    the transpose of `ned_to_body_components`."""
    c = _dcm_elements(phi, theta, psi)
    return (c[0] * x + c[3] * y + c[6] * z, c[1] * x + c[4] * y + c[7] * z, c[2] * x + c[5] * y + c[8] * z)


def C_bw(alpha, beta):
    """Wind -> body, Eq. 12 (R_BW): F_b = C_bw @ (-D, Y, -L)."""
    ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
    z = np.zeros_like(ca)
    return np.stack([np.stack([ca * cb, -ca * sb, -sa], -1),
                     np.stack([sb, cb, z], -1),
                     np.stack([sa * cb, -sa * sb, ca], -1)], -2)


def ned_to_body(vec_ned, phi, theta, psi):
    """Components of a NED vector in body axes [same unit as input]."""
    return (C_bn(phi, theta, psi) @ np.asarray(vec_ned, float)[..., None])[..., 0]


def body_to_ned(vec_b, phi, theta, psi):
    """Components of a body vector in NED axes."""
    return (np.swapaxes(C_bn(phi, theta, psi), -1, -2) @ np.asarray(vec_b, float)[..., None])[..., 0]


def air_relative_body(v_b, wind_ned, phi, theta, psi, *, literal_paper: bool = False):
    """Air-relative velocity in body axes [m/s].

    Correct form (default): ``v_air_b = v_b - C_bn @ w_ned``. With ``literal_paper=True``
    the paper's Eqs. 18/22/23 as printed: NED wind components subtracted from body
    components (``u - W_n``, ...), right only when phi = theta = psi = 0 (docs/paper-departures.md §1).
    """
    v_b = np.asarray(v_b, dtype=float)
    wind_ned = np.asarray(wind_ned, dtype=float)
    if literal_paper:
        return v_b - wind_ned
    return v_b - ned_to_body(wind_ned, phi, theta, psi)


def airdata(v_air_b):
    """True airspeed V [m/s], alpha [rad], beta [rad] from the air-relative body velocity
    (Eqs. 18, 22, 23: alpha = atan2(w, u), beta = asin(v / V))."""
    v_air_b = np.asarray(v_air_b, dtype=float)
    u, v, w = v_air_b[..., 0], v_air_b[..., 1], v_air_b[..., 2]
    V = np.sqrt(u * u + v * v + w * w)
    return V, np.arctan2(w, u), np.arcsin(np.clip(v / V, -1.0, 1.0))


def euler_rates(p, q, r, phi, theta):
    """Euler angle rates (phidot, thetadot, psidot) [rad/s], Eqs. 7-9."""
    sp, cp, tt, sec = np.sin(phi), np.cos(phi), np.tan(theta), 1.0 / np.cos(theta)
    return (p + q * sp * tt + r * cp * tt, q * cp - r * sp, (q * sp + r * cp) * sec)


def ground_velocity_ned(airspeed, gamma, track, wind_ned):
    """Ground velocity G [m/s, NED] along the unit vector of (gamma, track), ground
    referenced, such that |G - W| = airspeed. Returns (G, ground_speed); ground_speed is
    NaN where no such G exists (wind stronger than airspeed along that direction)."""
    airspeed = np.asarray(airspeed, dtype=float)
    wind_ned = np.asarray(wind_ned, dtype=float)
    e = np.stack([np.cos(gamma) * np.cos(track), np.cos(gamma) * np.sin(track), -np.sin(gamma)], -1)
    # |s e - W|^2 = V^2  ->  s^2 - 2 s (e.W) + |W|^2 - V^2 = 0, take the larger root
    eW = np.sum(e * wind_ned, -1)
    disc = eW * eW - np.sum(wind_ned * wind_ned, -1) + airspeed * airspeed
    s = eW + np.sqrt(np.where(disc >= 0, disc, np.nan))
    s = np.where(s > 0, s, np.nan)
    return s[..., None] * e, s


def wrap_angle(a):
    """Angle wrapped to [-pi, pi) [rad]."""
    return (np.asarray(a, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi
