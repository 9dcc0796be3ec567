"""Trims of the in-house model (the paper's Eqs. 1-24), three ways:

- ``"slsqp"``: the paper's way (Eqs. 25-27): minimise C = Q'HQ with SLSQP under the bounds
  of Eq. 27. Departures from the printed equations, and why:
  * Q holds the six body accelerations (errata 2 adds pdot, qdot, rdot). p, q, r, V, gamma
    and the ground track are not penalised but held exactly by the parametrisation
    (`equations`): p = q = r = 0, and the ground velocity is fixed by (V, gamma, track,
    wind). alpha-dot and beta-dot vanish with the accelerations, so they add nothing.
  * The phi term of Q is dropped in sideslip mode (errata 3: bank must be free there);
    in crab mode phi = 0 is imposed and the heading is free instead.
  * H is diagonal with 1/g0^2 on the translational terms (dimensionless cost) rather than
    the identity: it changes nothing at a true trim (C = 0), only the conditioning.
  * u > 0 of Eq. 27 is an inequality constraint on the earth-relative body velocity.
- ``"root"``: the same equations as a square root-finding problem, one spec at a time
  (bounded Newton, `equations.bounded_newton`).
- ``"batched"``: the same Newton on thousands of specs at once, vectorised Jacobians.
"""

from __future__ import annotations

import itertools
import time
from typing import Sequence

import numpy as np
from scipy.optimize import minimize

from .. import atmosphere
from ..airframe import Airframe, load_airframe
from ..dynamics import body_accelerations_components
from ..randomise.parameters import airframe_with
from ..frames import airdata, air_relative_body, ned_to_body_components, wrap_angle
from . import equations as eq
from .spec import TrimResult, TrimSpec

_SCALE = eq.RESIDUAL_SCALE.tolist()
TOL = 1e-11           # scaled residual: 1e-10 m/s^2, 1e-11 rad/s^2
SLSQP_TOL = 1e-9      # what SLSQP reliably reaches on the scaled residual


