"""Trims of the in-house model (the paper's Eqs. 1-24), three ways:

- ``"slsqp"``: the paper's way (Eqs. 25-27): minimise C = Q'HQ with SLSQP under the bounds
  of Eq. 27. Departures from the printed equations, and why:
  * Q holds the six body accelerations (docs/paper-departures.md §2 adds pdot, qdot, rdot). p, q, r, V, gamma
    and the ground track are not penalised but held exactly by the parametrisation
    (`equations`): p = q = r = 0, and the ground velocity is fixed by (V, gamma, track,
    wind). alpha-dot and beta-dot vanish with the accelerations, so they add nothing.
  * The phi term of Q is dropped in sideslip mode (docs/paper-departures.md §3: bank must be free there);
    in crab mode phi = 0 is imposed and the heading is free instead.
  * H is diagonal with 1/g0^2 on the translational terms (dimensionless cost) rather than
    the identity: it changes nothing at a true trim (C = 0), only the conditioning.
  * u > 0 of Eq. 27 is an inequality constraint on the earth-relative body velocity.
- ``"root"``: the same equations as a square root-finding problem, one spec at a time
  (bounded Newton, `equations.bounded_newton`).
- ``"batched"``: the same Newton on thousands of specs at once, vectorised Jacobians.

Turn specs (lateral 'coordinated') are solved as one batch by `turning.solve_rows` whatever
the method (a forward-difference Jacobian), a few one by one on floats (`one_turn`, the same
bits); the straight specs of a batch as above.
"""

from __future__ import annotations

import itertools
import math
import time
from typing import TYPE_CHECKING, Sequence

import numpy as np

from ..model import atmosphere
from ..model.airframe import Airframe, load_airframe
from ..model.dynamics import AttitudeTrig, BodyState, Controls, body_accelerations_components, gravity_mps2
from ..model.frames import (
    air_relative_body,
    airdata,
    dcm_apply,
    dcm_elements_trig,
    ned_to_body_components,
    wrap_angle,
)
from ..model.scalar import TWIN
from ..randomise.parameters import airframe_with
from . import equations as eq
from . import jacobian as jac
from . import one_turn
from .spec import STATE_FIELDS, TrimResult, TrimSpec, TrimTable

if TYPE_CHECKING:
    from .one_spec import SpecRow

_SCALE = eq.RESIDUAL_SCALE.tolist()
TOL = 1e-11           # scaled residual: 1e-10 m/s^2, 1e-11 rad/s^2
SLSQP_TOL = 1e-9      # what SLSQP reliably reaches on the scaled residual


