"""The JSBSim root-finder for airframes whose engines have a state of their own (propeller
RPM, manifold pressure: JSBSim's pa28, c172x, c310), issue 23.

The root is the one the solver had: JSBSim's settled accelerations at a frozen state with
the engines in true steady state vanish (to ROOT_TOL, scaled). What makes a trim cheaper:

- within one trim each evaluation is carried from the one before (`carried.restart`: no
  reset), so the engines start from a nearby steady state, and JSBSim's own
  ``GetSteadyState`` (C++, the engines alone) brings them to this one
  (`engines.near_steady_state`; a constant-speed propeller: secant steps on its blade angle
  from the one it holds, `engines._governed_near`): ~20-100 us instead of ~1-3 ms of Newton
  steps in time from an engine start (the manifold-pressure lag halves at each of them);
- passes until no acceleration moves by 1e-11 (`carried.carried_accelerations`) instead of a
  bit-for-bit repeat; the Jacobian's differences at most 3 passes (`FD_PASSES`), the
  surfaces' without run_ic or engine solve;
- the first step from the level polar's Jacobian (`polar_jacobians`, once per solver, from
  the airframe alone, as the polar and the guess), its theta and bank columns turned to the
  spec's own kinematics (`_attitude_kinematics`: crosswind and bank turn alpha and beta
  otherwise than at the polar's wings-level no-wind trims, whose bank column is ~80 % off
  there), Broyden's update after: ~8-10 evaluations a trim instead of ~13-14 (a poor step
  still gets forward differences);
- a Newton step's residual settled to `STEP_RTOL` of itself (far from the root a few
  digits do), the ones forward differences are taken from to 1e-11;
- the Newton on Python floats, and one polishing step below ROOT_TOL x `POLISH`, so that
  the point is the root's to round-off whatever path led there.

Nothing of a trim survives into the next: a trim's first evaluation is its start (a reset,
the canonical IC, the guess's state, the engines started: `carried.started_values`; the
guess's density from the polar's, `polar_density`, as it is needed before that start), and
its evaluations are a sequence fixed by its spec (the polar's Jacobians depend on the
airframe alone). The end point is evaluated again from a
full `Frozen.start` (a reset: nothing of the path), the engines brought to steady state
from there by `engines.steady_state` (with ``presolve``: GetSteadyState, then the same
Newton steps in time as before, which test it), and `JSBSimSolver._verify` checks it on the
settled accelerations, as before; a steady state whose Newton steps did not settle fails
the trim (the old path did not look; with ``presolve`` they settle where the old ones
did not, pa28 near idle).
"""

from __future__ import annotations

import math
import weakref
from typing import TYPE_CHECKING

import numpy as np

from ..jsbsim import carried
from ..jsbsim import engines as jeng
from ..jsbsim import state as jst
from ..jsbsim.fdmexec import suspended
from ..jsbsim.properties import P
from ..model import atmosphere as atm
from ..model.airframe import ControlLimits
from ..model.atmosphere import G0_MPS2
from . import envelope, one_spec
from . import equations as eq
from .envelope import LevelPolar
from .jsbsim_fast import ROOT_TOL, TimeLimit, check_time
from .spec import TrimResult, TrimSpec

if TYPE_CHECKING:
    from .jsbsim_trim import JSBSimSolver


#: forward-difference step of the Jacobian (as `equations.bounded_newton`)
FD_STEP = 1e-7
#: frozen passes of a difference's evaluation: it starts from the settled residual, so the
#: one-frame lags' transient is the perturbation's own (~1e-2 of its effect after the first
#: pass, contracting by ~1e-2 a pass for c172x): after 3 passes ~1e-6 of the difference
FD_PASSES = 3
#: the Jacobian's columns that change the attitude (a new IC: run_ic), and the one that
#: changes what the engines see (their steady state again); the surfaces' columns need
#: neither (commands set on the state the FDM holds, then settled)
_ATTITUDE_COLS = (0, 1)
_THROTTLE_COL = 5


#: `carried.carried_accelerations`' relative settling tolerance of a Newton step's residual:
#: its lags' share left ~1e-3 of itself (a step here lowers the residual by ~1e-2-1e-3, so
#: the step and the residual-norm test need ~3 digits: 200 specs of pa28 and of c172x take
#: the same evaluations a trim as at 1e-6, ~0.5-0.6 passes fewer an evaluation; near the
#: root CARRIED_SETTLE_ATOL rules, so the converged point is the same to ~2e-10 relative).
#: A residual that a forward difference is taken from is settled to CARRIED_SETTLE_ATOL
#: (its error / FD_STEP enters the Jacobian)
STEP_RTOL = 1e-3

