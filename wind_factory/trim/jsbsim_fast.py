"""The JSBSim root-finder's fast path (issue 15), for airframes with an in-house model and
no engine states of their own (Maraal): Newton on JSBSim's residual after run_ic and ONE
frozen pass (`wind_factory.jsbsim.state.Frozen.one_pass`), from the in-house trim, with
the in-house model's analytic Jacobian (`jacobian.jacobian_row`) as the Newton Jacobian,
so JSBSim is evaluated for residuals only. `JSBSimSolver` verifies every result on the
settled accelerations, as before.

What a batch shares (issue 23, `prepare`): the warm starts (the in-house trims) of all its
specs by one vectorised Newton, and the Newton Jacobians there, on the in-house airframe
with the thrust law of the level JSBSim flies (`warm_airframe`), each randomised spec on its
own airframe (`own_airframe`). Then JSBSim's thrust at the warm start is the in-house
trim's and the Jacobian's thrust slope is JSBSim's, what is left between the two models at
the full level is JSBSim's rotating WGS84 Earth and J2 gravity (a residual of ~3e-4 at the
warm start, three Newton steps to 1e-11) and the stall past the linear range.

Why one pass suffices: the one-frame lags (alpha-dot and beta-dot read the accelerations
of the pass before) scale with the accelerations themselves, so the one-pass residual has
the settled residual's root; at every converged trim the two agree to round-off
(tests/test_trim_jacobian.py: < 1e-13, measured 3e-15), off the trims to ~1e-5 of the
residual.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import TYPE_CHECKING, Callable, Sequence

import numpy as np

from ..errors import WindFactoryError
from ..model import atmosphere, earth
from ..model.airframe import Airframe, ControlLimits
from ..model.dynamics import gravity_mps2
from ..model.frames import ned_to_body_components
from ..model.propulsion import thrust_N
from ..randomise.parameters import airframe_with, inhouse_field
from . import equations as eq
from . import inhouse, one_spec
from . import jacobian as jac
from .jacobian import thrust_slope_N
from .spec import TrimSpec

if TYPE_CHECKING:
    from ..jsbsim.state import Frozen

#: the in-house warm start's tolerance (scaled residual): JSBSim's own Newton takes it from
#: there (the paper level's density differs by 1e-8 anyway, the full level's thrust by ~0.5 g)
WARM_TOL = 1e-8
#: the batched warm start's fresh Jacobians (`_chord`): then each row's last one again
FRESH_JACOBIANS = 3
#: relative thrust tolerance of the throttle probes (`throttle_for`)
THRUST_RTOL = 1e-7
#: below this scaled residual the Newton Jacobian of the step before is kept (`equations.newton_one`;
#: not above: the first step's thrust slope is a secant over the whole throttle change)
REUSE_BELOW = 1e-7
#: batches of at most this many specs are warm-started one by one on Python floats (`one_spec`:
#: the same bits; numpy's per-call cost is most of a small batch's: measured, 2 shared cores,
#: ms a spec batched / one by one: 4.4 / 0.85 alone, 0.96 / 0.43 in 4s, 0.42 / 0.42 in 12s)
ONE_BY_ONE = 8
ROOT_TOL = 1e-11          # scaled residual, as the in-house root-finder
FD_STEP = 1e-7            # forward-difference step of the fallback JSBSim Jacobian (as bounded_newton)
_INV_SCALE = [1.0 / float(k) for k in eq.RESIDUAL_SCALE]
_NO_RATES = (0.0, 0.0, 0.0)


class TimeLimit(WindFactoryError):
    """A trim ran past its time limit (caught by the solver: the trim is not converged)."""


def check_time(t0: float, limit: float | None) -> None:
    if limit is not None and time.perf_counter() - t0 > limit:
        raise TimeLimit


@dataclasses.dataclass(frozen=True)
class FastPath:
    """What `JSBSimSolver` hands its fast root-finder, the one interface between the two:
    the in-house reading of the airframe, the FDM's frozen-state evaluator, the control
    limits, the solver's map from unknowns to a frozen state, and its counters."""
    airframe: Airframe                       # the in-house reading, the level's thrust (`warm_airframe`)
    frozen: Frozen                           # `wind_factory.jsbsim.state.Frozen` of the FDM
    limits: tuple[float, float, float]       # surface deflection at full command [rad]
    values: Callable[[TrimSpec, list, list], tuple]   # (spec, v_ground_ned, z) -> `Frozen.start_values`'s
    counts: dict[str, int]                   # trims, evaluations, fd_jacobians (counted here)
    rotating_earth: bool = False             # JSBSim flies its rotating WGS84 Earth (`model.earth`)