class InhouseSolver:
    backend = "inhouse"
    supports_turns = True

    def __init__(self, *, aircraft: str = "maraal", fidelity: str = "paper", method: str = "root") -> None:
        if fidelity != "paper":
            raise ValueError("fidelity: the in-house model is the paper-equivalent physics of Eqs. 1-24; "
                             "use fidelity='paper' (JSBSim's full level is backend='jsbsim')")
        if method not in ("root", "slsqp", "batched"):
            raise ValueError(f"method: in-house methods are 'root', 'slsqp', 'batched', got {method!r}")
        self.aircraft = aircraft
        self.fidelity = fidelity
        self.method = method
        self.airframe: Airframe = load_airframe(aircraft, fidelity="paper")

    # -- residual ---------------------------------------------------------------------
    def _residual(self, sa: eq.SpecArrays, z: np.ndarray, idx: np.ndarray) -> np.ndarray:
        """Scaled body accelerations (n, 6) at unknowns z for specs ``idx`` of ``sa``.
        A few rows are evaluated one by one on Python floats (numpy's per-call overhead on
        tiny arrays costs 8x the arithmetic); many rows vectorised. Same equations."""
        if len(idx) <= 8:
            return np.array([self._residual_row(sa, zr, int(i))
                             for zr, i in zip(z.tolist(), idx, strict=True)])
        return residual_batch(self.airframe, sa, z, idx)

    def _residual_row(self, sa: eq.SpecArrays, z: list, i: int) -> list:
        return residual_row(self.airframe, sa, z, i)

    # -- API --------------------------------------------------------------------------
    def solve(self, spec: TrimSpec) -> TrimResult:
        return self.solve_many([spec])[0]

    def solve_many(self, specs: Sequence[TrimSpec]) -> list[TrimResult]:
        specs = list(specs)
        if not specs:
            return []
        if any(s.params for s in specs):   # runs of specs of one airframe (`TrimSpec.params`)
            nominal, out = self.airframe, []
            try:
                for params, run in itertools.groupby(specs, key=lambda s: s.params):
                    self.airframe = airframe_with(nominal, params)
                    out.extend(self._solve_same_airframe(list(run)))
            finally:
                self.airframe = nominal
            return out
        return self._solve_same_airframe(specs)

    def _solve_same_airframe(self, specs: list[TrimSpec]) -> list[TrimResult]:
        if any(s.turning for s in specs):   # turns (`turning`): one batch, whatever the method
            rest = [s for s in specs if not s.turning]
            straight = iter(self._solve_same_airframe(rest) if rest else [])
            turns = iter(one_turn.solve_inhouse_many(self.airframe, [s for s in specs if s.turning],
                                                     f"inhouse-{self.method}", time.perf_counter))
            return [next(turns) if s.turning else next(straight) for s in specs]
        if self.method == "batched":
            return self._solve_batch(specs)
        out = []
        for s in specs:
            out.append(self._solve_one(s) if self.method == "root" else self._solve_slsqp(s))
        return out

    def solve_table(self, specs: Sequence[TrimSpec]) -> TrimTable:
        """The trims of ``specs`` as a `TrimTable` (columns; `solve_many`'s TrimResults are
        its rows, the same numbers bit for bit). Method 'batched' on straight specs of one
        airframe builds the columns directly; otherwise the table of `solve_many`."""
        specs = list(specs)
        if self.method == "batched" and specs and not any(s.params or s.turning for s in specs):
            return self._table_batch(specs)
        return TrimTable.from_results(self.solve_many(specs), method=f"inhouse-{self.method}")

    def _solve_batch(self, specs) -> list[TrimResult]:
        return self._table_batch(specs).results()

    def _table_batch(self, specs) -> TrimTable:
        """`bounded_newton` on the batch, vectorised residual and analytic Jacobian."""
        t0 = time.perf_counter()
        sa = eq.SpecArrays.from_specs(specs, atmosphere.density_kgpm3)
        lo, hi = eq.bounds(self.airframe.limits, sa)
        ok = np.isfinite(sa.ground_speed_mps)
        z0 = eq.initial_guess(self.airframe, sa, sa.rho_kgpm3)
        z = z0.copy()
        res = np.full((len(specs), 6), np.nan)
        conv = np.zeros(len(specs), dtype=bool)
        iters = np.zeros(len(specs), dtype=int)
        idx = np.nonzero(ok)[0]
        if idx.size:
            sub = sa.take(idx)
            trig = (np.cos(sub.track_rad), np.sin(sub.track_rad))
            nr = eq.bounded_newton(lambda zz, ii: residual_batch(self.airframe, sub, zz, ii, trig),
                                   z0[idx], lo[idx], hi[idx], tol=TOL,
                                   jac=lambda zz, ii: jac.jacobian_batch(self.airframe, sub, zz, ii))
            z[idx], res[idx], conv[idx], iters[idx] = nr.z, nr.residual, nr.converged, nr.iterations
        dt = (time.perf_counter() - t0) / len(specs)
        return self._table(specs, sa, z, res, conv, iters, dt, lo, hi)

    def _one_spec(self, spec: TrimSpec, t0: float):
        """(spec arrays, bounds, None) of one spec, or (.., .., the failed result) when its
        ground speed is not finite (no trim to look for)."""
        sa = eq.SpecArrays.from_specs([spec], atmosphere.density_kgpm3)
        lo, hi = eq.bounds(self.airframe.limits, sa)
        if np.isfinite(sa.ground_speed_mps[0]):
            return sa, lo, hi, None
        return sa, lo, hi, self._results([spec], sa, np.full((1, 6), np.nan), np.full((1, 6), np.nan),
                                         np.zeros(1, bool), np.zeros(1, int), time.perf_counter() - t0,
                                         lo, hi, [None])[0]

    def _solve_one(self, spec: TrimSpec) -> TrimResult:
        """One spec: `equations.newton_one` on Python floats with the analytic Jacobian."""
        t0 = time.perf_counter()
        sa, lo, hi, failed = self._one_spec(spec, t0)
        if failed is not None:
            return failed
        nr = solve_row(self.airframe, sa, 0, lo[0], hi[0])
        return self._results([spec], sa, nr.z, nr.residual, nr.converged, nr.iterations,
                             time.perf_counter() - t0, lo, hi, [None])[0]

    def _solve_slsqp(self, spec: TrimSpec) -> TrimResult:
        t0 = time.perf_counter()
        sa, lo, hi, failed = self._one_spec(spec, t0)
        if failed is not None:
            return failed
        z0 = eq.initial_guess(self.airframe, sa, sa.rho_kgpm3)[0]
        idx0 = np.zeros(1, dtype=int)
        step = 1e-7

        def Q(z):
            return self._residual(sa, z[None], idx0)[0]

        def cost_and_grad(z):
            zz = np.vstack([z, z + np.eye(6) * step])
            r = self._residual(sa, zz, np.zeros(7, dtype=int))
            c = r[0] @ r[0]
            J = (r[1:] - r[0]) / step              # J[j, i] = dQ_i/dz_j
            return c, 2.0 * J @ r[0]

        def u_positive(z):
            return eq.body_velocity(z[None], sa)[0, 0]

        from scipy.optimize import minimize  # the paper's SLSQP only: not paid by every build

        sol = minimize(cost_and_grad, z0, jac=True, method="SLSQP",
                       bounds=list(zip(lo[0], hi[0], strict=True)),
                       constraints=[{"type": "ineq", "fun": u_positive}],
                       options={"ftol": 1e-24, "maxiter": 500})
        r = Q(sol.x)
        conv = bool(np.max(np.abs(r)) < SLSQP_TOL)
        return self._results([spec], sa, sol.x[None], r[None], np.array([conv]), np.array([sol.nit]),
                             time.perf_counter() - t0, lo, hi, [sol])[0]

    def _results(self, specs, sa, z, res, conv, iters, dt, lo, hi, solver_results) -> list[TrimResult]:
        """TrimResults for a batch: `_table`'s rows, each with its ``solver_results`` entry."""
        out = self._table(specs, sa, z, res, conv, iters, dt, lo, hi).results()
        for r, sr in zip(out, solver_results, strict=True):
            r.solver_result = sr
        return out

    def _table(self, specs, sa, z, res, conv, iters, dt, lo, hi) -> TrimTable:
        """The TrimTable of a batch, every column computed for the batch at once. A spec whose
        ground speed is not finite has no trim (NaN state, 0 iterations); a converged one with
        u_b <= 0 fails Eq. 27; another failed one names the bound it is held against."""
        n = len(specs)
        phi, theta, psi = eq.attitude(z, sa)
        v_b = eq.body_velocity(z, sa)
        _, alpha, beta = airdata(air_relative_body(v_b, sa.wind_ned_mps, phi, theta, psi))
        lim = self.airframe.limits
        cmd = z[:, 2:5] / np.array([lim.elevator_max_rad, lim.aileron_max_rad, lim.rudder_max_rad])
        zero = np.zeros(n)
        values = dict(zip(STATE_FIELDS, (
            z[:, 2], z[:, 3], z[:, 4], z[:, 5], cmd[:, 0], cmd[:, 1], cmd[:, 2], alpha, beta, theta, phi,
            np.asarray(wrap_angle(psi), dtype=float), v_b[:, 0], v_b[:, 1], v_b[:, 2], sa.ground_speed_mps,
            zero, zero, zero), strict=True))
        residuals = np.asarray(res) * eq.RESIDUAL_SCALE
        iterations = np.array(iters, dtype=int)
        ok = np.array(conv, dtype=bool)
        no_trim = ~np.isfinite(sa.ground_speed_mps)
        backwards = ok & (v_b[:, 0] <= 0.0)      # u_b <= 0, Eq. 27
        reasons: list[str | None] = [None] * n
        failed = np.nonzero(~ok & ~no_trim)[0]
        held = eq.saturation_reasons(z[failed], lo[failed], hi[failed],
                                     [eq.UNKNOWNS[specs[i].lateral] for i in failed.tolist()])
        rmax = np.max(np.abs(res[failed]), axis=1).tolist()
        for i, reason, r in zip(failed.tolist(), held, rmax, strict=True):
            reasons[i] = reason or f"no trim found (scaled residual {r:.2e})"
        for i in np.nonzero(backwards & ~no_trim)[0].tolist():
            reasons[i] = "u_b <= 0 (Eq. 27)"
        for i in np.nonzero(no_trim)[0].tolist():
            reasons[i] = "wind stronger than airspeed along the flight path"
        ok &= ~backwards & ~no_trim
        if no_trim.any():    # no trim looked for: the TrimResult defaults
            for k, col in values.items():
                values[k] = np.where(no_trim, 0.0 if k in ("p_radps", "q_radps", "r_radps") else np.nan, col)
            residuals[no_trim] = np.nan
            iterations[no_trim] = 0
        return TrimTable(specs=tuple(specs), method=f"inhouse-{self.method}", converged=ok,
                         fail_reason=tuple(reasons), values=values, residuals=residuals,
                         iterations=iterations, solve_time_s=np.full(n, float(dt)))