_INV_SCALE = [1.0 / float(k) for k in eq.RESIDUAL_SCALE]
_NO_RATES = (0.0, 0.0, 0.0)   # a straight trim's body rates


class Evaluations:
    """The scaled residual of one trim and its forward-difference Jacobian, each
    evaluation carried from the one before (`carried.carried_accelerations`: the engines in
    steady state from the one they hold, settled). Python floats (numpy's per-call overhead
    on 6-vectors costs more than the arithmetic). ``counts``: the solver's counters."""

    def __init__(self, fz: jst.Frozen, make_values, counts: dict[str, int], wind_ned=None, *,
                 start_params=None) -> None:
        self.fz = fz
        self.make_values = make_values    # unknowns -> `JSBSimSolver._state_values`' tuple
        self.wind_ned = wind_ned          # the spec's wind (NED, blowing toward) [m/s]
        self.counts = counts
        self._at: list[float] | None = None   # the unknowns the FDM holds (after `residual`)
        self._loose = False   # ... settled to STEP_RTOL only
        self._memo: dict = {}   # `engines.near_steady_state`'s, this trim's only
        # not None: the first evaluation starts the trim (`carried.started_values`, the
        # canonical IC and these airframe parameters), the others are carried from it
        self._start_params = start_params

    def _pass(self, z: list[float], *, ic: bool, engines: bool, max_passes: int = 40,
              rtol: float = 0.0) -> list[float]:
        head, uvw, surfaces, throttle = self.make_values(z)
        if ic and self._start_params is not None:
            params, self._start_params = self._start_params, None
            acc = carried.started_values(self.fz, head, uvw, _NO_RATES, surfaces, throttle, self.wind_ned,
                                         params, max_passes=max_passes, memo=self._memo, rtol=rtol)
        else:
            acc = carried.carried_values(self.fz, head, uvw, _NO_RATES, surfaces, throttle, self.wind_ned,
                                         ic=ic, engines=engines, max_passes=max_passes, memo=self._memo,
                                         rtol=rtol)
        self.counts["evaluations"] += 1
        return [a * k for a, k in zip(acc, _INV_SCALE, strict=True)]

    def residual(self, z: list[float], *, rtol: float = 0.0) -> list[float]:
        """The settled accelerations at z with the engines in steady state, scaled (``rtol``:
        `carried.carried_accelerations`'; a Jacobian at z continues its passes to 1e-11)."""
        f = self._pass(z, ic=True, engines=True, rtol=rtol)
        self._at = list(z)
        self._loose = rtol != 0.0
        return f

    def jacobian(self, z: list[float], f: list[float], hi: list[float]) -> np.ndarray:
        """Forward differences d f_i / d z_j at z (f: the residual there; stepping inward at
        the upper bound), each column as `_ATTITUDE_COLS` says."""
        if self._at != list(z):
            f = self.residual(z)
        elif self._loose:   # the FDM holds z's state: its passes continued to 1e-11
            f = self._pass(z, ic=False, engines=False)
        self.counts["fd_jacobians"] += 1
        J = np.empty((6, 6))
        for j in [j for j in range(6) if j not in _ATTITUDE_COLS] + list(_ATTITUDE_COLS):
            h = FD_STEP if z[j] + FD_STEP <= hi[j] else -FD_STEP
            zp = list(z)
            zp[j] += h
            attitude = j in _ATTITUDE_COLS
            fp = self._pass(zp, ic=attitude, engines=attitude or j == _THROTTLE_COL, max_passes=FD_PASSES)
            J[:, j] = [(a - b) / h for a, b in zip(fp, f, strict=True)]
        self._at = None   # the FDM holds the last perturbation
        return J


def _norm(v: list[float]) -> float:
    return math.sqrt(sum(x * x for x in v))


