"""Steady coordinated turns in a uniform 3-D wind (lateral mode 'coordinated').

Physics. A steady turn in a uniform wind is steady relative to the air mass: the true
airspeed V, the air-relative flight-path angle gamma_air, the sideslip (0) and the heading
rate omega are constant, the bank phi is free. The attitude (phi, theta) is constant and
the heading psi grows at omega, so the body rates (earth-relative, body axes) are

    (p, q, r) = omega (-sin theta, sin phi cos theta, cos phi cos theta)

(then phi-dot = theta-dot = 0, psi-dot = omega), constant: the angular accelerations are 0.
The air-relative velocity is constant in body axes; the earth-relative one is
v_b = v_air_b + C_bn W, and C_bn turns with the body, so

    v_b' = d/dt (C_bn W) = -omega_b x (C_bn W)          (not 0 in wind)

is the body acceleration of the trim (`turn_accelerations`). The trim condition is: the six
body accelerations of the equations of motion equal (-omega_b x W_b, 0, 0, 0).

Unknowns z = (alpha, phi, elevator, aileron, rudder, throttle). beta = 0 and V hold by
construction (v_air_b = V (cos alpha, 0, sin alpha)); theta follows from gamma_air
(`theta_for`), psi is the spec's ``heading_rad``. At turn rate 0 this is a straight trim at
beta = 0, bank free (the crab mode frees the heading and holds phi = 0 instead).

Alpha-dot and beta-dot. JSBSim (FGAuxiliary), and the in-house model after it, take
alpha-dot and beta-dot from the earth-relative body accelerations. In a turn in wind these
are the non-zero v_b' above, so CL_alphadot and CY_betadot see a small rate although the
air-relative alpha and beta do not move: at a given air-relative turn the aerodynamics,
hence the controls, change slightly with the heading (the wind's direction in body axes).
Every trim is solved at its own heading; `heading_sensitivity` measures the spread and
docs/turning-trims.md records it.

Solvers. In-house: `equations.newton_one` on Python floats with a forward-difference
Jacobian (`fd_jacobian`); straight specs keep their analytic-Jacobian path untouched. The
same equations for a batch (`TurnArrays`, `turn_states`, `residual_batch`, `solve_rows`:
numpy, elementwise, so a row's values do not depend on its batch; numpy's transcendental
functions may differ from ``math``'s in the last bit): the in-house turn trims of a block
(`solve_inhouse_many`) and the warm starts of the JSBSim turn trims (`turning_jsbsim`). A
turn alone or in a small batch runs their twins on Python floats instead (`one_turn`: the
same bits, without numpy's fixed cost a call).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model import atmosphere
from ..model.airframe import Airframe, ControlLimits
from ..model.atmosphere import G0_MPS2
from ..model.dynamics import AttitudeTrig, BodyState, Controls, body_accelerations_components
from ..model.frames import dcm_apply, dcm_elements_trig, ned_to_body_components, wrap_angle
from ..model.propulsion import throttle_for_thrust
from . import equations as eq
from .spec import TrimResult, TrimSpec

UNKNOWNS = ("alpha", "phi", "elevator", "aileron", "rudder", "throttle")
ALPHA_BOUND = 0.6        # |alpha| bound of the root-finder [rad] (34 deg: beyond any trim)
FD_STEP = 1e-7           # forward-difference step of the Jacobian (as `equations.bounded_newton`)
TOL = 1e-11              # scaled residual, as the straight root-finder
_SCALE = eq.RESIDUAL_SCALE.tolist()


def body_rates(omega, phi, theta):
    """(p, q, r) [rad/s] of a steady turn at heading rate ``omega``."""
    ct = math.cos(theta)
    return -omega * math.sin(theta), omega * math.sin(phi) * ct, omega * math.cos(phi) * ct


def theta_for(alpha: float, phi: float, gamma_air: float) -> float:
    """Pitch angle at which the air velocity V (cos alpha, 0, sin alpha) (body axes, beta = 0)
    climbs at ``gamma_air`` with bank ``phi``: sin gamma = sin theta cos alpha - cos phi
    cos theta sin alpha, solved on the branch through theta = alpha + gamma at phi = 0."""
    a, b = math.cos(alpha), math.cos(phi) * math.sin(alpha)
    return math.atan2(b, a) + math.asin(max(-1.0, min(1.0, math.sin(gamma_air) / math.hypot(a, b))))


def turn_accelerations(p, q, r, wx, wy, wz):
    """The body accelerations (udot, vdot, wdot) [m/s^2] of the earth-relative body velocity
    in a steady turn: -omega_b x W_b (W_b = C_bn W, the wind in body axes)."""
    return -(q * wz - r * wy), -(r * wx - p * wz), -(p * wy - q * wx)


def lag_rates(ua, va, wa, udot, vdot, wdot):
    """(alpha-dot, beta-dot) [rad/s] JSBSim's FGAuxiliary computes from the air-relative body
    velocity and the earth-relative body accelerations (`dynamics` uses the same)."""
    muw = ua * ua + wa * wa
    vt2 = muw + va * va
    adot = (ua * wdot - wa * udot) / muw
    bdot = (muw * vdot - va * (ua * udot + wa * wdot)) / (vt2 * math.sqrt(muw))
    return adot, bdot


@dataclass(frozen=True)
class TurnState:
    """The state of unknowns (alpha, phi) of a turn spec (SI, radians): attitude,
    earth-relative body velocity, body rates, the target accelerations (udot, vdot, wdot,
    pdot, qdot, rdot) and the alpha-dot, beta-dot they imply."""
    phi: float
    theta: float
    psi: float
    u: float
    v: float
    w: float
    p: float
    q: float
    r: float
    target: tuple[float, float, float, float, float, float]
    alphadot: float
    betadot: float


def turn_state(spec: TrimSpec, alpha: float, phi: float) -> TurnState:
    V, psi = spec.airspeed_mps, spec.heading_rad
    theta = theta_for(alpha, phi, spec.gamma_air_rad)
    ua, va, wa = V * math.cos(alpha), 0.0, V * math.sin(alpha)
    wn, we, wd = spec.wind_ned_mps
    wx, wy, wz = (float(c) for c in ned_to_body_components(wn, we, wd, phi, theta, psi))
    p, q, r = body_rates(spec.turn_rate_radps, phi, theta)
    ud, vd, wdd = turn_accelerations(p, q, r, wx, wy, wz)
    adot, bdot = lag_rates(ua, va, wa, ud, vd, wdd)
    return TurnState(phi, theta, psi, ua + wx, va + wy, wa + wz, p, q, r, (ud, vd, wdd, 0.0, 0.0, 0.0),
                     adot, bdot)


def residual_row(airframe: Airframe, spec: TrimSpec, z, rho_kgpm3: float,
                 st: TurnState | None = None) -> list:
    """Scaled body accelerations less the turn's (6) of the in-house model at unknowns z
    (``st``: their `turn_state`, where the caller has it)."""
    if st is None:
        st = turn_state(spec, z[0], z[1])
    acc = body_accelerations_components(
        airframe, BodyState(st.u, st.v, st.w, st.p, st.q, st.r, st.phi, st.theta, st.psi, spec.altitude_m),
        Controls(z[2], z[3], z[4], z[5]), tuple(spec.wind_ned_mps),
        alphadot_radps=st.alphadot, betadot_radps=st.betadot, rho_kgpm3=rho_kgpm3)
    return [(float(a) - t) / s for a, t, s in zip(acc[:6], st.target, _SCALE, strict=True)]


def bounds(lim: ControlLimits) -> tuple[list, list]:
    lo = [-ALPHA_BOUND, -eq.ANGLE_BOUND, -lim.elevator_max_rad, -lim.aileron_max_rad, -lim.rudder_max_rad,
          0.0]
    hi = [ALPHA_BOUND, eq.ANGLE_BOUND, lim.elevator_max_rad, lim.aileron_max_rad, lim.rudder_max_rad, 1.0]
    return lo, hi


def initial_guess(airframe: Airframe, spec: TrimSpec, rho_kgpm3: float) -> list:
    """The coordinated-turn estimate: bank tan phi = omega V cos gamma / g, alpha and elevator
    from the lift L = W cos gamma / cos phi and Cm = 0, throttle from drag plus the climb
    component of weight, aileron and rudder 0."""
    a, g, m = airframe.aero, airframe.geometry, airframe.mass.m_kg
    V, gam = spec.airspeed_mps, spec.gamma_air_rad
    phi = math.atan(spec.turn_rate_radps * V * math.cos(gam) / G0_MPS2)
    qS = 0.5 * rho_kgpm3 * V * V * g.S_m2
    W = m * G0_MPS2
    CLreq = W * math.cos(gam) / (qS * math.cos(phi))
    det = a.CLalpha * a.Cmde - a.CLde * a.Cmalpha
    al = ((CLreq - a.CL0) * a.Cmde + a.CLde * a.Cm0) / det
    de = (-a.Cm0 - a.Cmalpha * al) / a.Cmde
    D = qS * (a.CD0 + airframe.k_induced * CLreq ** 2)
    thr = float(np.clip(throttle_for_thrust(airframe, D + W * math.sin(gam), V, rho_kgpm3), 0.02, 0.98))
    z = [al, phi, de, 0.0, 0.0, thr]
    return [v if math.isfinite(v) else 0.0 for v in z]


def fd_jacobian(fun, z, f, hi, step: float = FD_STEP):
    """Forward differences d f_i / d z_j (6 x 6), stepping inward at an upper bound."""
    J = np.empty((6, 6))
    for j in range(6):
        h = step if z[j] + step <= hi[j] else -step
        zp = list(z)
        zp[j] += h
        J[:, j] = [(a - b) / h for a, b in zip(fun(zp), f, strict=True)]
    return J


def solve_row(airframe: Airframe, spec: TrimSpec, rho_kgpm3: float, z0=None, *,
              tol: float = TOL, jacobians: list | None = None) -> eq.NewtonResult:
    """The in-house trim of a turn spec: `equations.newton_one` with a forward-difference
    Jacobian, refreshed at every step (reused once the residual is below 1e-4, as the
    straight root-finder). ``jacobians``: a list the Jacobians used are appended to. The
    reference the batched `solve_rows` is checked against (tests/test_trim_turning_batch.py);
    the solvers use `solve_rows`."""
    lo, hi = bounds(airframe.limits)
    if z0 is None:
        z0 = initial_guess(airframe, spec, rho_kgpm3)

    # what the Jacobian's forward differences need again (pure functions, so the same values):
    # the residual at the point Newton is at (its last evaluation), the turn state of the
    # control columns (those move the controls only)
    last: dict = {"z": None, "ap": None}

    def fun(z):
        ap = (z[0], z[1])
        if ap != last["ap"]:
            last["ap"], last["st"] = ap, turn_state(spec, z[0], z[1])
        f = residual_row(airframe, spec, z, rho_kgpm3, last["st"])
        last["z"], last["f"] = list(z), f
        return f

    def jac(z):
        J = fd_jacobian(fun, z, last["f"] if last["z"] == list(z) else fun(z), hi)
        if jacobians is not None:
            jacobians.append(J)
        return J

    return eq.newton_one(fun, jac, z0, lo, hi, tol=tol, reuse_below=1e-4)


# -- the same equations for a batch of turn specs (numpy, elementwise) ------------------------

@dataclass(frozen=True)
class TurnArrays:
    """A batch of n turn specs as arrays (SI, radians; as `TrimSpec`), the in-house density
    at their altitudes and the cosine and sine of their headings (computed once)."""
    airspeed_mps: np.ndarray       # (n,)
    altitude_m: np.ndarray         # (n,)
    gamma_air_rad: np.ndarray      # (n,)
    heading_rad: np.ndarray        # (n,)
    turn_rate_radps: np.ndarray    # (n,)
    wind_ned_mps: np.ndarray       # (n, 3)
    rho_kgpm3: np.ndarray          # (n,)
    cos_psi: np.ndarray            # (n,)
    sin_psi: np.ndarray            # (n,)

    @classmethod
    def from_specs(cls, specs) -> "TurnArrays":
        def col(name):
            return np.array([float(getattr(s, name)) for s in specs], dtype=float)

        h, psi = col("altitude_m"), col("heading_rad")
        wind = np.array([s.wind_ned_mps for s in specs], dtype=float).reshape(len(specs), 3)
        return cls(col("airspeed_mps"), h, col("gamma_air_rad"), psi, col("turn_rate_radps"), wind,
                   np.asarray(atmosphere.density_kgpm3(h), dtype=float), np.cos(psi), np.sin(psi))


@dataclass(frozen=True)
class TurnStates:
    """`TurnState` of n rows as arrays, with the cosines and sines of phi and theta and the
    elements of C_bn (`frames.dcm_elements_trig`) they were computed with."""
    phi: np.ndarray
    theta: np.ndarray
    psi: np.ndarray
    u: np.ndarray
    v: np.ndarray
    w: np.ndarray
    p: np.ndarray
    q: np.ndarray
    r: np.ndarray
    target: tuple           # (udot, vdot, wdot) of the turn; the moments' are 0
    alphadot: np.ndarray
    betadot: np.ndarray
    trig: AttitudeTrig


def turn_states(ta: TurnArrays, alpha: np.ndarray, phi: np.ndarray, idx: np.ndarray) -> TurnStates:
    """`turn_state` of specs ``idx`` of ``ta`` at unknowns (alpha, phi) (arrays), elementwise:
    a row's values are the same in any batch (numpy's transcendental functions, which may
    differ from ``math``'s in the last bit)."""
    V, gam = ta.airspeed_mps[idx], ta.gamma_air_rad[idx]
    ca, sa, cf, sf = np.cos(alpha), np.sin(alpha), np.cos(phi), np.sin(phi)
    b = cf * sa       # (`theta_for`)
    theta = np.arctan2(b, ca) + np.arcsin(np.clip(np.sin(gam) / np.hypot(ca, b), -1.0, 1.0))
    ct, st = np.cos(theta), np.sin(theta)
    c = dcm_elements_trig(cf, sf, ct, st, ta.cos_psi[idx], ta.sin_psi[idx])
    ua, wa = V * ca, V * sa
    wind = ta.wind_ned_mps[idx]
    wx, wy, wz = dcm_apply(c, wind[:, 0], wind[:, 1], wind[:, 2])
    omega = ta.turn_rate_radps[idx]
    p, q, r = -omega * st, omega * sf * ct, omega * cf * ct     # (`body_rates`)
    ud, vd, wdd = turn_accelerations(p, q, r, wx, wy, wz)
    muw = ua * ua + wa * wa      # (`lag_rates` at va = 0: the same numbers)
    adot = (ua * wdd - wa * ud) / muw
    bdot = muw * vd / (muw * np.sqrt(muw))
    return TurnStates(phi, theta, ta.heading_rad[idx], ua + wx, 0.0 + wy, wa + wz, p, q, r, (ud, vd, wdd),
                      adot, bdot, AttitudeTrig(cf, sf, ct, st, c))


