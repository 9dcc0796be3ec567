"""The batched warm start of the fast JSBSim root-finder (`jsbsim_fast.prepare`: the in-house
trim by `equations.bounded_newton` on `inhouse.residual_batch` with `jacobian.jacobian_batch`,
and the lagged Jacobian there) for ONE spec on Python floats, the same bits as its row of
any batch (issue 23: on one spec numpy's ~1 us a call was ~3 ms of a 3.3 ms `solve()`).

Why the bits are the same, step by step:

- The values: `SpecRow` holds spec i of the batch's `SpecArrays` as Python floats (exact
  conversions), and what the batch computes from them once, computed the same way: the
  track's cos and sin (``math``'s, numpy's to the bit, below), g by `dynamics.gravity_mps2`
  on the one-element array (numpy's ``(R + h) ** 2`` on an array is ``x * x``; Python's
  ``** 2`` is C's pow, which differs), and the air-relative velocity G - W.
- The arithmetic: the twins (`inhouse.residual_one`, `jacobian.jacobian_one`) run the batch's
  expressions, the same code where it is shared (`dynamics.body_accelerations_components`,
  `jacobian._entries_angles`), in the same order: ``+ - * /`` on float64 are IEEE in numpy
  and in Python alike (no fused multiply-add either side); the elementary functions are
  `scalar.TWIN`'s (``math.sqrt`` correctly rounded as ``np.sqrt``; ``math.cos``/``sin``, the C
  library's, equal to numpy's float64 loops, measured; numpy's own ``arctan2``).
- The Newton (`bounded_newton_row`): `equations.bounded_newton`'s logic for one row, line by
  line (its convergence test on the max norm with NaN propagating as ``np.maximum`` does,
  the chord Jacobian of `jsbsim_fast._chord`, the damping's halvings on the same norms
  summed in the same order, ``np.clip``'s comparisons, the stall rule), and the step by the
  same function on a (1, 6, 6) array (`equations._newton_steps`: numpy's gesv per matrix,
  the same in any batch; its NaN-to-number).
- What numpy lets become inf or NaN, Python may raise on (a division by 0, ``math``'s domain
  errors): the caller then computes that spec by the batched path (the same bits by
  definition); where Python does not raise, inf and NaN propagate through ``+ - * /``,
  ``math.sqrt``, ``cos`` and ``sin`` as through numpy's.

That ``math.cos``/``sin`` equal numpy's is a fact of this numpy and C library, not a law
(another build's numpy may use its own SIMD code): `agrees` probes every function the twins
take from ``math`` and every numpy function they call on a scalar against numpy's loop on an
array, once, and `jsbsim_fast.prepare` uses the twins only where it holds.

tests/test_trim_one_spec.py checks the twins against the batch bit for bit on thousands of
rows and `JSBSimSolver.solve()` against `solve_many()` on hundreds of specs of each lateral
mode and randomised, and that the check fails with ``math.atan2`` in the twin.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..model.airframe import Airframe
from ..model.atmosphere import G0_MPS2
from ..model.dynamics import gravity_mps2
from ..model.frames import ned_to_body_components, wrap_angle
from ..model.scalar import TWIN
from . import equations as eq
from .spec import TrimSpec

_BIG = float(np.finfo(float).max)


@functools.cache
def agrees(n: int = 256) -> bool:
    """Whether `scalar.TWIN`'s functions on floats and numpy's arctan2, hypot, arcsin,
    maximum, remainder and radians on scalars give numpy's values on arrays, on ``n`` values
    of the trims' ranges and beyond (~5 ms, once a process)."""
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.uniform(-7.0, 7.0, n), rng.normal(0.0, 0.05, n), rng.uniform(-400.0, 400.0, n)])
    y = rng.uniform(-40.0, 40.0, x.size)
    u = np.clip(x / 7.0, -1.0, 1.0)
    xs, ys, us = x.tolist(), y.tolist(), u.tolist()
    pairs = [
        (np.cos(x), [TWIN.cos(v) for v in xs]), (np.sin(x), [TWIN.sin(v) for v in xs]),
        (np.sqrt(np.abs(x)), [TWIN.sqrt(abs(v)) for v in xs]),
        (np.arctan2(y, x), [TWIN.atan2(b, a) for a, b in zip(xs, ys, strict=True)]),
        (np.hypot(x, y), [float(np.hypot(a, b)) for a, b in zip(xs, ys, strict=True)]),
        (np.arcsin(u), [float(np.arcsin(v)) for v in us]),
        (np.maximum(x, 0.0), [float(np.maximum(v, 0.0)) for v in xs]),
        (wrap_angle(x), [float(wrap_angle(v)) for v in xs]),
        (np.radians(y), [float(np.radians(v)) for v in ys]),
    ]
    return all(a.tobytes() == np.array(b).tobytes() for a, b in pairs)