#: a root-finder that stops at a residual just below ROOT_TOL leaves ~ROOT_TOL / J of
#: the unknowns: below ROOT_TOL x POLISH one step more, so that the point is the root's to
#: round-off whatever path led there (a small command, ~1e-4, otherwise moves by ~1e-8 of
#: itself between two paths). That step is taken without an evaluation of its own: the
#: point before it already met ROOT_TOL, the step from there is ~1e-12 of the unknowns,
#: and the end point is evaluated from a reset and verified anyway (`solve`, `_verify`).
#: (Evaluated, it was kept where it lowered the residual norm: in 400 pa28 and c172x trims
#: it always did, so the end points are the same bit for bit; ~0.4 evaluations a trim less.)
POLISH = 1e-1


def newton(ev: Evaluations, z0, lo, hi, *, tol: float = ROOT_TOL, max_iter: int = 30,
           J0: np.ndarray | None = None) -> eq.NewtonResult:
    """`equations.bounded_newton` for one trim (the same damping: at most 6 halvings until
    the residual norm falls; box clipping; the stall rule; Broyden's update of the Jacobian
    after every step (made when the next step uses it), a new forward-difference one after a
    poor step: one that needed halving or lowered the residual norm by under 10 %; Broyden's
    secant steps that lower it less than 4x still converge, faster than 6 differences
    would), on `Evaluations`;
    converged below ``tol``, then polished (`POLISH`; the result's residual is then that of
    the point before the polishing step). ``J0``: the first step's Jacobian (None: forward
    differences at z0)."""
    lo, hi = np.asarray(lo, dtype=float).tolist(), np.asarray(hi, dtype=float).tolist()
    z0 = np.asarray(z0, dtype=float).ravel().tolist()
    z = [min(max(v, a), b) for v, a, b in zip(z0, lo, hi, strict=True)]
    f = ev.residual(z, rtol=STEP_RTOL)
    J = J0
    need_J = J0 is None
    stall = iters = 0
    conv = False
    r0 = _norm(f)   # |f|, carried as the accepted step's |fnew| (the same sum, the same value)
    broyden = None
    for _ in range(max_iter + 1):
        rmax = max(map(abs, f))
        if rmax < tol:
            if conv or rmax < tol * POLISH:
                break
            conv = True   # one step more
        elif not math.isfinite(rmax) or iters >= max_iter:
            break
        if need_J and not conv:
            J = ev.jacobian(z, f, hi)
        elif broyden is not None:   # the last step's update (none after the last step)
            J = _broyden(J, *broyden)
        broyden = None
        step = eq._newton_step_one(J, f)
        lam = 1.0
        znew = [min(max(a + s, zl), zh) for a, s, zl, zh in zip(z, step, lo, hi, strict=True)]
        if conv:   # the polishing step: taken, not evaluated (`POLISH`)
            z = znew
            iters += 1
            break
        fnew = ev.residual(znew, rtol=STEP_RTOL)
        r1 = _norm(fnew)
        for _ in range(6):
            if r1 < r0:
                break
            lam *= 0.5
            znew = [min(max(a + lam * s, zl), zh) for a, s, zl, zh in zip(z, step, lo, hi, strict=True)]
            fnew = ev.residual(znew, rtol=STEP_RTOL)
            r1 = _norm(fnew)
        at_bound = any(v <= zl or v >= zh for v, zl, zh in zip(znew, lo, hi, strict=True))
        stall = stall + 1 if at_bound and r1 > 0.9 * r0 else 0
        need_J = r1 > 0.9 * r0 or lam < 1.0
        broyden = (z, znew, f, fnew)   # Broyden's update, made where the next step uses J
        z, f, r0 = znew, fnew, r1
        iters += 1
        if stall >= 3:
            break
    conv = conv or max(abs(v) for v in f) < tol
    return eq.NewtonResult(z=np.array([z]), residual=np.array([f]), converged=np.array([conv]),
                           iterations=np.array([iters]), n_evaluations=0)


def _broyden(J: np.ndarray, z: list[float], znew: list[float], f: list[float],
             fnew: list[float]) -> np.ndarray:
    """Broyden's rank-one update of J for the step z -> znew (`equations._broyden`, one
    system): the differences on floats (numpy's subtraction, the same values), the products
    in numpy (its BLAS dot and matrix-vector sums are ordered otherwise than a Python sum:
    18,865 of 20,000 random 6 x 6 products differ)."""
    dz = np.array([a - b for a, b in zip(znew, z, strict=True)])
    dzz = float(dz @ dz)
    if dzz > 0.0:
        u = (np.array([a - b for a, b in zip(fnew, f, strict=True)]) - J @ dz) / dzz
        J = J + u[:, None] * dz   # (np.outer's product)
    return J