def warm_airframe(paper: Airframe, level: Airframe) -> Airframe:
    """The airframe the warm starts and Newton Jacobians are computed on: the in-house reading
    (the paper level's model) with the thrust law of the level JSBSim flies (``level``:
    `load_airframe(..., fidelity=...)` of the solver's level; the full level's is the Beard &
    McLain propeller of the same family, `wind_factory.model.propulsion`). JSBSim's thrust at
    the warm start is then the in-house trim's to round-off (its density is US76's to 1e-8).
    What the in-house model still lacks of the full level: JSBSim's rotating WGS84 Earth and
    J2 gravity, and the stall aerodynamics past the linear range."""
    return paper if level.thrust == paper.thrust else dataclasses.replace(paper, thrust=level.thrust)


def own_airframe(airframe: Airframe, params: tuple[tuple[str, float], ...]) -> Airframe:
    """``airframe`` with a spec's airframe parameters (`TrimSpec.params`) the in-house model
    holds (`randomise.parameters.airframe_with`; the full-level-only ones, such as the
    stall's, are left out: the warm start does not see them); ``airframe`` itself where that
    changes nothing (a spec at the nominal values warm-starts exactly as one without any)."""
    held = tuple((p, v) for p, v in params if inhouse_field(p) is not None)
    if not held:
        return airframe
    own = airframe_with(airframe, held)
    return airframe if own == airframe else own


@dataclasses.dataclass(frozen=True)
class Batch:
    """Specs prepared for the fast root-finder (`prepare`): their arrays with the in-house
    (US76) density, bounds, the in-house initial guess, ground velocities, and per spec its
    in-house airframe, warm start (the in-house trim) and Newton Jacobian there (None:
    computed when needed)."""
    sa: eq.SpecArrays
    lo: np.ndarray
    hi: np.ndarray
    guess: np.ndarray
    v_ground_ned: list
    airframes: list
    warm: list
    jacobians: list
    start: list          # where JSBSim's Newton starts: the warm start, corrected by `earth_step`