@dataclass(frozen=True, slots=True)
class SpecRow:
    """Spec ``i`` of a `SpecArrays` on Python floats, with what the batched residual and
    Jacobian compute from it once, computed as they do (`spec_row`)."""
    crab: bool
    track_rad: float
    cos_track: float
    sin_track: float
    v_ground_ned: tuple[float, float, float]
    wind_ned: tuple[float, float, float]
    air_ned: tuple[float, float, float]      # v_ground_ned - wind_ned
    altitude_m: float
    rho_kgpm3: float
    g_mps2: float


def spec_row(af: Airframe, sa: eq.SpecArrays, i: int) -> SpecRow:
    """`SpecRow` of spec ``i`` of ``sa`` (its density ``sa.rho_kgpm3``) on airframe ``af``."""
    track = float(sa.track_rad[i])
    vg = tuple(sa.v_ground_ned_mps[i].tolist())
    wind = tuple(sa.wind_ned_mps[i].tolist())
    g = float(gravity_mps2(af, sa.altitude_m[i:i + 1])[0])    # (on the array, as the batch)
    return SpecRow(bool(sa.crab[i]), track, math.cos(track), math.sin(track), vg, wind,
                   (vg[0] - wind[0], vg[1] - wind[1], vg[2] - wind[2]), float(sa.altitude_m[i]),
                   float(sa.rho_kgpm3[i]), g)


def spec_arrays(spec: TrimSpec, density_kgpm3) -> eq.SpecArrays:
    """`SpecArrays.from_specs([spec], density_kgpm3)`, the same bits: the ground velocity
    (`frames.ground_velocity_ned`) on floats, its sums over the 3 components as numpy's
    (from 0.0, in order), the density on the one-element array."""
    v, h, gamma, track = (float(x) for x in (spec.airspeed_mps, spec.altitude_m, spec.gamma_rad,
                                             spec.track_rad))
    wn, we, wd = (float(x) for x in spec.wind_ned_mps)
    cg = math.cos(gamma)
    en, ee, ed = cg * math.cos(track), cg * math.sin(track), -math.sin(gamma)
    eW = 0.0 + en * wn + ee * we + ed * wd
    disc = eW * eW - (0.0 + wn * wn + we * we + wd * wd) + v * v
    gs = eW + math.sqrt(disc if disc >= 0 else math.nan)
    gs = gs if gs > 0 else math.nan
    h_ = np.array([h])
    rho = None if density_kgpm3 is None else np.asarray(density_kgpm3(h_), float)
    return eq.SpecArrays(np.array([v]), h_, np.array([gamma]), np.array([track]), np.array([[wn, we, wd]]),
                         np.array([spec.lateral == "crab"]), np.array([[gs * en, gs * ee, gs * ed]]),
                         np.array([gs]), rho)


def initial_guess(airframe: Airframe, sa: eq.SpecArrays, i: int) -> list:
    """`equations.initial_guess(airframe, sa, sa.rho_kgpm3)[i]` on floats, the same bits: its
    expressions in its order, ``x * x`` for its ``** 2`` on arrays, numpy's arctan2, hypot,
    arcsin and remainder (`frames.wrap_angle`) on the scalars, ``np.clip``'s and
    ``np.nan_to_num``'s maps (`_clip`, `_finite`), and `propulsion.throttle_for_thrust`'s."""
    a, g, m, t = airframe.aero, airframe.geometry, airframe.mass.m_kg, airframe.thrust
    V, gamma, track, rho = (float(x[i]) for x in (sa.airspeed_mps, sa.gamma_rad, sa.track_rad, sa.rho_kgpm3))
    crab = bool(sa.crab[i])
    qS = 0.5 * rho * (V * V) * g.S_m2
    W = m * G0_MPS2
    CLreq = W * math.cos(gamma) / qS
    det = a.CLalpha * a.Cmde - a.CLde * a.Cmalpha
    al = ((CLreq - a.CL0) * a.Cmde + a.CLde * a.Cm0) / det
    de = (-a.Cm0 - a.Cmalpha * al) / a.Cmde
    D = qS * (a.CD0 + airframe.k_induced * (CLreq * CLreq))
    # propulsion.throttle_for_thrust(airframe, D + W sin(gamma), V, rho)
    f = t.propeller_fraction
    c = 0.5 * rho * t.disk_area_m2 * t.C_prop
    qa = f * c * t.k_motor_mps ** 2          # (a Python constant's power in both)
    qb = (1.0 - f) * t.T_max_N
    rhs = (D + W * math.sin(gamma)) + f * c * (V * V)
    if not qa > 0:                           # (np.where(a > 0, ...), and all of a 0)
        thr = rhs / max(qb, 1e-9)
    else:
        thr = (-qb + math.sqrt(float(np.maximum(qb * qb + 4 * qa * rhs, 0.0)))) / (2 * qa)
    thr = _clip(thr, 0.02, 0.98)
    an, ae, ad = (float(x) for x in sa.v_ground_ned_mps[i] - sa.wind_ned_mps[i])
    gamma_air = float(np.arctan2(-ad, np.hypot(an, ae)))
    theta = gamma_air + al
    heading = track + float(wrap_angle(float(np.arctan2(ae, an)) - track))
    psi = heading if crab else track
    _, va, _ = ned_to_body_components(an, ae, ad, 0.0, theta, psi)
    beta = float(np.arcsin(_clip(va / V, -1.0, 1.0)))
    det_lat = a.Clda * a.Cndr - a.Cldr * a.Cnda
    cl, cn = a.Cl0 + a.Clbeta * beta, a.Cn0 + a.Cnbeta * beta
    da = (-cl * a.Cndr + cn * a.Cldr) / det_lat if det_lat != 0.0 else 0.0
    dr = (-cn * a.Clda + cl * a.Cnda) / det_lat if det_lat != 0.0 else 0.0
    CY = a.CY0 + a.CYbeta * beta + a.CYda * da + a.CYdr * dr
    phi = float(np.arcsin(_clip(-qS * CY / (W * math.cos(theta)), -0.5, 0.5)))
    return [_finite(x) for x in (theta, heading if crab else phi, de, da, dr, thr)]