def residual_batch(airframe: Airframe, ta: TurnArrays, z: np.ndarray, idx: np.ndarray,
                   lag_offsets_radps: tuple | None = None) -> np.ndarray:
    """`residual_row` of rows z (n, 6) of specs ``idx`` of ``ta``, (n, 6), elementwise;
    ``lag_offsets_radps``: (alpha-dot, beta-dot) added to the turn's in the forces (for
    `newton_jacobians`)."""
    s = turn_states(ta, z[:, 0], z[:, 1], idx)
    wind = ta.wind_ned_mps[idx]
    adot, bdot = s.alphadot, s.betadot
    if lag_offsets_radps is not None:
        adot, bdot = adot + lag_offsets_radps[0], bdot + lag_offsets_radps[1]
    acc = body_accelerations_components(
        airframe, BodyState(s.u, s.v, s.w, s.p, s.q, s.r, s.phi, s.theta, s.psi, ta.altitude_m[idx]),
        Controls(z[:, 2], z[:, 3], z[:, 4], z[:, 5]), (wind[:, 0], wind[:, 1], wind[:, 2]),
        alphadot_radps=adot, betadot_radps=bdot, rho_kgpm3=ta.rho_kgpm3[idx], trig=s.trig)
    out = np.empty((len(idx), 6))
    for k in range(6):
        out[:, k] = ((acc[k] - s.target[k]) if k < 3 else acc[k]) / _SCALE[k]
    return out