def prepare(fp: FastPath, specs: Sequence[TrimSpec]) -> Batch:
    """What the fast root-finder needs of each spec, computed for all at once (numpy's
    per-call cost on one spec is most of a trim's): the in-house trims of the specs on the
    nominal airframe by the batched Newton (`equations.bounded_newton` on
    `inhouse.residual_batch` with `jacobian.jacobian_batch`), the rows it leaves unconverged
    and the specs with airframe parameters of their own one by one (`inhouse.solve_row` on
    their own airframe, `own_airframe`), the lagged Newton Jacobians at those warm starts, and
    where JSBSim flies its rotating Earth the Newton step it asks for (`earth_step`): JSBSim's
    Newton starts there. Every value is elementwise (one LAPACK solve per row), so a spec's row
    is the same in any batch (tests/test_trim_jacobian.py checks solve() against solve_many()
    bit for bit, tests/test_trim_fast_warm.py the batch's rows against each spec alone). A
    batch of at most ONE_BY_ONE specs (`JSBSimSolver.solve`'s one) is computed on Python floats
    instead (`one_spec`: the same bits, at a fifth of the cost; tests/test_trim_one_spec.py)."""
    af = fp.airframe
    sa, guess = _arrays_and_guess(af, specs)
    lo, hi = eq.bounds(ControlLimits(*fp.limits), sa)
    airframes = [own_airframe(af, s.params) for s in specs]
    finite = np.isfinite(sa.ground_speed_mps)
    nominal = np.array([a is af for a in airframes], dtype=bool) & finite
    warm = guess.copy()
    done = np.zeros(len(specs), dtype=bool)
    idx = np.nonzero(nominal)[0]
    jacobians: list = [None] * len(specs)
    # a few specs one by one on Python floats (`one_spec`: the same bits), the rest batched
    small = idx.size <= ONE_BY_ONE and one_spec.agrees()
    twin = _twin_warm_starts(af, sa, idx, guess, lo, hi, warm, done) if small else {}
    many = idx[[i not in twin for i in idx.tolist()]] if twin else idx
    if many.size:
        sub = sa.take(many)
        chord = _chord(lambda zz, ii: jac.jacobian_batch(af, sub, zz, ii), len(many))
        nr = eq.bounded_newton(lambda zz, ii: inhouse.residual_batch(af, sub, zz, ii), guess[many], lo[many],
                               hi[many], tol=WARM_TOL, jac=chord)
        ok = nr.converged & np.all(np.isfinite(nr.z), axis=1)
        warm[many[ok]] = nr.z[ok]
        done[many[ok]] = True
    for i in np.nonzero(finite & ~done)[0].tolist():
        a = airframes[i]
        warm[i] = _warm_start(a, sa, lo[i], hi[i], i, guess[i])   # (the nominal guess: a start)
        if a is not af:
            jacobians[i] = _row_jacobian(a, sa, i, warm[i].tolist())
    J_all = np.empty((len(specs), 6, 6))   # (the rows' Jacobians as an array, for `earth_step`)
    for i, row in list(twin.items()):
        try:
            jacobians[i] = jac.jacobian_one(af, row, warm[i].tolist(), lagged=True)
        except (ArithmeticError, ValueError):     # (batched, below)
            del twin[i]
            continue
        J_all[i] = jacobians[i]
    many = idx[[i not in twin for i in idx.tolist()]] if twin else idx
    if many.size:
        J = jac.jacobian_batch(af, sa, warm[many], many, lagged=True)
        J_all[many] = J
        for i, Ji in zip(many.tolist(), J.tolist(), strict=True):
            jacobians[i] = Ji
    start = warm.copy()
    rows = [i for i in np.nonzero(finite)[0].tolist() if jacobians[i] is not None]
    if fp.rotating_earth and rows:
        r = np.array(rows)
        for i in rows:
            if airframes[i] is not af:      # (their own, `_row_jacobian`)
                J_all[i] = jacobians[i]
        lat = np.array([specs[i].latitude_deg for i in rows])
        lon = np.array([specs[i].longitude_deg for i in rows])
        g = np.array([float(gravity_mps2(airframes[i], specs[i].altitude_m)) for i in rows])
        start[r] = np.clip(warm[r] + earth_step(sa.take(r), warm[r], J_all[r], lat, lon, g), lo[r], hi[r])
    return Batch(sa, lo, hi, guess, sa.v_ground_ned_mps.tolist(), airframes, warm.tolist(), jacobians,
                 start.tolist())


def _twin_warm_starts(af: Airframe, sa: eq.SpecArrays, idx, guess, lo, hi, warm, done) -> dict:
    """The batched warm start (`prepare`) of the specs ``idx`` one by one on Python floats
    (`one_spec.bounded_newton_row` on the twins `inhouse.residual_one`, `jacobian.jacobian_one`:
    the same bits), written into ``warm`` and ``done`` where converged; returns {spec: its
    `one_spec.SpecRow`} of the specs it solved, without those where a twin raised (what numpy
    lets become inf or NaN, Python may raise on: those are left to the batched path)."""
    twin = {}
    for i in idx.tolist():
        try:
            row = one_spec.spec_row(af, sa, i)
            z, _, conv, _ = one_spec.bounded_newton_row(
                lambda zz, r=row: inhouse.residual_one(af, r, zz),
                lambda zz, r=row: jac.jacobian_one(af, r, zz), guess[i], lo[i], hi[i], tol=WARM_TOL,
                fresh=FRESH_JACOBIANS)
        except (ArithmeticError, ValueError):
            continue
        twin[i] = row
        if conv and all(map(math.isfinite, z)):    # (bounded_newton's converged, finite rows)
            warm[i] = z
            done[i] = True
    return twin


def _arrays_and_guess(af: Airframe, specs: Sequence[TrimSpec]) -> tuple[eq.SpecArrays, np.ndarray]:
    """The specs' `SpecArrays` (the in-house density) and `equations.initial_guess` there; for
    a few specs on Python floats (`one_spec`, the same bits), unless a value there raises
    where numpy would give inf or NaN."""
    if len(specs) <= ONE_BY_ONE and one_spec.agrees():
        try:
            sa = (one_spec.spec_arrays(specs[0], atmosphere.density_kgpm3) if len(specs) == 1
                  else eq.SpecArrays.from_specs(specs, atmosphere.density_kgpm3))
            return sa, np.array([one_spec.initial_guess(af, sa, i) for i in range(len(specs))])
        except (ArithmeticError, ValueError):
            pass
    sa = eq.SpecArrays.from_specs(specs, atmosphere.density_kgpm3)
    return sa, eq.initial_guess(af, sa, sa.rho_kgpm3)