def _finite(v: float) -> float:
    """``np.nan_to_num`` of a float: NaN to 0, +-inf to +-the largest float."""
    return _BIG if v == math.inf else -_BIG if v == -math.inf else 0.0 if v != v else v


def _clip(x: float, lo: float, hi: float) -> float:
    """``np.clip(x, lo, hi)`` on floats: numpy's min(max(x, lo), hi) with its comparisons
    (``a > b ? a : b``, a NaN x kept), so signed zeros and NaN come out as numpy's."""
    m = x if (x != x or x > lo) else lo
    return m if (m != m or m < hi) else hi


def _norm(f: list) -> float:
    """`equations._row_norms` of one row: the squares added in the same order."""
    s = f[0] * f[0]
    for v in f[1:]:
        s = s + v * v
    return math.sqrt(s)


def _max_abs(f: list) -> float:
    """`equations._row_max_abs` of one row (``np.maximum``: NaN if any entry is NaN)."""
    if any(v != v for v in f):
        return math.nan
    return max(abs(v) for v in f)


def _newton_step(J, f) -> list:
    """`equations._newton_steps` of one row: -J^-1 f by numpy's solve on the (1, 6, 6) array (its
    gesv per matrix, as in any batch; least squares where J is singular), then
    ``np.nan_to_num``'s map on floats (NaN to 0, +-inf to +-the largest float)."""
    try:
        x = np.linalg.solve(np.array([J]), np.array([f])[..., None])[0, :, 0].tolist()
    except np.linalg.LinAlgError:
        x = eq._solve_or_lstsq(np.array(J), np.array(f)).tolist()
    return [_finite(-v) for v in x]


def _damped(fun, z, step, r0, lo, hi):
    """`equations._damped` on one row: (znew, fnew, |fnew|)."""
    lam = 1.0
    znew = [_clip(a + s, a_lo, a_hi) for a, s, a_lo, a_hi in zip(z, step, lo, hi, strict=True)]
    fnew = fun(znew)
    r1 = _norm(fnew)
    for _ in range(6):
        if r1 < r0:
            break
        lam *= 0.5
        znew = [_clip(a + lam * s, a_lo, a_hi) for a, s, a_lo, a_hi in zip(z, step, lo, hi, strict=True)]
        fnew = fun(znew)
        r1 = _norm(fnew)
    return znew, fnew, r1


def bounded_newton_row(fun: Callable[[list], list], jac: Callable[[list], list], z0, lo, hi, *,
                       tol: float, max_iter: int = 40, fresh: int | None = None):
    """`equations.bounded_newton(fun, z0[None], lo[None], hi[None], tol=tol, max_iter=max_iter,
    jac=...)` for one row on Python floats: (z, residual, converged, iterations). ``jac(z)``
    the Jacobian (6 x 6 nested lists) at the row's first ``fresh`` iterations, then the last
    one again (`jsbsim_fast._chord`; None: at every iteration)."""
    lo, hi = [float(v) for v in lo], [float(v) for v in hi]
    z = [_clip(float(v), a, b) for v, a, b in zip(z0, lo, hi, strict=True)]
    f = fun(z)
    conv = False
    iters = stall = 0
    J = None
    for _ in range(max_iter):
        rmax = _max_abs(f)
        if rmax < tol:
            conv = True
            break
        if not math.isfinite(rmax):
            break
        if fresh is None or iters < fresh:     # (bounded_newton calls jac at every iteration)
            J = jac(z)
        step = _newton_step(J, f)
        r0 = _norm(f)
        znew, fnew, r1 = _damped(fun, z, step, r0, lo, hi)
        at_bound = any(v <= a or v >= b for v, a, b in zip(znew, lo, hi, strict=True))
        z, f = znew, fnew
        iters += 1
        stall = stall + 1 if at_bound and r1 > 0.9 * r0 else 0
        if stall >= 3:
            break
    if not conv:
        conv = _max_abs(f) < tol
    return z, f, conv, iters