def initial_guesses(airframe: Airframe, ta: TurnArrays) -> np.ndarray:
    """`initial_guess` of every spec of ``ta`` (n, 6), elementwise."""
    a, g, m = airframe.aero, airframe.geometry, airframe.mass.m_kg
    V, gam, rho = ta.airspeed_mps, ta.gamma_air_rad, ta.rho_kgpm3
    phi = np.arctan(ta.turn_rate_radps * V * np.cos(gam) / G0_MPS2)
    qS = 0.5 * rho * V * V * g.S_m2
    W = m * G0_MPS2
    CLreq = W * np.cos(gam) / (qS * np.cos(phi))
    det = a.CLalpha * a.Cmde - a.CLde * a.Cmalpha
    al = ((CLreq - a.CL0) * a.Cmde + a.CLde * a.Cm0) / det
    de = (-a.Cm0 - a.Cmalpha * al) / a.Cmde
    D = qS * (a.CD0 + airframe.k_induced * CLreq ** 2)
    thr = np.clip(throttle_for_thrust(airframe, D + W * np.sin(gam), V, rho), 0.02, 0.98)
    z = np.stack([al, phi, de, np.zeros_like(al), np.zeros_like(al), thr], -1)
    return np.where(np.isfinite(z), z, 0.0)


def fd_jacobians(airframe: Airframe, ta: TurnArrays, z: np.ndarray, idx: np.ndarray, f: np.ndarray,
                 step: float = FD_STEP) -> np.ndarray:
    """`fd_jacobian` of rows z (n, 6) of specs ``idx`` (``f``: their `residual_batch`), every
    perturbation in one `residual_batch` call: (n, 6, 6)."""
    _, hi = bounds(airframe.limits)
    h = np.where(z + step <= np.asarray(hi), step, -step)
    zp = z[:, None, :] + np.eye(6)[None] * h[:, None, :]
    fp = residual_batch(airframe, ta, zp.reshape(-1, 6), np.repeat(idx, 6)).reshape(-1, 6, 6)
    return np.swapaxes((fp - f[:, None, :]) / h[:, :, None], 1, 2)