#: the level polar's Jacobians per solver (`polar_jacobians`), with the polar they belong to
_POLAR_J: "weakref.WeakKeyDictionary[JSBSimSolver, tuple[LevelPolar, np.ndarray]]" = \
    weakref.WeakKeyDictionary()


def polar_jacobians(solver: "JSBSimSolver", polar: LevelPolar) -> np.ndarray:
    """The forward-difference Jacobian (n, 6, 6) at each trim of the level polar, built once
    per solver from the airframe alone (as the polar), so that a trim's first step needs
    none of its own."""
    got = _POLAR_J.get(solver)
    if got is not None and got[0] is polar:
        return got[1]
    out = np.empty((polar.airspeed_mps.size, 6, 6))
    for i, V in enumerate(polar.airspeed_mps):
        spec = envelope.level_spec(float(V), polar.altitude_m)
        sa = eq.SpecArrays.from_specs([spec])
        _, hi = eq.bounds(ControlLimits(*solver.limits), sa)
        solver._start(spec, sa.v_ground_ned_mps[0], phi_rad=0.0, theta_rad=spec.gamma_rad,
                      psi_rad=spec.track_rad)
        vg = sa.v_ground_ned_mps[0].tolist()
        ev = Evaluations(solver._frozen, lambda z, spec=spec, vg=vg: solver._state_values(spec, vg, z),
                         solver._counts, spec.wind_ned_mps)
        z = [float(v) for v in polar.z[i]]
        out[i] = ev.jacobian(z, ev.residual(z), hi[0].tolist())
    _POLAR_J[solver] = (polar, out)
    return out


def _turned(a, phi: float, theta: float, psi: float) -> list[tuple[float, float, float]]:
    """The NED vector ``a`` in body axes (C_bn = R_phi R_theta R_psi) and its derivatives by
    phi, theta and psi (R' R^T of each rotation: the cross product with its axis)."""
    cf, sf, ct, st, cs, ss = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                              math.cos(psi), math.sin(psi))
    d = (cs * a[0] + ss * a[1], -ss * a[0] + cs * a[1], a[2])           # R_psi a
    c = (ct * d[0] - st * d[2], d[1], st * d[0] + ct * d[2])            # R_theta d

    def r_phi(x):
        return (x[0], cf * x[1] + sf * x[2], -sf * x[1] + cf * x[2])

    def r_theta(x):
        return (ct * x[0] - st * x[2], x[1], st * x[0] + ct * x[2])

    b = r_phi(c)
    return [b, (0.0, b[2], -b[1]), r_phi((-c[2], 0.0, c[0])), r_phi(r_theta((d[1], -d[0], 0.0)))]


def _attitude_kinematics(solver: "JSBSimSolver", spec: TrimSpec, vg: list[float],
                         z) -> tuple[np.ndarray, np.ndarray]:
    """d(alpha, beta) / d(z0, z1) (2, 2) and gravity's share of the residual's attitude
    columns (6, 2) at unknowns z (z0 theta; z1 the bank, or the heading of a crab):
    the body axes turning the air-relative velocity and gravity (pure kinematics)."""
    theta = float(z[0])
    phi, psi = (0.0, float(z[1])) if spec.lateral == "crab" else (float(z[1]), spec.track_rad)
    air = [g - w for g, w in zip(vg, spec.wind_ned_mps, strict=True)]
    (u, v, w), *dv = _turned(air, phi, theta, psi)
    _, *dg = _turned((0.0, 0.0, G0_MPS2), phi, theta, psi)
    cols = (dv[1], dv[2] if spec.lateral == "crab" else dv[0])
    gcols = (dg[1], dg[2] if spec.lateral == "crab" else dg[0])
    uw2 = u * u + w * w
    cb = math.sqrt(uw2 / (uw2 + v * v))   # cos(beta); V does not turn
    V = math.sqrt(uw2 + v * v)
    A = np.array([[(u * c[2] - w * c[0]) / uw2 for c in cols], [c[1] / (V * cb) for c in cols]])
    g0, g1 = gcols
    k0, k1, k2 = _INV_SCALE[:3]
    G = np.array([[g0[0] * k0, g1[0] * k0], [g0[1] * k1, g1[1] * k1], [g0[2] * k2, g1[2] * k2],
                  _NO_G, _NO_G, _NO_G])
    return A, G


