"""The analytic Jacobian of the in-house trim residual (`inhouse.InhouseSolver._residual`,
the paper's Eqs. 1-24 at p = q = r = 0, alpha-dot = beta-dot = 0, scaled by
`equations.RESIDUAL_SCALE`) with respect to the unknowns z (`equations.UNKNOWNS`).

Why it is simple: the ground velocity G and the wind W are fixed by the spec, so the
air-relative velocity in body axes is C_bn(phi, theta, psi) (G - W): the airspeed, hence
the dynamic pressure, does not depend on z; the attitude moves alpha and beta only through
the rotation, and gravity directly. The controls enter the coefficients linearly, the
throttle the thrust only. One definition for one spec on Python floats (`jacobian_row`,
what a Newton step on one spec can afford: numpy's per-call overhead on 6-vectors costs
more than the arithmetic) and for a batch on arrays (`jacobian_batch`): the same
expressions, written once (`_entries_angles` on an `AngleTerms`) over
`wind_factory.model.scalar`'s namespaces.

Checked against central differences of the residual in tests/test_trim_jacobian.py.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..model.airframe import Airframe
from ..model.dynamics import gravity_mps2
from ..model.propulsion import thrust_N
from ..model.scalar import ARRAY, SCALAR, TWIN
from . import equations as eq

if TYPE_CHECKING:
    from .one_spec import SpecRow

_SCALE = [float(s) for s in eq.RESIDUAL_SCALE]
_INV_SCALE = [1.0 / s for s in _SCALE]
#: half-width of the central difference that gives the thrust law's slope d T / d throttle
#: (the law is a function of the throttle alone at a fixed airspeed and density; exact to
#: round-off for the paper level's linear law)
THRUST_SLOPE_STEP = 1e-6


def thrust_slope_N(airframe: Airframe, throttle, airspeed_mps=None, rho_kgpm3=None):
    """d T / d throttle [N] at an airspeed and density: central difference of
    `propulsion.thrust_N`."""
    h = THRUST_SLOPE_STEP
    return (thrust_N(airframe, throttle + h, airspeed_mps, rho_kgpm3)
            - thrust_N(airframe, throttle - h, airspeed_mps, rho_kgpm3)) / (2.0 * h)


@dataclass(frozen=True)
class AngleTerms:
    """Where the Jacobian is taken: the attitude, the controls and the air-relative velocity
    A = G - W of one spec (Python floats) or of a batch (arrays of shape (n,))."""
    crab: bool | np.ndarray      # lateral mode 'crab': psi is the second unknown (else phi)
    phi_rad: float | np.ndarray
    theta_rad: float | np.ndarray
    psi_rad: float | np.ndarray
    elevator_rad: float | np.ndarray
    aileron_rad: float | np.ndarray
    rudder_rad: float | np.ndarray
    throttle: float | np.ndarray
    air_n_mps: float | np.ndarray  # A = G - W, NED
    air_e_mps: float | np.ndarray
    air_d_mps: float | np.ndarray
    rho_kgpm3: float | np.ndarray
    g_mps2: float | np.ndarray


@dataclass(frozen=True, slots=True)
class _Air:
    """The air-relative velocity in body axes, its angles and their derivatives by the
    rotation's unknowns (theta, and phi or psi)."""
    ua: float | np.ndarray
    va: float | np.ndarray
    wa: float | np.ndarray
    mUW: float | np.ndarray      # ua^2 + wa^2
    V2: float | np.ndarray       # airspeed^2
    s: float | np.ndarray        # sqrt(mUW)
    alpha: float | np.ndarray
    beta: float | np.ndarray
    d_theta: tuple               # d(ua, va, wa)/d theta
    d_second: tuple              # d(ua, va, wa)/d phi (sideslip) or d psi (crab)

    def angle_rates(self, d):
        """d(alpha, beta) for the body velocity moving by d = (dua, dva, dwa)."""
        ua, va, wa, mUW, s = self.ua, self.va, self.wa, self.mUW, self.s
        dua, dva, dwa = d
        return (ua * dwa - wa * dua) / mUW, (s * dva - va * (ua * dua + wa * dwa) / s) / self.V2