def earth_step(sa: eq.SpecArrays, z: np.ndarray, J: np.ndarray, latitude_deg, longitude_deg,
               g_mps2) -> np.ndarray:
    """The Newton step (n, 6) from the in-house trims z (n, 6) of specs ``sa`` that JSBSim's
    rotating WGS84 Earth asks for (`model.earth`: its J2 gravity with the centrifugal term
    instead of the in-house ``g_mps2`` straight down, and Coriolis at the ground velocity):
    the residual those add at z, in body axes and scaled, through the Newton Jacobians J
    (n, 6, 6). They are most of the full level's residual at the warm start (~3e-4 scaled; the
    translational accelerations predicted to ~3 %): JSBSim's residual at the start is 0.03-0.28
    of that at the in-house trim (tests/test_trim_fast_warm.py), one Newton step on JSBSim
    fewer (2 instead of 3). Elementwise, and one LAPACK solve per row: a row's step is the
    same in any batch."""
    vg = sa.v_ground_ned_mps
    r = None
    if len(z) <= ONE_BY_ONE and one_spec.agrees():    # (on floats: `one_spec.agrees`)
        try:
            r = np.array([earth_residual(a, b, h, tuple(v), att, g) for a, b, h, v, att, g in zip(
                np.asarray(latitude_deg).tolist(), np.asarray(longitude_deg).tolist(), sa.altitude_m.tolist(),
                vg.tolist(), zip(*(np.asarray(x).tolist() for x in eq.attitude(z, sa)), strict=True),
                np.asarray(g_mps2).tolist(), strict=True)])
        except (ArithmeticError, ValueError):     # (math's domain errors: on arrays)
            r = None
    if r is None:
        r = earth_residual(latitude_deg, longitude_deg, sa.altitude_m, (vg[:, 0], vg[:, 1], vg[:, 2]),
                           eq.attitude(z, sa), g_mps2)
    # (one row at a time, a singular Jacobian by least squares: `equations.newton_one`'s step)
    return np.array([eq._newton_step_one(Ji, ri) for Ji, ri in zip(J, r.tolist(), strict=True)])


def earth_residual(latitude_deg, longitude_deg, altitude_m, v_ground_ned, attitude, g_mps2) -> np.ndarray:
    """What JSBSim's rotating WGS84 Earth adds to the in-house residual (`earth_step`), scaled,
    (n, 6) for arrays of n states (6 for floats): J2 gravity with the centrifugal term less
    the in-house ``g_mps2`` straight down, and Coriolis at the ground velocity ``v_ground_ned``
    (north, east, down), in the body axes of ``attitude`` (phi, theta, psi); the moments' 0."""
    gn, ge, gd = earth.gravity_ned_mps2(latitude_deg, longitude_deg, altitude_m)
    cn, ce, cd = earth.coriolis_ned_mps2(latitude_deg, *v_ground_ned)
    body = ned_to_body_components(gn + cn, ge + ce, gd - g_mps2 + cd, *attitude)
    r = np.zeros(np.shape(attitude[0]) + (6,))
    for k in range(3):
        r[..., k] = body[k] / eq.RESIDUAL_SCALE[k]
    return r


def _chord(jacobian, n: int, fresh: int = FRESH_JACOBIANS):
    """``jacobian(z, idx)`` for `equations.bounded_newton`'s first ``fresh`` iterations, then each
    row's last one again (a chord step: the later steps move z by ~the residual, which moves
    the Jacobian by as little). bounded_newton iterates every active row at every
    iteration, so a row's k-th call is its k-th iteration in any batch."""
    kept = np.empty((n, 6, 6))
    calls = [0]

    def jac_(z, idx):
        calls[0] += 1
        if calls[0] <= fresh:
            kept[idx] = jacobian(z, idx)
        return kept[idx]

    return jac_


def _warm_start(af: Airframe, sa: eq.SpecArrays, lo, hi, i: int, z0) -> np.ndarray:
    """The in-house trim of spec ``i`` from z0 (same airframe files; the in-house density, US76,
    1e-8 off JSBSim's), converged or not; z0 where it is not finite."""
    z0 = np.asarray(z0, dtype=float).reshape(6)
    warm = inhouse.solve_row(af, sa, i, lo, hi, z0, tol=WARM_TOL)
    return warm.z[0] if np.all(np.isfinite(warm.z[0])) else z0