class InhouseSolver:
    backend = "inhouse"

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
            return np.array([self._residual_row(sa, zr, int(i)) for zr, i in zip(z.tolist(), idx)])
        crab = sa.crab[idx]
        theta = z[:, 0]
        phi = np.where(crab, 0.0, z[:, 1])
        psi = np.where(crab, z[:, 1], sa.track_rad[idx])
        vg = sa.v_ground_ned_mps[idx]
        u, v, w = ned_to_body_components(vg[:, 0], vg[:, 1], vg[:, 2], phi, theta, psi)
        wind = sa.wind_ned_mps[idx]
        acc = body_accelerations_components(
            self.airframe, u_b_mps=u, v_b_mps=v, w_b_mps=w, p_radps=0.0, q_radps=0.0, r_radps=0.0,
            phi_rad=phi, theta_rad=theta, psi_rad=psi, altitude_m=sa.altitude_m[idx],
            elevator_rad=z[:, 2], aileron_rad=z[:, 3], rudder_rad=z[:, 4], throttle=z[:, 5],
            wind_n_mps=wind[:, 0], wind_e_mps=wind[:, 1], wind_d_mps=wind[:, 2],
            rho_kgpm3=sa.rho_kgpm3[idx])
        out = np.empty((len(idx), 6))
        for k in range(6):
            out[:, k] = acc[k] / eq.RESIDUAL_SCALE[k]
        return out

    def _residual_row(self, sa: eq.SpecArrays, z: list, i: int) -> list:
        if sa.crab[i]:
            phi, theta, psi = 0.0, z[0], z[1]
        else:
            phi, theta, psi = z[1], z[0], float(sa.track_rad[i])
        gn, ge, gd = sa.v_ground_ned_mps[i].tolist()
        u, v, w = ned_to_body_components(gn, ge, gd, phi, theta, psi)
        wn, we, wd = sa.wind_ned_mps[i].tolist()
        acc = body_accelerations_components(
            self.airframe, u_b_mps=u, v_b_mps=v, w_b_mps=w, p_radps=0.0, q_radps=0.0, r_radps=0.0,
            phi_rad=phi, theta_rad=theta, psi_rad=psi, altitude_m=float(sa.altitude_m[i]),
            elevator_rad=z[2], aileron_rad=z[3], rudder_rad=z[4], throttle=z[5],
            wind_n_mps=wn, wind_e_mps=we, wind_d_mps=wd, rho_kgpm3=float(sa.rho_kgpm3[i]))
        return [float(a) / s for a, s in zip(acc[:6], _SCALE)]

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
        if self.method == "batched":
            return self._solve_batch(specs)
        out = []
        for s in specs:
            out.extend(self._solve_batch([s]) if self.method == "root" else [self._solve_slsqp(s)])
        return out

    def _solve_batch(self, specs) -> list[TrimResult]:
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
            nr = eq.bounded_newton(lambda zz, ii: self._residual(sub, zz, ii), z0[idx], lo[idx], hi[idx], tol=TOL,
                                   broyden=len(idx) <= 8)
            z[idx], res[idx], conv[idx], iters[idx] = nr.z, nr.residual, nr.converged, nr.iterations
        dt = (time.perf_counter() - t0) / len(specs)
        return self._results(specs, sa, z, res, conv, iters, dt, lo, hi, [None] * len(specs))

    def _solve_slsqp(self, spec: TrimSpec) -> TrimResult:
        t0 = time.perf_counter()
        sa = eq.SpecArrays.from_specs([spec], atmosphere.density_kgpm3)
        lo, hi = eq.bounds(self.airframe.limits, sa)
        if not np.isfinite(sa.ground_speed_mps[0]):
            return self._results([spec], sa, np.full((1, 6), np.nan), np.full((1, 6), np.nan),
                                 np.zeros(1, bool), np.zeros(1, int), time.perf_counter() - t0, lo, hi, [None])[0]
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

        sol = minimize(cost_and_grad, z0, jac=True, method="SLSQP",
                       bounds=list(zip(lo[0], hi[0])),
                       constraints=[{"type": "ineq", "fun": u_positive}],
                       options={"ftol": 1e-24, "maxiter": 500})
        r = Q(sol.x)
        conv = bool(np.max(np.abs(r)) < SLSQP_TOL)
        return self._results([spec], sa, sol.x[None], r[None], np.array([conv]), np.array([sol.nit]),
                             time.perf_counter() - t0, lo, hi, [sol])[0]

    def _results(self, specs, sa, z, res, conv, iters, dt, lo, hi, solver_results) -> list[TrimResult]:
        """TrimResults for a batch, the derived quantities computed vectorised."""
        method = f"inhouse-{self.method}"
        phi, theta, psi = eq.attitude(z, sa)
        v_b = eq.body_velocity(z, sa)
        _, alpha, beta = airdata(air_relative_body(v_b, sa.wind_ned_mps, phi, theta, psi))
        lim = self.airframe.limits
        cmd = z[:, 2:5] / np.array([lim.elevator_max_rad, lim.aileron_max_rad, lim.rudder_max_rad])
        resid = np.asarray(res) * eq.RESIDUAL_SCALE
        out = []
        for i, spec in enumerate(specs):
            if not np.isfinite(sa.ground_speed_mps[i]):
                out.append(TrimResult(spec=spec, method=method, converged=False, iterations=0, solve_time_s=dt,
                                      fail_reason="wind stronger than airspeed along the flight path"))
                continue
            ok, reason = bool(conv[i]), None
            if not ok:
                reason = eq.saturation_reason(z[i], lo[i], hi[i], eq.UNKNOWNS[spec.lateral]) or \
                    f"no trim found (scaled residual {np.max(np.abs(res[i])):.2e})"
            elif v_b[i, 0] <= 0.0:
                ok, reason = False, "u_b <= 0 (Eq. 27)"
            zi = z[i].tolist()
            out.append(TrimResult(
                spec=spec, method=method, converged=ok, fail_reason=reason,
                elevator_rad=zi[2], aileron_rad=zi[3], rudder_rad=zi[4], throttle=zi[5],
                elevator_cmd=float(cmd[i, 0]), aileron_cmd=float(cmd[i, 1]), rudder_cmd=float(cmd[i, 2]),
                alpha_rad=float(alpha[i]), beta_rad=float(beta[i]), theta_rad=float(theta[i]),
                phi_rad=float(phi[i]), psi_rad=float(wrap_angle(psi[i])),
                u_b_mps=float(v_b[i, 0]), v_b_mps=float(v_b[i, 1]), w_b_mps=float(v_b[i, 2]),
                ground_speed_mps=float(sa.ground_speed_mps[i]), residuals=tuple(resid[i].tolist()),
                iterations=int(iters[i]), solve_time_s=dt, solver_result=solver_results[i]))
        return out