_NO_G = (0.0, 0.0)   # gravity's share of the rotational residuals


def _polar_air_jacobians(solver: "JSBSimSolver", polar: LevelPolar, Js: np.ndarray) -> np.ndarray:
    """The residual's derivatives by alpha and beta (n, 6, 2) at each polar trim, from its
    attitude columns less gravity's share (`_attitude_kinematics`: at the polar's wings-level,
    no-wind trims d(alpha, beta)/d(theta, phi) = ((1, 0), (0, sin alpha)), invertible)."""
    got = _POLAR_AB.get(solver)
    if got is not None and got[0] is Js:
        return got[1]
    out = np.empty((polar.airspeed_mps.size, 6, 2))
    for i, V in enumerate(polar.airspeed_mps):
        spec = envelope.level_spec(float(V), polar.altitude_m)
        vg = eq.SpecArrays.from_specs([spec]).v_ground_ned_mps[0].tolist()
        A, G = _attitude_kinematics(solver, spec, vg, [float(v) for v in polar.z[i]])
        out[i] = (Js[i][:, :2] - G) @ np.linalg.inv(A)
    _POLAR_AB[solver] = (Js, out)
    return out


_POLAR_AB: "weakref.WeakKeyDictionary[JSBSimSolver, tuple[np.ndarray, np.ndarray]]" = \
    weakref.WeakKeyDictionary()


def _polar_jacobian(solver: "JSBSimSolver", polar: LevelPolar, spec: TrimSpec,
                    rho: float, vg: list[float] | None = None, z0=None) -> np.ndarray | None:
    """The level polar's Jacobian at the spec's equivalent airspeed (interpolated, as
    `envelope.polar_guess` interpolates its unknowns), with ``vg`` (the spec's ground
    velocity) and ``z0`` (the guess) its attitude columns at the guess's kinematics
    (`_polar_air_jacobians`, `_attitude_kinematics`); None without a polar of two trims."""
    if polar.airspeed_mps.size < 2:
        return None
    Js = polar_jacobians(solver, polar)
    Ve = spec.airspeed_mps * math.sqrt(rho / polar.rho)
    Vs = polar.airspeed_mps
    # (np.clip's values, on Python numbers: ~5 us a call on a scalar)
    k = min(max(int(np.searchsorted(Vs, Ve)) - 1, 0), Vs.size - 2)
    w = min(max(float((Ve - Vs[k]) / (Vs[k + 1] - Vs[k])), 0.0), 1.0)
    J = (1.0 - w) * Js[k] + w * Js[k + 1]
    if z0 is not None:
        # the attitude columns at the spec's own kinematics: its wind, bank and sideslip
        # turn (alpha, beta) differently than the polar's wings-level no-wind trims
        F = _polar_air_jacobians(solver, polar, Js)
        A, G = _attitude_kinematics(solver, spec, vg, np.asarray(z0, dtype=float).ravel().tolist())
        J[:, :2] = ((1.0 - w) * F[k] + w * F[k + 1]) @ A + G
    return J


def polar_density(solver: "JSBSimSolver", polar: LevelPolar, altitude_m: float) -> float:
    """JSBSim's air density [kg/m^3] at ``altitude_m`` as the level polar gives it: the
    polar's own (read from JSBSim at its altitude) times the standard atmosphere's density
    ratio (`model.atmosphere`, US 1976 with JSBSim's constants: its densities are 1.34e-8
    below JSBSim's, the same share at every altitude to ~5e-11 over 0-2 km, so the ratio is
    JSBSim's to ~5e-11). A trim's guess needs it before its start (`solve`)."""
    got = _POLAR_RHO.get(solver)
    if got is None or got[0] is not polar:
        got = _POLAR_RHO[solver] = (polar, polar.rho / float(atm.density_kgpm3(polar.altitude_m)))
    return got[1] * atm.density_float_kgpm3(altitude_m)   # (`density_kgpm3`'s bits, on floats)


#: `polar_density`'s factor per solver (JSBSim's density at the polar over the standard's)
_POLAR_RHO: "weakref.WeakKeyDictionary[JSBSimSolver, tuple[LevelPolar, float]]" = weakref.WeakKeyDictionary()