def _row_jacobian(af: Airframe, sa: eq.SpecArrays, i: int, z: list):
    """The lagged in-house Jacobian of spec ``i`` at z (its own thrust law's slope, the
    in-house density): `jacobian.jacobian_row`."""
    return jac.jacobian_row(af, crab=bool(sa.crab[i]), z=z, v_ground_ned=sa.v_ground_ned_mps[i].tolist(),
                            wind_ned=sa.wind_ned_mps[i].tolist(), altitude_m=float(sa.altitude_m[i]),
                            rho_kgpm3=float(sa.rho_kgpm3[i]), track_rad=float(sa.track_rad[i]), lagged=True)


class _Trim:
    """One trim's Newton system on JSBSim (`newton`): the residual after run_ic and one
    frozen pass, the thrust JSBSim reported per evaluation, and the Newton Jacobian."""

    def __init__(self, fp: FastPath, spec: TrimSpec, batch: Batch, i: int, z0: list, J, *, t0: float,
                 limit: float | None) -> None:
        self.fp, self.spec, self.t0, self.limit = fp, spec, t0, limit
        self.lo, self.hi, self.vg = batch.lo[i], batch.hi[i], batch.v_ground_ned[i]
        self.af = batch.airframes[i]
        self.thrust: list[tuple[float, float]] = []   # (throttle, JSBSim's thrust [N]) per evaluation
        # the unknowns of the last evaluation; whether the thrust laws agree at the warm
        # start (None: not evaluated yet); the probes' slope of the first step and tangent
        self.last = None
        self.matched = None
        self.first_slope = None
        self.tangent = None
        self.J0 = J
        self.batch, self.i, self.z0 = batch, i, list(z0)
        self.V, self.rho_ih = spec.airspeed_mps, float(batch.sa.rho_kgpm3[i])
        self.target = float(thrust_N(self.af, z0[5], self.V, self.rho_ih))   # the in-house trim's thrust

    def residual(self, z):
        """The scaled residual at z after run_ic and one frozen pass."""
        fp = self.fp
        check_time(self.t0, self.limit)
        fp.counts["evaluations"] += 1
        # the first evaluation from a canonical IC (jst.load_canonical_ic), then this
        # trim's own evaluations only: the result depends on the spec alone
        first = self.last is None
        acc = evaluate_one_pass(fp, self.spec, self.vg, z, canonical=first)
        self.last = list(z)
        if first or not self.matched:
            T = fp.frozen.thrust()
            self.thrust.append((z[5], T))
        if first:
            # where the thrust laws differ, where does JSBSim's thrust reach the in-house
            # trim's (thrust probes at this state)? The first step's thrust slope is the
            # secant to there
            target = self.target
            self.matched = abs(T - target) <= THRUST_RTOL * max(abs(target), 1.0)
            if not self.matched:
                lo, hi = self.lo, self.hi
                thr, T_thr, self.tangent = throttle_for(
                    fp.frozen, target, z[5], lo[5], hi[5], T,
                    float(thrust_slope_N(self.af, z[5], self.V, self.rho_ih)))
                if thr != z[5]:
                    self.first_slope = (T_thr - T) / (thr - z[5])
        return [a * k for a, k in zip(acc, _INV_SCALE, strict=True)]

    def slope(self):
        """d T / d throttle [N] for the Newton Jacobian where the thrust laws differ (None: the
        in-house law's, the Jacobian's own): the first step the secant to the throttle of
        the in-house trim's thrust; then the secant of the last two evaluations once they are
        close (1e-3), the probes' tangent there before."""
        thrust = self.thrust
        if self.matched or len(thrust) == 1:
            return self.first_slope
        (t1, T1), (t2, T2) = thrust[-1], thrust[-2]
        if t1 != t2 and (abs(t1 - t2) < 1e-3 or self.tangent is None):
            return (T1 - T2) / (t1 - t2)
        return self.tangent

    def model_jacobian(self, z):
        """The model's lagged Jacobian at the warm start (`prepare`), its thrust column
        (linear in the slope) at JSBSim's slope where the laws differ: the later steps move
        the attitude and the deflections by ~the residual, which moves the rest of it by as
        little."""
        if self.J0 is None:
            self.J0 = _row_jacobian(self.af, self.batch.sa, self.i, self.z0)
        k = self.slope()
        if not k:
            return self.J0
        r = k / float(thrust_slope_N(self.af, self.z0[5], self.V, self.rho_ih))
        return [[*row[:5], row[5] * r] for row in self.J0]

    def fd_jacobian(self, z, f):
        """Forward differences of the residual itself (after a step that fell short)."""
        self.fp.counts["fd_jacobians"] += 1
        hi = self.hi
        J = np.empty((6, 6))
        for j in range(6):
            h = FD_STEP if z[j] + FD_STEP <= hi[j] else -FD_STEP
            zp = list(z)
            zp[j] += h
            J[:, j] = (np.asarray(self.residual(zp)) - f) / h
        return J