def solve_rows(airframe: Airframe, ta: TurnArrays, z0: np.ndarray | None = None, *, tol: float = TOL,
               reuse_below: float = 1e-4) -> eq.NewtonResult:
    """`solve_row` of every spec of ``ta`` at once: `equations.bounded_newton` on
    `residual_batch` with a forward-difference Jacobian of all the rows' perturbations in one
    call, computed at every step and kept once the residual is below ``reuse_below`` after a
    full step (`equations.newton_one`'s rule, row by row). Every value is elementwise and
    each step one LAPACK solve per row, so a row's result is the same in any batch."""
    n = ta.airspeed_mps.shape[0]
    lo_, hi_ = bounds(airframe.limits)
    lo, hi = np.tile(lo_, (n, 1)), np.tile(hi_, (n, 1))
    if z0 is None:
        z0 = initial_guesses(airframe, ta)
    last_f = np.full((n, 6), np.nan)     # each row's last residual (at the point it is at)
    evals = np.zeros(n, dtype=int)      # its evaluations since its last Jacobian
    J = np.zeros((n, 6, 6))
    has_J = np.zeros(n, dtype=bool)

    def fun(z, idx):
        f = residual_batch(airframe, ta, z, idx)
        last_f[idx] = f
        evals[idx] += 1
        return f

    def jac(z, idx):
        f = last_f[idx]
        rmax = eq._row_max_abs(f)
        # a Jacobian anew unless there is one, the residual is small and the last step full
        new = ~(has_J[idx] & (rmax < reuse_below) & (evals[idx] == 1))
        if new.any():
            rows = idx[new]
            J[rows] = fd_jacobians(airframe, ta, z[new], rows, f[new])
            has_J[rows] = True
        evals[idx] = 0
        return J[idx]

    return eq.bounded_newton(fun, z0, lo, hi, tol=tol, jac=jac)