def _air(x, t: AngleTerms) -> _Air:
    """C_bn (frames._dcm_elements) and its derivatives by theta, phi, psi, applied to A."""
    cf, sf = x.cos(t.phi_rad), x.sin(t.phi_rad)
    ct, st = x.cos(t.theta_rad), x.sin(t.theta_rad)
    cs, ss = x.cos(t.psi_rad), x.sin(t.psi_rad)
    An, Ae, Ad = t.air_n_mps, t.air_e_mps, t.air_d_mps
    c = (ct * cs, ct * ss, -st,
         sf * st * cs - cf * ss, sf * st * ss + cf * cs, sf * ct,
         cf * st * cs + sf * ss, cf * st * ss - sf * cs, cf * ct)
    d_th = (-st * cs, -st * ss, -ct,
            sf * ct * cs, sf * ct * ss, -sf * st,
            cf * ct * cs, cf * ct * ss, -cf * st)

    def d_phi():
        return (0.0, 0.0, 0.0,
                cf * st * cs + sf * ss, cf * st * ss - sf * cs, cf * ct,
                -sf * st * cs + cf * ss, -sf * st * ss - cf * cs, -sf * ct)

    def d_psi():
        return (-ct * ss, ct * cs, 0.0,
                -sf * st * ss - cf * cs, sf * st * cs - cf * ss, 0.0,
                -cf * st * ss + sf * cs, cf * st * cs + sf * ss, 0.0)

    def rot(e):
        return (e[0] * An + e[1] * Ae + e[2] * Ad, e[3] * An + e[4] * Ae + e[5] * Ad,
                e[6] * An + e[7] * Ae + e[8] * Ad)

    ua, va, wa = rot(c)
    if x is not ARRAY:   # (one spec: the rotation of its own lateral mode; a batch: both, selected)
        d2 = rot(d_psi() if t.crab else d_phi())
    else:
        d2 = tuple(x.where(t.crab, p, q) for p, q in zip(rot(d_psi()), rot(d_phi()), strict=True))
    mUW = ua * ua + wa * wa
    V2 = mUW + va * va
    s = x.sqrt(mUW)
    return _Air(ua, va, wa, mUW, V2, s, x.atan2(wa, ua), x.atan2(va, s), rot(d_th), d2)


@dataclass(frozen=True, slots=True)
class _Loads:
    """The forces' and moments' partial derivatives at the point: by alpha, beta (rotation
    R_BW, Eq. 11) and by CL and CY (CD = CD0 + k CL^2 follows CL), body axes; what a
    column of the Jacobian combines."""
    PxL: float | np.ndarray
    PxY: float | np.ndarray
    Xa: float | np.ndarray
    Xb: float | np.ndarray
    PyL: float | np.ndarray
    PyY: float | np.ndarray
    Yb: float | np.ndarray
    PzL: float | np.ndarray
    PzY: float | np.ndarray
    Za: float | np.ndarray
    Zb: float | np.ndarray
    kF: float                    # 1 / (m scale) of the translational rows
    qSb: float | np.ndarray
    qSc: float | np.ndarray
    ra: tuple                    # aerodynamic reference point from the CG, body [m]
    rt: tuple                    # thrust point from the CG, body [m]
    arms: bool
    CLa: float
    CYb: float
    Clb: float
    Cmal: float
    Cnb: float
    G3: float
    G4: float
    G6: float
    Iyy: float

    def column(self, dal, dbe, dCL, dCY, dCl, dCm, dCn, dFx_extra, dFy_extra, dFz_extra, dT=None):
        """d(udot..rdot)/dz_j scaled, for alpha, beta moving by (dal, dbe), the coefficients
        by the direct parts dC*, gravity by dF*_extra and the thrust by dT."""
        cl = self.CLa * dal + dCL
        cy = self.CYb * dbe + dCY
        ax = self.PxL * cl + self.PxY * cy + self.Xa * dal + self.Xb * dbe
        ay = self.PyL * cl + self.PyY * cy + self.Yb * dbe
        az = self.PzL * cl + self.PzY * cy + self.Za * dal + self.Zb * dbe
        dl = self.qSb * (self.Clb * dbe + dCl)
        dM = self.qSc * (self.Cmal * dal + dCm)
        dn = self.qSb * (self.Cnb * dbe + dCn)
        if self.arms:   # the aerodynamic force about a CG off the reference point, thrust off the CG
            ra, rt = self.ra, self.rt
            dl = dl + ra[1] * az - ra[2] * ay
            dM = dM + ra[2] * ax - ra[0] * az
            dn = dn + ra[0] * ay - ra[1] * ax
            if dT is not None:
                dM = dM + rt[2] * dT
                dn = dn - rt[1] * dT
        if dT is not None:
            dFx_extra = dFx_extra + dT
        kF, G3, G4, G6 = self.kF, self.G3, self.G4, self.G6
        return ((ax + dFx_extra) * kF, (ay + dFy_extra) * kF, (az + dFz_extra) * kF,
                (G3 * dl + G4 * dn) * _INV_SCALE[3], dM / self.Iyy * _INV_SCALE[4],
                (G4 * dl + G6 * dn) * _INV_SCALE[5])