def residual_batch(airframe: Airframe, sa: eq.SpecArrays, z: np.ndarray, idx: np.ndarray,
                   track_trig: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """Scaled body accelerations (n, 6) at unknowns z (n, 6) of specs ``idx`` of ``sa``, vectorised
    whatever the number of rows (every operation elementwise: a row's value is the same in any
    batch; the transcendental functions of ``math`` and numpy may differ in the last bit, so the
    batched methods never switch to Python floats). One rotation C_bn for the ground velocity,
    the wind and gravity (`dynamics.AttitudeTrig`); ``track_trig``: (cos, sin) of
    ``sa.track_rad``, the sideslip heading's, computed once for the batch. The same numbers as
    rotating each (cos 0 = 1 and sin 0 = 0 exactly for a crab's phi)."""
    crab = sa.crab[idx]
    theta, second = z[:, 0], z[:, 1]
    phi = np.where(crab, 0.0, second)
    psi = np.where(crab, second, sa.track_rad[idx])
    c2, s2 = np.cos(second), np.sin(second)
    if track_trig is None:
        track_trig = (np.cos(sa.track_rad), np.sin(sa.track_rad))
    cf, sf, ct, st = np.where(crab, 1.0, c2), np.where(crab, 0.0, s2), np.cos(theta), np.sin(theta)
    c = dcm_elements_trig(cf, sf, ct, st, np.where(crab, c2, track_trig[0][idx]),
                          np.where(crab, s2, track_trig[1][idx]))
    vg = sa.v_ground_ned_mps[idx]
    u, v, w = dcm_apply(c, vg[:, 0], vg[:, 1], vg[:, 2])
    wind = sa.wind_ned_mps[idx]
    acc = body_accelerations_components(
        airframe, BodyState(u, v, w, 0.0, 0.0, 0.0, phi, theta, psi, sa.altitude_m[idx]),
        Controls(z[:, 2], z[:, 3], z[:, 4], z[:, 5]), (wind[:, 0], wind[:, 1], wind[:, 2]),
        rho_kgpm3=sa.rho_kgpm3[idx], trig=AttitudeTrig(cf, sf, ct, st, c))
    out = np.empty((len(idx), 6))
    for k in range(6):
        out[:, k] = acc[k] / eq.RESIDUAL_SCALE[k]
    return out


def residual_one(airframe: Airframe, row: SpecRow, z: list) -> list:
    """`residual_batch` of one spec on Python floats, the same bits (its twin, for
    `one_spec`): the same operations in the same order on the same values (the track's cos
    and sin, g as the batch computes them, `one_spec.SpecRow`), with `scalar.TWIN`'s
    functions, numpy's on arrays to the bit (`residual_row` uses ``math.atan2``: not the
    batch's bits). Raises on what numpy would let become inf or NaN (a division by 0, math's
    domain errors): the caller then takes the batched path."""
    crab = row.crab
    theta, second = z[0], z[1]
    phi, psi = (0.0, second) if crab else (second, row.track_rad)
    c2, s2 = math.cos(second), math.sin(second)
    cf, sf = (1.0, 0.0) if crab else (c2, s2)
    ct, st = math.cos(theta), math.sin(theta)
    c = dcm_elements_trig(cf, sf, ct, st, c2 if crab else row.cos_track, s2 if crab else row.sin_track)
    gn, ge, gd = row.v_ground_ned
    u, v, w = dcm_apply(c, gn, ge, gd)
    acc = body_accelerations_components(
        airframe, BodyState(u, v, w, 0.0, 0.0, 0.0, phi, theta, psi, row.altitude_m),
        Controls(z[2], z[3], z[4], z[5]), row.wind_ned, rho_kgpm3=row.rho_kgpm3,
        trig=AttitudeTrig(cf, sf, ct, st, c), fns=TWIN, g_mps2=row.g_mps2)
    return [acc[k] / _SCALE[k] for k in range(6)]


def residual_row(airframe: Airframe, sa: eq.SpecArrays, z: list, i: int) -> list:
    """Scaled body accelerations (6) at unknowns z (Python floats) of spec ``i`` of ``sa``."""
    if sa.crab[i]:
        phi, theta, psi = 0.0, z[0], z[1]
    else:
        phi, theta, psi = z[1], z[0], float(sa.track_rad[i])
    gn, ge, gd = sa.v_ground_ned_mps[i].tolist()
    u, v, w = ned_to_body_components(gn, ge, gd, phi, theta, psi)
    wn, we, wd = sa.wind_ned_mps[i].tolist()
    acc = body_accelerations_components(
        airframe, BodyState(u, v, w, 0.0, 0.0, 0.0, phi, theta, psi, float(sa.altitude_m[i])),
        Controls(z[2], z[3], z[4], z[5]), (wn, we, wd), rho_kgpm3=float(sa.rho_kgpm3[i]))
    return [float(a) / s for a, s in zip(acc[:6], _SCALE, strict=True)]


def solve_row(airframe: Airframe, sa: eq.SpecArrays, i: int, lo, hi, z0=None, *,
              tol: float = TOL) -> eq.NewtonResult:
    """The in-house trim of spec ``i`` of ``sa`` (density ``sa.rho_kgpm3``): `equations.newton_one`
    on Python floats with the analytic Jacobian (`jacobian.jacobian_row`), from ``z0`` (None:
    `equations.initial_guess`)."""
    if z0 is None:
        z0 = eq.initial_guess(airframe, sa.take(np.array([i])), sa.rho_kgpm3[i:i + 1])[0]
    crab, vg, wind = bool(sa.crab[i]), sa.v_ground_ned_mps[i].tolist(), sa.wind_ned_mps[i].tolist()
    h, rho, track = float(sa.altitude_m[i]), float(sa.rho_kgpm3[i]), float(sa.track_rad[i])
    g = float(gravity_mps2(airframe, h))

    def J(z):
        return jac.jacobian_row(airframe, crab=crab, z=z, v_ground_ned=vg, wind_ned=wind, altitude_m=h,
                                rho_kgpm3=rho, track_rad=track, gravity_mps2_=g)

    return eq.newton_one(lambda z: residual_row(airframe, sa, z, i), J, z0, lo, hi, tol=tol, reuse_below=1e-4)