def newton_jacobians(airframe: Airframe, ta: TurnArrays, z: np.ndarray, idx: np.ndarray, f: np.ndarray,
                     step: float = FD_STEP) -> tuple[np.ndarray, np.ndarray]:
    """(J, J_settled) (n, 6, 6) at rows z of specs ``idx`` (``f``: their `residual_batch`): J
    `fd_jacobians`' (bit for bit), and the Jacobian of the residual whose alpha-dot and beta-dot
    come from its own accelerations (JSBSim's, settled: `turning_jsbsim`) rather than the
    turn's target. Near a root that residual R satisfies R = R_turn + A R, A = (d R / d lag
    rates) (d lag rates / d R) (6 x 6, rank 2; the lag rates are linear in the accelerations,
    `lag_rates` at v_air = 0), so its Jacobian is (I - A)^-1 J: A's eigenvalues are the ~1e-2
    a frozen pass contracts the lags by, the error of J as a Newton Jacobian of JSBSim's
    residual (measured 1.2e-2 and 5.5e-3, Maraal, paper level). The six perturbations of z
    and the two of the lag rates (d R / d lag rates, forward differences) in one
    `residual_batch` call; one LAPACK solve per row."""
    n = len(idx)
    _, hi = bounds(airframe.limits)
    h = np.where(z + step <= np.asarray(hi), step, -step)
    zp = np.concatenate([z[:, None, :] + np.eye(6)[None] * h[:, None, :], np.repeat(z[:, None, :], 2, 1)], 1)
    lag = np.zeros((n, 8, 2))
    lag[:, 6, 0] = lag[:, 7, 1] = step
    fp = residual_batch(airframe, ta, zp.reshape(-1, 6), np.repeat(idx, 8),
                        (lag[:, :, 0].ravel(), lag[:, :, 1].ravel())).reshape(n, 8, 6)
    J = np.swapaxes((fp[:, :6] - f[:, None, :]) / h[:, :, None], 1, 2)
    F_lag = np.stack([(fp[:, 6] - f) / step, (fp[:, 7] - f) / step], -1)        # (n, 6, 2)
    V, ca, sa = ta.airspeed_mps[idx], np.cos(z[:, 0]), np.sin(z[:, 0])
    ua, wa = V * ca, V * sa
    muw = ua * ua + wa * wa
    g = _SCALE[0]     # (scaled translational residuals: m/s^2 over g0)
    L = np.zeros((n, 2, 6))
    L[:, 0, 0], L[:, 0, 2] = -wa * g / muw, ua * g / muw     # d alpha-dot / d (udot, wdot)
    L[:, 1, 1] = g / np.sqrt(muw)                            # d beta-dot / d vdot
    A = F_lag[:, :, 0:1] * L[:, 0:1, :] + F_lag[:, :, 1:2] * L[:, 1:2, :]   # (elementwise, no BLAS)
    return J, np.linalg.solve(np.eye(6)[None] - A, J)