def newton(fp: FastPath, spec: TrimSpec, batch: Batch, i: int, z0=None, *, t0: float,
           limit: float | None) -> eq.NewtonResult:
    """Newton on JSBSim's residual after run_ic and one frozen pass (`state.Frozen.one_pass`:
    the settled residual's root at a third of the cost) with the in-house model's analytic
    Jacobian (`jacobian.jacobian_row`, alpha-dot and beta-dot lags included) as the Newton
    Jacobian, so JSBSim is evaluated for residuals only (`equations.newton_one`; a
    finite-difference JSBSim Jacobian only after a step that fell short), from the
    in-house trim (the batch's, `prepare`; from ``z0`` when given). Leaves the FDM at its
    last evaluation, the returned unknowns.

    The warm start's airframe has the level's thrust law (`warm_airframe`), so JSBSim's
    thrust there is the in-house trim's and the Jacobian's thrust slope is JSBSim's. Where
    the laws differ (checked at the first evaluation), the Newton Jacobian's slope
    d T / d throttle is JSBSim's own: for the first step the secant from the warm start's
    throttle to the one where JSBSim's thrust equals the in-house trim's (`throttle_for`,
    probes at the first evaluation's state), then the secant over the thrust JSBSim
    reported at the last two throttles evaluated."""
    if z0 is None:
        zw, J = batch.start[i], batch.jacobians[i]
    else:
        zw = _warm_start(batch.airframes[i], batch.sa, batch.lo[i], batch.hi[i], i, z0).tolist()
        J = None
    fp.counts["trims"] += 1
    trim = _Trim(fp, spec, batch, i, zw, J, t0=t0, limit=limit)
    nr = eq.newton_one(trim.residual, trim.model_jacobian, zw, trim.lo, trim.hi, tol=ROOT_TOL, max_iter=30,
                       fd_jac=trim.fd_jacobian, reuse_below=REUSE_BELOW)
    if trim.last != nr.z[0].tolist():       # (newton_one evaluates its result last)
        evaluate_one_pass(fp, spec, trim.vg, nr.z[0].tolist(), canonical=False)
    return nr


def evaluate_one_pass(fp: FastPath, spec: TrimSpec, v_ground_ned, z, *, canonical: bool) -> list[float]:
    """`state.Frozen.one_pass` at unknowns z of ``spec``, on plain values (`Frozen.start_values`)."""
    head, uvw, surfaces, throttle = fp.values(spec, v_ground_ned, z)
    frozen = fp.frozen
    frozen.start_values(head, uvw, _NO_RATES, surfaces, throttle, spec.wind_ned_mps, spec.params,
                        canonical=canonical)
    return frozen.pass_accelerations()


def throttle_for(frozen: Frozen, target_n: float, thr: float, lo: float, hi: float, thrust_n: float,
                 slope_n: float, max_probes: int = 12) -> tuple[float, float, float | None]:
    """(throttle, thrust [N], slope [N] there) where JSBSim's thrust is ``target_n`` at the
    state the FDM ``frozen`` holds, given that throttle ``thr`` gives ``thrust_n``: a secant on
    `state.Frozen.thrust_at` probes kept in [lo, hi], to THRUST_RTOL of the thrust; the slope
    is the last secant (None: no probe was needed)."""
    a, Ta = thr, thrust_n
    b = min(max(a + (target_n - Ta) / max(slope_n, 1e-9), lo), hi)   # slope_n: the in-house law's
    slope = None
    for _ in range(max_probes):
        if abs(Ta - target_n) <= THRUST_RTOL * max(abs(target_n), 1.0) or b == a:
            break
        Tb = frozen.thrust_at(b)
        if Tb == Ta:
            break
        slope = (Tb - Ta) / (b - a)
        a, Ta, b = b, Tb, min(max(b + (target_n - Tb) / slope, lo), hi)
    return a, Ta, slope
