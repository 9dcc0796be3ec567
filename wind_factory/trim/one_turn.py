"""The batched turn trims (`turning.turn_states`, `residual_batch`, `fd_jacobians`,
`solve_rows`, `newton_jacobians`, `turning_jsbsim.earth_starts`) for ONE turn spec on Python
floats, the same bits as its row of any batch (issue 23: on one spec numpy's ~1 us a call was
most of a turn's `solve()`). A batch of at most ONE_BY_ONE in-house turns goes one by one here
(`solve_inhouse_many`), of at most `turning_jsbsim.ONE_BY_ONE` JSBSim turns their warm starts
(`turning_jsbsim.prepare`). Measured (2 shared cores, CPU ms a turn of `solve()`, best of 20
passes over 60 turns, alternated with the trees before): in-house 0.34-0.37 (batch of one
1.6-1.7; before the batching 0.34-0.35), JSBSim full level 0.90-1.01 (batch of one 2.1-2.2;
before the batching 0.92-1.01).

Why the bits are the same (as `one_spec` for straight trims):

- The values: `TurnRow` holds spec i of the batch's `turning.TurnArrays` as Python floats
  (exact conversions: the density, the heading's cos and sin as the batch has them), and g
  as the batch computes it, `dynamics.gravity_mps2` on the one-element array (numpy's
  ``(R + h) ** 2`` on an array is ``x * x``, Python's ``** 2`` is C's pow).
- The arithmetic: the batch's expressions in its order (``+ - * /`` are IEEE in numpy and
  Python alike), the same code where it is shared (`dynamics.body_accelerations_components`,
  `frames.dcm_elements_trig`, `turning.turn_accelerations`), no ``**``. Elementary functions:
  ``math``'s cos, sin, sqrt (numpy's float64 loops to the bit, `scalar.TWIN`); numpy's own
  arctan2 (`scalar.TWIN`), arcsin, hypot and arctan on the scalar: ``math``'s differ from
  numpy's in the last bit (measured on 200,000 values here: asin on 8.5 %, atan2 on 5.1 %,
  hypot on 0.5 %, atan on 0.16 %; numpy on the scalar equals numpy on the array on all).
- ``np.clip`` by `one_spec._clip`; the Newton by `one_spec.bounded_newton_row`
  (`equations.bounded_newton` for one row, line by line) with `turning.solve_rows`' Jacobian
  rule; each LAPACK solve on the (1, 6, 6) array, as the batch's per matrix.
- What numpy lets become inf or NaN, Python may raise on (a division by 0, ``math``'s domain
  errors): the callers then take the batched path for that spec (the same bits by definition),
  as for every spec where the functions do not give numpy's values on arrays (`agrees`: another
  build's numpy may use its own SIMD code).

tests/test_trim_one_turn.py checks every twin against its batch bit for bit on thousands of
random turn states, `solve()` against `solve_many()`, and that the checks fail with ``math``'s
atan2, asin or hypot, or a ``** 2``, in a twin.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from math import cos, isfinite, sin, sqrt
from types import SimpleNamespace

import numpy as np

from ..model import atmosphere
from ..model.airframe import Airframe
from ..model.atmosphere import G0_MPS2
from ..model.dynamics import AttitudeTrig, BodyState, Controls, body_accelerations_components, gravity_mps2
from ..model.frames import dcm_apply, dcm_elements_trig
from ..model.scalar import TWIN
from . import one_spec, turning
from .spec import TrimResult, TrimSpec

#: in-house batches of at most this many turn specs are solved one by one on Python floats (the
#: same bits; `turning_jsbsim.ONE_BY_ONE` for JSBSim's warm starts). Measured (2 shared cores, ms a
#: turn one by one / batched): alone 0.41 / 2.0, in 4s 0.36 / 0.70, in 8s 0.35 / 0.47, in 12s
#: 0.35 / 0.42, in 16s 0.35 / 0.32
ONE_BY_ONE = 12
_SCALE = turning._SCALE


@functools.cache
def agrees(n: int = 256) -> bool:
    """Whether the twins' functions give numpy's values on arrays here: `one_spec.agrees`
    (``scalar.TWIN``'s, numpy's arctan2, hypot, arcsin on scalars, ...) and numpy's arctan on
    scalars (the guess's), on ``n`` values of the trims' ranges and beyond (once a process);
    where not, the callers take the batched path."""
    x = np.random.default_rng(1).uniform(-40.0, 40.0, n)
    return one_spec.agrees() and np.arctan(x).tobytes() == np.array([atan(v) for v in x.tolist()]).tobytes()


def asin(x: float) -> float:
    """numpy's arcsin on a Python float (its loop on arrays; ``math.asin`` differs)."""
    return float(np.arcsin(x))


def hypot(x: float, y: float) -> float:
    """numpy's hypot on two Python floats (its loop on arrays; ``math.hypot`` differs)."""
    return float(np.hypot(x, y))


def atan(x: float) -> float:
    """numpy's arctan on a Python float (its loop on arrays; ``math.atan`` differs)."""
    return float(np.arctan(x))


def _atan2(y: float, x: float) -> float:
    """`scalar.TWIN`'s atan2 (numpy's), with atan2(+-0, x > 0) = +-0 without the call (IEEE's
    value, numpy's too: a turn's sideslip, whose air-relative v is 0 exactly)."""
    return y if y == 0.0 and x > 0.0 else TWIN.atan2(y, x)


#: the elementary functions of the twins: `scalar.TWIN`'s, atan2 through `_atan2`
FNS = SimpleNamespace(cos=cos, sin=sin, sqrt=sqrt, atan2=_atan2, where=TWIN.where)


@dataclass(frozen=True, slots=True)
class TurnRow:
    """A turn spec on Python floats as `turning.TurnArrays.from_specs` holds it (the density
    on the one-element array, the heading's and flight-path angle's cos and sin, ``math``'s:
    numpy's to the bit), with g at its altitude as the batched residual computes it
    (`dynamics.gravity_mps2` on the one-element array)."""
    airspeed_mps: float
    altitude_m: float
    gamma_air_rad: float
    cos_gamma: float
    sin_gamma: float
    heading_rad: float
    turn_rate_radps: float
    wind_ned_mps: tuple[float, float, float]
    rho_kgpm3: float
    cos_psi: float
    sin_psi: float
    g_mps2: float


def turn_row(af: Airframe, spec: TrimSpec) -> TurnRow:
    """`TurnRow` of ``spec`` on airframe ``af``."""
    gam, psi = float(spec.gamma_air_rad), float(spec.heading_rad)
    h = np.array([float(spec.altitude_m)])
    wn, we, wd = (float(w) for w in spec.wind_ned_mps)
    rho = float(np.asarray(atmosphere.density_kgpm3(h))[0])
    omega = float(spec.turn_rate_radps)
    return TurnRow(float(spec.airspeed_mps), float(h[0]), gam, cos(gam), sin(gam), psi, omega, (wn, we, wd),
                   rho, cos(psi), sin(psi), float(gravity_mps2(af, h)[0]))


def initial_guess_one(af: Airframe, row: TurnRow) -> list:
    """`turning.initial_guesses` of one row on floats, the same bits: its expressions in its
    order, ``x * x`` for its ``** 2`` on arrays, numpy's arctan on the scalar,
    `_throttle_for_thrust`, ``np.clip``'s map."""
    a, g, m = af.aero, af.geometry, af.mass.m_kg
    V, rho = row.airspeed_mps, row.rho_kgpm3
    phi = atan(row.turn_rate_radps * V * row.cos_gamma / G0_MPS2)
    qS = 0.5 * rho * V * V * g.S_m2
    W = m * G0_MPS2
    CLreq = W * row.cos_gamma / (qS * cos(phi))
    det = a.CLalpha * a.Cmde - a.CLde * a.Cmalpha
    al = ((CLreq - a.CL0) * a.Cmde + a.CLde * a.Cm0) / det
    de = (-a.Cm0 - a.Cmalpha * al) / a.Cmde
    D = qS * (a.CD0 + af.k_induced * (CLreq * CLreq))
    thr = one_spec._clip(_throttle_for_thrust(af, D + W * row.sin_gamma, V, rho), 0.02, 0.98)
    return [v if isfinite(v) else 0.0 for v in (al, phi, de, 0.0, 0.0, thr)]


def _throttle_for_thrust(af: Airframe, thrust_n: float, V: float, rho: float) -> float:
    """`propulsion.throttle_for_thrust` on floats, the same bits: its expressions in its order
    (``V * V`` for its ``V ** 2`` on arrays; ``k_motor ** 2`` a Python constant's power in
    both), its branches as its ``np.where`` selects them (a NaN ``a`` takes the linear one),
    ``max(x, 0.0)`` keeping a NaN x as ``np.maximum`` does."""
    t = af.thrust
    f = t.propeller_fraction
    c = 0.5 * rho * t.disk_area_m2 * t.C_prop
    a = f * c * t.k_motor_mps ** 2
    b = (1.0 - f) * t.T_max_N
    rhs = thrust_n + f * c * (V * V)
    if a > 0:
        return (-b + sqrt(max(b * b + 4 * a * rhs, 0.0))) / (2 * a)
    return rhs / max(b, 1e-9)


@dataclass(slots=True)
class TurnStateOne:
    """`turning.TurnStates` of one row on floats (the target's moments 0)."""
    phi: float
    theta: float
    u: float
    v: float
    w: float
    p: float
    q: float
    r: float
    target: tuple[float, float, float]
    alphadot: float
    betadot: float
    trig: AttitudeTrig


def turn_state_one(row: TurnRow, alpha: float, phi: float) -> TurnStateOne:
    """`turning.turn_states` of one row at unknowns (alpha, phi), the same bits."""
    V = row.airspeed_mps
    ca, sa, cf, sf = cos(alpha), sin(alpha), cos(phi), sin(phi)
    b = cf * sa
    theta = TWIN.atan2(b, ca) + asin(one_spec._clip(row.sin_gamma / hypot(ca, b), -1.0, 1.0))
    ct, st = cos(theta), sin(theta)
    c = dcm_elements_trig(cf, sf, ct, st, row.cos_psi, row.sin_psi)
    ua, wa = V * ca, V * sa
    wn, we, wd = row.wind_ned_mps
    wx, wy, wz = dcm_apply(c, wn, we, wd)
    omega = row.turn_rate_radps
    p, q, r = -omega * st, omega * sf * ct, omega * cf * ct
    ud, vd, wdd = turning.turn_accelerations(p, q, r, wx, wy, wz)
    muw = ua * ua + wa * wa
    adot = (ua * wdd - wa * ud) / muw
    bdot = muw * vd / (muw * sqrt(muw))
    return TurnStateOne(phi, theta, ua + wx, 0.0 + wy, wa + wz, p, q, r, (ud, vd, wdd), adot, bdot,
                        AttitudeTrig(cf, sf, ct, st, c))


def residual_one(af: Airframe, row: TurnRow, z, lag_offsets_radps: tuple | None = None,
                 st: TurnStateOne | None = None) -> list:
    """`turning.residual_batch` of one row at unknowns z (6 floats), the same bits; ``st``:
    `turn_state_one` at (z[0], z[1]) where the caller has it."""
    s = turn_state_one(row, z[0], z[1]) if st is None else st
    adot, bdot = s.alphadot, s.betadot
    if lag_offsets_radps is not None:
        adot, bdot = adot + lag_offsets_radps[0], bdot + lag_offsets_radps[1]
    acc = body_accelerations_components(
        af, BodyState(s.u, s.v, s.w, s.p, s.q, s.r, s.phi, s.theta, row.heading_rad, row.altitude_m),
        Controls(z[2], z[3], z[4], z[5]), row.wind_ned_mps, alphadot_radps=adot, betadot_radps=bdot,
        rho_kgpm3=row.rho_kgpm3, trig=s.trig, fns=FNS, g_mps2=row.g_mps2)
    t = s.target
    return [(acc[0] - t[0]) / _SCALE[0], (acc[1] - t[1]) / _SCALE[1], (acc[2] - t[2]) / _SCALE[2],
            acc[3] / _SCALE[3], acc[4] / _SCALE[4], acc[5] / _SCALE[5]]


def _perturbed(af: Airframe, row: TurnRow, z, hi, step: float, lags: bool, st_z: TurnStateOne | None = None):
    """The residuals at z plus each column's step h (``eye * h`` as the batch adds it: 0.0 * h
    to the others), and with ``lags`` at z with alpha-dot, then beta-dot, moved by ``step``
    (`turning.newton_jacobians`' 8 rows): (h, rows). The control columns leave (alpha, phi)
    where they are: their turn state is computed once (a pure function, the same values), and
    is z's (``st_z``, where the caller has it) when alpha and phi are finite and not 0 (then
    adding a signed 0 leaves their bits)."""
    h = [step if v + step <= b else -step for v, b in zip(z, hi, strict=True)]
    zero = (0.0, 0.0) if lags else None
    same = all(v != 0.0 and isfinite(v) for v in z[:2])
    if st_z is None and (same or lags):
        st_z = turn_state_one(row, z[0], z[1])
    rows, st_controls = [], st_z if same else None
    for j in range(6):
        zp = [v + (1.0 if k == j else 0.0) * hk for k, (v, hk) in enumerate(zip(z, h, strict=True))]
        st = None
        if j >= 2:
            if st_controls is None:
                st_controls = turn_state_one(row, zp[0], zp[1])
            st = st_controls
        rows.append(residual_one(af, row, zp, zero, st))
    if lags:
        rows.append(residual_one(af, row, z, (step, 0.0), st_z))
        rows.append(residual_one(af, row, z, (0.0, step), st_z))
    return h, rows


def fd_jacobian_one(af: Airframe, row: TurnRow, z, f, hi, step: float = turning.FD_STEP,
                    st_z: TurnStateOne | None = None) -> list:
    """`turning.fd_jacobians` of one row at z (``f``: its residual; ``st_z``: z's turn state,
    where the caller has it), 6 x 6 nested lists, the same bits."""
    h, fp = _perturbed(af, row, z, hi, step, False, st_z)
    return [[(fp[j][i] - f[i]) / h[j] for j in range(6)] for i in range(6)]


def newton_jacobians_one(af: Airframe, row: TurnRow, z, f, hi, step: float = turning.FD_STEP,
                         st_z: TurnStateOne | None = None):
    """`turning.newton_jacobians` of one row at z (``f``: its residual; ``st_z``: z's turn
    state, where the caller has it): (J, J_settled), each (6, 6), the same bits: its
    expressions on floats (the lag rates' feedback A, ``I - A`` entry by entry, the zeros
    included), its LAPACK solve on the one-row arrays."""
    h, fp = _perturbed(af, row, z, hi, step, True, st_z)
    J = [[(fp[j][i] - f[i]) / h[j] for j in range(6)] for i in range(6)]
    F_a = [(a - b) / step for a, b in zip(fp[6], f, strict=True)]
    F_b = [(a - b) / step for a, b in zip(fp[7], f, strict=True)]
    V = row.airspeed_mps
    ua, wa = V * cos(z[0]), V * sin(z[0])
    muw = ua * ua + wa * wa
    g = _SCALE[0]
    L_a = [-wa * g / muw, 0.0, ua * g / muw, 0.0, 0.0, 0.0]
    L_b = [0.0, g / sqrt(muw), 0.0, 0.0, 0.0, 0.0]
    M = [[(1.0 if i == j else 0.0) - (F_a[i] * L_a[j] + F_b[i] * L_b[j]) for j in range(6)] for i in range(6)]
    J = np.array([J])
    return J[0], np.linalg.solve(np.array([M]), J)[0]


def solve_row_one(af: Airframe, row: TurnRow, z0, lo, hi, *, tol: float = turning.TOL,
                  reuse_below: float = 1e-4):
    """`turning.solve_rows` of one row from z0 on floats, the same bits: (z, residual,
    converged, iterations, z's `TurnStateOne`). Its Jacobian rule: anew unless there is one, the residual is
    below ``reuse_below`` and the last step was a full one (one evaluation since)."""
    last = {"z": None, "st": None, "f": None, "evals": 0, "J": None}

    def fun(z):
        st = turn_state_one(row, z[0], z[1])
        f = residual_one(af, row, z, None, st)
        last["z"], last["st"], last["f"] = z, st, f
        last["evals"] += 1
        return f

    def jac(z):
        f = last["f"]
        if not (last["J"] is not None and one_spec._max_abs(f) < reuse_below and last["evals"] == 1):
            last["J"] = fd_jacobian_one(af, row, z, f, hi, st_z=last["st"] if last["z"] is z else None)
        last["evals"] = 0
        return last["J"]

    z, f, conv, iters = one_spec.bounded_newton_row(fun, jac, z0, lo, hi, tol=tol)
    return z, f, conv, iters, last["st"] if last["z"] is z else turn_state_one(row, z[0], z[1])


def solve_inhouse_many(af: Airframe, specs, method: str, now) -> list[TrimResult]:
    """`turning.solve_inhouse_many` (the in-house turn trims of ``specs``), a batch of at most
    ONE_BY_ONE one by one on floats (`solve_row_one`, the same bits; a spec where a twin raises
    by `turning.solve_rows`, elementwise: the same bits as well)."""
    if len(specs) > ONE_BY_ONE or not specs or not agrees():
        return turning.solve_inhouse_many(af, specs, method, now)
    t0 = now()
    lo, hi = turning.bounds(af.limits)
    rows: list = []
    for s in specs:
        try:
            row = turn_row(af, s)
            rows.append(solve_row_one(af, row, initial_guess_one(af, row), lo, hi)[:4])
        except (ArithmeticError, ValueError):     # (what numpy lets become inf or NaN: batched)
            rows.append(None)
    rest = [i for i, r in enumerate(rows) if r is None]
    if rest:
        nr = turning.solve_rows(af, turning.TurnArrays.from_specs([specs[i] for i in rest]))
        for k, i in enumerate(rest):
            rows[i] = (nr.z[k], nr.residual[k], nr.converged[k], nr.iterations[k])
    dt = (now() - t0) / len(specs)
    return [turning._inhouse_result(af, s, np.asarray(z, dtype=float), np.asarray(f, dtype=float),
                                    bool(ok), int(it), method, dt)
            for s, (z, f, ok, it) in zip(specs, rows, strict=True)]