def spec_arrays_and_bounds(spec: TrimSpec,
                           limits: ControlLimits) -> tuple[eq.SpecArrays, np.ndarray, np.ndarray]:
    """``SpecArrays.from_specs([spec])`` and `equations.bounds` there, the same bits, for
    `JSBSimSolver._solve_root`'s engine branch (numpy on one spec cost ~60 us a trim): the
    arrays by `one_spec.spec_arrays` (where `one_spec.agrees`; the batched path where a
    value raises where numpy gives inf or NaN), the bounds' rows from their floats (a crab's
    heading bounds the track -+ ANGLE_BOUND: one IEEE sum, as numpy's on the array)."""
    sa = None
    if one_spec.agrees():
        try:
            sa = one_spec.spec_arrays(spec, None)
        except (ArithmeticError, ValueError):
            sa = None
    if sa is None:
        sa = eq.SpecArrays.from_specs([spec])
    a, de, da, dr = (float(x) for x in (eq.ANGLE_BOUND, limits.elevator_max_rad, limits.aileron_max_rad,
                                        limits.rudder_max_rad))
    lo1, hi1 = -a, a
    if bool(sa.crab[0]):
        track = float(sa.track_rad[0])
        lo1, hi1 = track - a, track + a
    lo = np.array([[-a, lo1, -de, -da, -dr, 0.0]])
    hi = np.array([[a, hi1, de, da, dr, 1.0]])
    return sa, lo, hi


def solve(solver: "JSBSimSolver", spec: TrimSpec, sa: eq.SpecArrays, z0: np.ndarray | None, lo: np.ndarray,
          hi: np.ndarray, t0: float, limit: float | None, *, polar: LevelPolar | None = None) -> TrimResult:
    """`JSBSimSolver._solve_root`'s Newton for an airframe with engine states, from ``z0`` (1, 6;
    None: the level polar's guess, `envelope.polar_guess` at `polar_density`, whose Jacobian
    there then makes the first step: `polar_jacobians`; without a polar, the in-house
    airframe's `equations.initial_guess` at JSBSim's density); verified like JSBSim's own trim.
    The trim's first evaluation is its canonical start (`carried.started_values`), the
    others carried from it: nothing of what the FDM did before enters."""
    fz = solver._frozen
    vg = sa.v_ground_ned_mps[0].tolist()
    J0 = None
    if z0 is not None:
        z0 = np.asarray(z0, dtype=float).reshape(1, 6)
    elif polar is None:
        solver._start(spec, sa.v_ground_ned_mps[0], phi_rad=0.0, theta_rad=spec.gamma_rad,
                      psi_rad=spec.track_rad)
        z0 = eq.initial_guess(solver._guess_airframe, sa, np.array([fz.get(P.rho)]))
    else:
        rho = polar_density(solver, polar, spec.altitude_m)
        z0 = envelope.polar_guess(polar, spec, sa, rho)
        J0 = _polar_jacobian(solver, polar, spec, rho, vg, z0)
    solver._counts["trims"] += 1

    def make_values(z):
        check_time(t0, limit)
        return solver._state_values(spec, vg, z)

    try:
        ev = Evaluations(fz, make_values, solver._counts, spec.wind_ned_mps, start_params=spec.params)
        nr = newton(ev, z0, lo[0], hi[0], J0=J0)
    except TimeLimit:
        return solver._fail(spec, "jsbsim-root", f"time limit {limit:g} s reached", t0)
    z = nr.z[0]
    reason = eq.unconverged_reason(nr, lo[0], hi[0], eq.UNKNOWNS[spec.lateral])
    # the end point from a reset (nothing of the path), the engines in steady state from
    # there; `_verify` settles and checks it
    head, uvw, surfaces, throttle = solver._state_values(spec, vg, z)
    fz.start_values(head, uvw, _NO_RATES, surfaces, throttle, spec.wind_ned_mps, spec.params, canonical=False)
    with suspended(fz.fdm):
        steady = jeng.steady_state(fz.fdm, fz.engines, presolve=True)
    solver._counts["evaluations"] += 1
    if reason is None and not steady:
        reason = "engines not in steady state at the trim (the RPM solve did not converge)"
    return solver._verify(spec, "jsbsim-root", t0, reason, iterations=int(nr.iterations[0]))