def _loads(x, af: Airframe, t: AngleTerms, air: _Air) -> _Loads:
    """The aerodynamic forces at the point and their partial derivatives (`_Loads`)."""
    a, geo = af.aero, af.geometry
    alpha, beta = air.alpha, air.beta
    qS = 0.5 * t.rho_kgpm3 * air.V2 * geo.S_m2
    k = af.k_induced
    CL = a.CL0 + a.CLalpha * alpha + a.CLde * t.elevator_rad
    CD = a.CD0 + k * CL * CL
    CY = a.CY0 + a.CYda * t.aileron_rad + a.CYdr * t.rudder_rad + a.CYbeta * beta
    L, D, Y = qS * CL, qS * CD, qS * CY
    ca, sa = x.cos(alpha), x.sin(alpha)
    cb, sb = x.cos(beta), x.sin(beta)
    _G1, _G2, G3, G4, _G5, G6 = af.mass.gammas()
    kCL2 = 2.0 * k * CL
    PxL, PxY = qS * (sa - kCL2 * ca * cb), -qS * ca * sb
    Xa, Xb = L * ca + D * sa * cb + Y * sa * sb, D * ca * sb - Y * ca * cb
    PyL, PyY, Yb = -qS * kCL2 * sb, qS * cb, -D * cb - Y * sb
    PzL, PzY = qS * (-kCL2 * sa * cb - ca), -qS * sa * sb
    Za, Zb = -D * ca * cb - Y * ca * sb + L * sa, D * sa * sb - Y * sa * cb
    kF = _INV_SCALE[0] / af.mass.m_kg               # (the three translational scales are alike)
    ra, rt = af.aero_arm_b_m, af.thrust_arm_b_m
    return _Loads(PxL, PxY, Xa, Xb, PyL, PyY, Yb, PzL, PzY, Za, Zb, kF, qS * geo.b_m, qS * geo.c_m,
                  ra, rt, any(ra) or any(rt), a.CLalpha, a.CYbeta, a.Clbeta, a.Cmalpha, a.Cnbeta,
                  G3, G4, G6, af.mass.Iyy_kgm2)


def _columns(x, af: Airframe, t: AngleTerms, air: _Air, ld: _Loads, zero, thrust_slope=None):
    """The six columns d r / d z_j of the residual at alpha-dot = beta-dot = 0."""
    a = af.aero
    mg = af.mass.m_kg * t.g_mps2
    cf, sf = x.cos(t.phi_rad), x.sin(t.phi_rad)
    ct, st = x.cos(t.theta_rad), x.sin(t.theta_rad)
    crab, column = t.crab, ld.column
    dal_t, dbe_t = air.angle_rates(air.d_theta)
    dal_2, dbe_2 = air.angle_rates(air.d_second)
    if thrust_slope is None:
        dT = thrust_slope_N(af, t.throttle, x.sqrt(air.V2), t.rho_kgpm3)
    else:
        dT = thrust_slope + zero
    return (
        # theta: the rotation and gravity (Eq. 13)
        column(dal_t, dbe_t, zero, zero, zero, zero, zero, -mg * ct, -mg * sf * st, -mg * cf * st),
        # phi (sideslip) or psi (crab): the rotation; gravity only through phi
        column(dal_2, dbe_2, zero, zero, zero, zero, zero, zero,
               x.where(crab, zero, mg * cf * ct), x.where(crab, zero, -mg * sf * ct)),
        column(zero, zero, a.CLde + zero, zero, zero, a.Cmde + zero, zero, zero, zero, zero),
        column(zero, zero, zero, a.CYda + zero, a.Clda + zero, zero, a.Cnda + zero, zero, zero, zero),
        column(zero, zero, zero, a.CYdr + zero, a.Cldr + zero, zero, a.Cndr + zero, zero, zero, zero),
        column(zero, zero, zero, zero, zero, zero, zero, zero, zero, zero, dT),
    )