def solve_inhouse_many(airframe: Airframe, specs, method: str, now) -> list[TrimResult]:
    """The in-house turn trims of ``specs`` as `TrimResult`s: `solve_rows` on them all (a row
    is the same in any batch, alone included), each timed as the batch's mean (``now``: the
    clock). The state of a result is `turn_state`'s at its unknowns. (`one_turn.
    solve_inhouse_many`, the solvers' entry, takes a small batch one by one on floats.)"""
    if not specs:
        return []
    t0 = now()
    nr = solve_rows(airframe, TurnArrays.from_specs(specs))
    dt = (now() - t0) / len(specs)
    return [_inhouse_result(airframe, s, nr.z[i], nr.residual[i], bool(nr.converged[i]),
                            int(nr.iterations[i]), method, dt) for i, s in enumerate(specs)]


def _inhouse_result(airframe: Airframe, spec: TrimSpec, z_row: np.ndarray, residual: np.ndarray, ok: bool,
                    iterations: int, method: str, dt: float) -> TrimResult:
    z = z_row.tolist()
    st = turn_state(spec, z[0], z[1])
    lim = airframe.limits
    lo, hi = bounds(lim)
    reason = None
    if not ok:
        reason = eq.saturation_reason(z_row, np.array(lo), np.array(hi), UNKNOWNS) or \
            f"no trim found (scaled residual {np.max(np.abs(residual)):.2e})"
    elif st.u <= 0.0:
        ok, reason = False, "u_b <= 0 (Eq. 27)"
    resid = tuple(float(r) * s for r, s in zip(residual, _SCALE, strict=True))
    return TrimResult(
        spec=spec, method=method, converged=ok, fail_reason=reason, elevator_rad=z[2], aileron_rad=z[3],
        rudder_rad=z[4], throttle=z[5], elevator_cmd=z[2] / lim.elevator_max_rad,
        aileron_cmd=z[3] / lim.aileron_max_rad, rudder_cmd=z[4] / lim.rudder_max_rad, alpha_rad=z[0],
        beta_rad=0.0, theta_rad=st.theta, phi_rad=st.phi, psi_rad=float(wrap_angle(st.psi)), u_b_mps=st.u,
        v_b_mps=st.v, w_b_mps=st.w, ground_speed_mps=math.sqrt(st.u ** 2 + st.v ** 2 + st.w ** 2),
        p_radps=st.p, q_radps=st.q, r_radps=st.r, residuals=resid, iterations=iterations, solve_time_s=dt)