def _lagged(x, af: Airframe, J, air: _Air, ld: _Loads, zero):
    """JSBSim's residual has alpha-dot and beta-dot in the forces (CL_alphadot, Cm_alphadot,
    CY_betadot, Eqs. 19-21), the rates the accelerations themselves imply (FGAuxiliary):
    r = f(z, rates(r)), rates = R r (linear in the accelerations at p = q = r = 0). Same
    root, but its Jacobian is (I - F R)^-1 df/dz, F = df/d(alpha-dot, beta-dot)
    (a few % off df/dz for Maraal; the product's derivative, of the order of r, is left out)."""
    a, b, cbar = af.aero, af.geometry.b_m, af.geometry.c_m
    ua, va, wa, mUW, V2, s = air.ua, air.va, air.wa, air.mUW, air.V2, air.s
    V = x.sqrt(V2)
    F_adot = ld.column(zero, zero, a.CLalphadot * cbar / (2.0 * V), zero, zero,
                       a.Cmalphadot * cbar / (2.0 * V), zero, zero, zero, zero)
    F_bdot = ld.column(zero, zero, zero, a.CYbetadot * b / (2.0 * V), zero, zero, zero, zero, zero, zero)
    g0, g1, g2 = _SCALE[0], _SCALE[1], _SCALE[2]
    # the rates per scaled acceleration: alpha-dot = (ua wdot - wa udot) / (ua^2 + wa^2),
    # beta-dot = (vdot V - va Vdot) / (V sqrt(ua^2 + wa^2)) (dynamics.body_accelerations_components)
    Ra0, Ra2 = -wa / mUW * g0, ua / mUW * g2
    Rb0, Rb1, Rb2 = -va * ua / (V2 * s) * g0, s / V2 * g1, -va * wa / (V2 * s) * g2
    # (I - U V')^-1 = I + U (I - V'U)^-1 V' (Woodbury; U = [F_adot F_bdot], V = [R_adot R_bdot])
    Fa, Fb = F_adot, F_bdot
    a11 = 1.0 - (Ra0 * Fa[0] + Ra2 * Fa[2])
    a12 = -(Ra0 * Fb[0] + Ra2 * Fb[2])
    a21 = -(Rb0 * Fa[0] + Rb1 * Fa[1] + Rb2 * Fa[2])
    a22 = 1.0 - (Rb0 * Fb[0] + Rb1 * Fb[1] + Rb2 * Fb[2])
    det = a11 * a22 - a12 * a21
    J0, J1, J2 = J[0], J[1], J[2]
    va_ = [Ra0 * p + Ra2 * r for p, r in zip(J0, J2, strict=True)]                        # V'J
    vb_ = [Rb0 * p + Rb1 * q + Rb2 * r for p, q, r in zip(J0, J1, J2, strict=True)]
    ka = [(a22 * p - a12 * q) / det for p, q in zip(va_, vb_, strict=True)]               # K V'J
    kb = [(a11 * q - a21 * p) / det for p, q in zip(va_, vb_, strict=True)]
    return [[Jij + fa * p + fb * q for Jij, p, q in zip(Ji, ka, kb, strict=True)]
            for Ji, fa, fb in zip(J, Fa, Fb, strict=True)]


def _entries_angles(x, af: Airframe, t: AngleTerms, lagged=False, thrust_slope=None):
    """d r_i / d z_j as nested lists (6 x 6) over ``x``'s elementary functions
    (`wind_factory.model.scalar`): the rotation, the loads, the six columns, and for
    ``lagged`` the alpha-dot/beta-dot correction (`_lagged`)."""
    air = _air(x, t)
    ld = _loads(x, af, t, air)
    zero = 0.0 * t.theta_rad
    cols = _columns(x, af, t, air, ld, zero, thrust_slope)
    J = [[cols[j][i] for j in range(6)] for i in range(6)]
    if not lagged:
        return J
    return _lagged(x, af, J, air, ld, zero)


def jacobian_row(af: Airframe, *, crab: bool, z, v_ground_ned, wind_ned, altitude_m: float,
                 rho_kgpm3: float, track_rad: float, lagged: bool = False,
                 thrust_slope_n: float | None = None, gravity_mps2_: float | None = None):
    """d r_i / d z_j (6 x 6, nested lists) of one spec on Python floats. ``lagged``: of the
    residual with alpha-dot and beta-dot from the accelerations (JSBSim's).
    ``thrust_slope_n``: d T / d throttle [N] to use instead of the model's law's;
    ``gravity_mps2_``: g at the altitude when the caller has it (`dynamics.gravity_mps2`)."""
    theta, second, de, da, dr, thr = (float(v) for v in z)
    phi, psi = (0.0, second) if crab else (second, float(track_rad))
    gn, ge, gd = (float(v) for v in v_ground_ned)
    wn, we, wd = (float(v) for v in wind_ned)
    g = float(gravity_mps2(af, altitude_m)) if gravity_mps2_ is None else gravity_mps2_
    terms = AngleTerms(bool(crab), phi, theta, psi, de, da, dr, thr, gn - wn, ge - we, gd - wd,
                       float(rho_kgpm3), g)
    return _entries_angles(SCALAR, af, terms, lagged, thrust_slope_n)


def jacobian_batch(af: Airframe, sa: eq.SpecArrays, z: np.ndarray, idx: np.ndarray, *,
                   lagged: bool = False) -> np.ndarray:
    """d r_i / d z_j, shape (n, 6, 6), for unknowns z (n, 6) of specs ``idx`` of ``sa`` (every
    operation elementwise: a row's value is the same in any batch). ``lagged``: as
    `jacobian_row`'s."""
    crab = sa.crab[idx]
    theta, second = z[:, 0], z[:, 1]
    phi = np.where(crab, 0.0, second)
    psi = np.where(crab, second, sa.track_rad[idx])
    A = sa.v_ground_ned_mps[idx] - sa.wind_ned_mps[idx]
    g = gravity_mps2(af, sa.altitude_m[idx])
    terms = AngleTerms(crab, phi, theta, psi, z[:, 2], z[:, 3], z[:, 4], z[:, 5], A[:, 0], A[:, 1], A[:, 2],
                       sa.rho_kgpm3[idx], g)
    e = _entries_angles(ARRAY, af, terms, lagged)
    out = np.empty((len(idx), 6, 6))
    for i in range(6):
        for j in range(6):
            out[:, i, j] = e[i][j]
    return out


def jacobian_one(af: Airframe, row: SpecRow, z, *, lagged: bool = False) -> list:
    """`jacobian_batch` of one spec on Python floats (nested lists 6 x 6), the same bits: the
    same expressions (`_entries_angles`) on the same values (the air-relative velocity
    subtracted, g computed as the batch does, `one_spec.SpecRow`), with `scalar.TWIN`'s
    functions, numpy's on arrays to the bit (``math.atan2``, `jacobian_row`'s, is not)."""
    theta, second, de, da, dr, thr = z
    crab = row.crab
    phi, psi = (0.0, second) if crab else (second, row.track_rad)
    an, ae, ad = row.air_ned
    terms = AngleTerms(crab, phi, theta, psi, de, da, dr, thr, an, ae, ad, row.rho_kgpm3, row.g_mps2)
    return _entries_angles(TWIN, af, terms, lagged)
