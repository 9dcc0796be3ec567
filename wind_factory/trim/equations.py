"""The trim as a square system shared by every root-finding method (in-house and on
JSBSim): unknowns, bounds, initial guess, and a bounded, vectorised Newton solver.

Unknowns z (6), per lateral mode:
  sideslip: (theta, phi,  elevator, aileron, rudder, throttle), heading = track = psi
  crab:     (theta, psi,  elevator, aileron, rudder, throttle), phi = 0
The ground velocity G is fixed by (V, gamma, track, wind) (`frames.ground_velocity_ned`),
so airspeed, ground flight-path angle and ground track hold exactly by construction;
p = q = r = 0. The six equations are the body accelerations, scaled to be dimensionless
(udot, vdot, wdot by g0; pdot, qdot, rdot by 1 rad/s^2). At a root alpha-dot and
beta-dot are zero, so the residual uses alpha-dot = beta-dot = 0 (same root, no inner
iteration).
"""

from __future__ import annotations

import itertools
import math
import operator
from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.linalg import lapack

from ..model.airframe import Airframe, ControlLimits
from ..model.atmosphere import G0_MPS2
from ..model.frames import ground_velocity_ned, ned_to_body, ned_to_body_components, wrap_angle
from ..model.propulsion import throttle_for_thrust

UNKNOWNS = {
    "sideslip": ("theta", "phi", "elevator", "aileron", "rudder", "throttle"),
    "crab": ("theta", "psi", "elevator", "aileron", "rudder", "throttle"),
}
RESIDUAL_SCALE = np.array([G0_MPS2, G0_MPS2, G0_MPS2, 1.0, 1.0, 1.0])
ANGLE_BOUND = 1.4  # |theta|, |phi| and |psi - track| bounds [rad] (80 deg)


@dataclass(frozen=True)
class SpecArrays:
    """A batch of N specs as arrays, SI, unit and frame in the names (as `TrimSpec`)."""
    airspeed_mps: np.ndarray      # (N,) true airspeed
    altitude_m: np.ndarray        # (N,)
    gamma_rad: np.ndarray         # (N,) ground-referenced flight-path angle
    track_rad: np.ndarray         # (N,) ground track
    wind_ned_mps: np.ndarray      # (N, 3)
    crab: np.ndarray              # (N,) bool: lateral mode 'crab'
    v_ground_ned_mps: np.ndarray  # (N, 3) ground velocity, NaN where the wind makes it impossible
    ground_speed_mps: np.ndarray  # (N,)
    rho_kgpm3: np.ndarray | None = None  # (N,) air density at altitude, when a model supplies it

    @classmethod
    def from_specs(cls, specs, density_kgpm3=None) -> "SpecArrays":
        """``density_kgpm3``: a function of altitude [m] giving density [kg/m^3], or None."""
        n = len(specs)

        def column(name):
            return np.fromiter(map(operator.attrgetter(name), specs), dtype=float, count=n)

        v, h, gamma, track = (column(k) for k in ("airspeed_mps", "altitude_m", "gamma_rad", "track_rad"))
        wind = np.fromiter(itertools.chain.from_iterable(s.wind_ned_mps for s in specs), dtype=float,
                           count=3 * n).reshape(n, 3)
        crab = np.fromiter((s.lateral == "crab" for s in specs), dtype=bool, count=n)
        vg, gs = ground_velocity_ned(v, gamma, track, wind)
        rho = None if density_kgpm3 is None else np.asarray(density_kgpm3(h), float)
        return cls(v, h, gamma, track, wind, crab, vg, gs, rho)

    def take(self, idx: np.ndarray) -> "SpecArrays":
        """The specs at `idx`."""
        return SpecArrays(self.airspeed_mps[idx], self.altitude_m[idx], self.gamma_rad[idx],
                          self.track_rad[idx], self.wind_ned_mps[idx], self.crab[idx],
                          self.v_ground_ned_mps[idx], self.ground_speed_mps[idx],
                          None if self.rho_kgpm3 is None else self.rho_kgpm3[idx])


def bounds(lim: ControlLimits, sa: SpecArrays) -> tuple[np.ndarray, np.ndarray]:
    """Box bounds (N, 6): Eq. 27 for the controls, +-80 deg for the angles."""
    n = sa.airspeed_mps.shape[0]
    lo = np.tile([-ANGLE_BOUND, -ANGLE_BOUND, -lim.elevator_max_rad, -lim.aileron_max_rad,
                  -lim.rudder_max_rad, 0.0], (n, 1))
    hi = np.tile([ANGLE_BOUND, ANGLE_BOUND, lim.elevator_max_rad, lim.aileron_max_rad,
                  lim.rudder_max_rad, 1.0], (n, 1))
    lo[sa.crab, 1] = sa.track_rad[sa.crab] - ANGLE_BOUND
    hi[sa.crab, 1] = sa.track_rad[sa.crab] + ANGLE_BOUND
    return lo, hi


def attitude(z: np.ndarray, sa: SpecArrays):
    """(phi, theta, psi) from the unknowns."""
    theta = z[..., 0]
    phi = np.where(sa.crab, 0.0, z[..., 1])
    psi = np.where(sa.crab, z[..., 1], sa.track_rad)
    return phi, theta, psi


def body_velocity(z: np.ndarray, sa: SpecArrays) -> np.ndarray:
    """Earth-relative velocity in body axes [m/s] for the unknowns z."""
    phi, theta, psi = attitude(z, sa)
    return ned_to_body(sa.v_ground_ned_mps, phi, theta, psi)


def initial_guess(airframe: Airframe, sa: SpecArrays, rho_kgpm3: np.ndarray) -> np.ndarray:
    """Level-flight estimate: alpha from the lift needed, elevator from Cm = 0, throttle
    from drag plus the climb component of weight; the crab heading into the wind."""
    a, g, m = airframe.aero, airframe.geometry, airframe.mass.m_kg
    qS = 0.5 * rho_kgpm3 * sa.airspeed_mps ** 2 * g.S_m2
    W = m * G0_MPS2
    CLreq = W * np.cos(sa.gamma_rad) / qS
    # CL = CL0 + CLa al + CLde de, Cm0 + Cma al + Cmde de = 0
    det = a.CLalpha * a.Cmde - a.CLde * a.Cmalpha
    al = ((CLreq - a.CL0) * a.Cmde + a.CLde * a.Cm0) / det
    de = (-a.Cm0 - a.Cmalpha * al) / a.Cmde
    D = qS * (a.CD0 + airframe.k_induced * CLreq ** 2)
    thr = np.clip(throttle_for_thrust(airframe, D + W * np.sin(sa.gamma_rad), sa.airspeed_mps, rho_kgpm3),
                  0.02, 0.98)
    # air-relative flight-path angle for theta
    air = sa.v_ground_ned_mps - sa.wind_ned_mps
    gamma_air = np.arctan2(-air[:, 2], np.hypot(air[:, 0], air[:, 1]))
    theta = gamma_air + al
    heading = sa.track_rad + wrap_angle(np.arctan2(air[:, 1], air[:, 0]) - sa.track_rad)
    second = np.where(sa.crab, heading, 0.0)
    # lateral: the sideslip the wind gives at that attitude (sideslip mode: nose on the
    # track; crab: ~0), aileron and rudder from Cl = Cn = 0, the bank that holds the side
    # force (sideslip mode; crab holds phi = 0)
    psi = np.where(sa.crab, heading, sa.track_rad)
    _, va, _ = ned_to_body_components(air[:, 0], air[:, 1], air[:, 2], 0.0, theta, psi)
    beta = np.arcsin(np.clip(va / sa.airspeed_mps, -1.0, 1.0))
    det_lat = a.Clda * a.Cndr - a.Cldr * a.Cnda
    cl, cn = a.Cl0 + a.Clbeta * beta, a.Cn0 + a.Cnbeta * beta
    da = (-cl * a.Cndr + cn * a.Cldr) / det_lat if det_lat != 0.0 else np.zeros_like(beta)
    dr = (-cn * a.Clda + cl * a.Cnda) / det_lat if det_lat != 0.0 else np.zeros_like(beta)
    CY = a.CY0 + a.CYbeta * beta + a.CYda * da + a.CYdr * dr
    phi = np.arcsin(np.clip(-qS * CY / (W * np.cos(theta)), -0.5, 0.5))
    second = np.where(sa.crab, second, phi)
    z = np.stack([theta, second, de, da, dr, thr], -1)
    return np.nan_to_num(z)


@dataclass
class NewtonResult:
    z: np.ndarray
    residual: np.ndarray      # scaled, (N, 6)
    converged: np.ndarray     # (N,)
    iterations: np.ndarray    # (N,)
    n_evaluations: int


def _row_norms(a: np.ndarray) -> np.ndarray:
    """``np.linalg.norm(a, axis=1)`` of (n, k) rows, summed column by column: the same squares
    added in the same order (bit for bit, checked on 200,000 rows), without the cost of a
    reduction along a 6-long axis (2-3x)."""
    s = a[:, 0] * a[:, 0]
    for j in range(1, a.shape[1]):
        s = s + a[:, j] * a[:, j]
    return np.sqrt(s)


def _row_max_abs(a: np.ndarray) -> np.ndarray:
    """``np.max(np.abs(a), axis=1)`` column by column (exact either way; NaN propagates)."""
    m = np.abs(a[:, 0])
    for j in range(1, a.shape[1]):
        m = np.maximum(m, np.abs(a[:, j]))
    return m


def _fd_jacobian(fun, z, res, rows, hi, fd_step):
    """Forward differences d f_i / d z_j (len(rows), k, k) of rows ``rows`` at z, every
    perturbation in one call (stepping inward at the upper bound); ``res``: f at z."""
    k = z.shape[1]
    zr = z[rows]
    h = np.where(zr + fd_step <= hi[rows], fd_step, -fd_step)
    zp = zr[:, None, :] + np.eye(k)[None] * h[:, None, :]
    fp = fun(zp.reshape(-1, k), np.repeat(rows, k)).reshape(-1, k, k)
    return np.swapaxes((fp - res[rows][:, None, :]) / h[:, :, None], 1, 2)


def _newton_steps(J, r):
    """-J^-1 r per row (least squares where J is singular), non-finite entries zeroed. Row by
    row where any J is singular, so that a row's step does not depend on its batch."""
    try:
        step = -np.linalg.solve(J, r[..., None])[..., 0]
    except np.linalg.LinAlgError:
        step = -np.stack([_solve_or_lstsq(Ji, ri) for Ji, ri in zip(J, r, strict=True)])
    return np.nan_to_num(step)


def _solve_or_lstsq(J, r):
    """J^-1 r of one system (LAPACK's gesv, as in a batch), least squares if J is singular."""
    try:
        return np.linalg.solve(J[None], r[None, :, None])[0, :, 0]
    except np.linalg.LinAlgError:
        return np.linalg.lstsq(J, r, rcond=None)[0]


def _damped(fun, za, step, r0, lo_a, hi_a, active):
    """The step, halved until the residual norm falls below ``r0`` (at most 6 halvings),
    clipped to the box: (znew, fnew, |fnew|, lam, evaluations)."""
    lam = np.ones(active.size)
    znew = np.clip(za + step, lo_a, hi_a)
    fnew = fun(znew, active)
    rnew = _row_norms(fnew)
    evals = active.size
    for _ in range(6):
        idx = np.nonzero(~(rnew < r0))[0]
        if idx.size == 0:
            break
        lam[idx] *= 0.5
        znew[idx] = np.clip(za[idx] + lam[idx, None] * step[idx], lo_a[idx], hi_a[idx])
        fnew[idx] = fun(znew[idx], active[idx])
        rnew[idx] = _row_norms(fnew[idx])   # only the rows just evaluated
        evals += idx.size
    return znew, fnew, rnew, lam, evals


def _broyden(J, za, znew, fa, fnew):
    """Broyden's rank-one update of the Jacobians J (n, k, k) for the steps za -> znew."""
    dz, df = znew - za, fnew - fa
    dzz = np.einsum("ni,ni->n", dz, dz)
    upd = dzz > 0
    corr = (df - np.einsum("nij,nj->ni", J, dz)) / np.where(upd, dzz, 1.0)[:, None]
    return J + np.where(upd[:, None, None], corr[:, :, None] * dz[:, None, :], 0.0)


def bounded_newton(fun: Callable[[np.ndarray, np.ndarray], np.ndarray], z0: np.ndarray,
                   lo: np.ndarray, hi: np.ndarray, *, tol: float = 1e-11, max_iter: int = 40,
                   fd_step: np.ndarray | None = None, broyden: bool = True,
                   jac: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None) -> NewtonResult:
    """Damped Newton on a batch of independent 6x6 systems with box bounds.

    ``fun(z, idx)`` returns the scaled residual (n, 6) for rows ``idx`` of the batch.
    The Jacobian is a forward finite difference, evaluated for all perturbations in one
    call (6 n rows), stepping inward at a bound. With ``broyden=True`` (for costly
    residuals) it is refreshed only after a poor step, Broyden's update in between; with
    False at every iteration (when the 6 n rows cost little more than n, as vectorised).
    Iterates are clipped to the box; a row that stalls against a bound stays unconverged.
    ``jac(z, idx)``: the Jacobian (n, 6, 6) of rows ``idx`` at z (an analytic one), at
    every iteration instead of differences. Only the rows not yet converged iterate (the
    batch is compacted every iteration).
    """
    z = np.clip(np.array(z0, dtype=float), lo, hi)
    n, k = z.shape
    if fd_step is None:
        fd_step = np.full(k, 1e-7)
    res = np.full((n, k), np.nan)
    conv = np.zeros(n, dtype=bool)
    iters = np.zeros(n, dtype=int)
    active = np.arange(n)
    stall_count = np.zeros(n, dtype=int)
    Jac = np.zeros((n, k, k))
    need_J = np.ones(n, dtype=bool)
    evals = 0
    f = fun(z, active)
    evals += len(active)
    res[:] = f
    for _ in range(max_iter):
        ra = res[active]
        rmax = _row_max_abs(ra)
        done = rmax < tol
        conv[active[done]] = True
        keep = ~done & np.isfinite(rmax)
        active, ra = active[keep], ra[keep]
        if active.size == 0:
            break
        za = z[active]
        # Jacobian: forward differences where needed (first pass, or after a poor step),
        # Broyden's rank-one update of the previous one elsewhere
        fresh = need_J[active]
        if jac is not None:
            J = jac(za, active)
        elif fresh.any():
            rows = active[fresh]
            Jac[rows] = _fd_jacobian(fun, z, res, rows, hi, fd_step)
            evals += rows.size * k
        if jac is None:
            J = Jac[active]
        step = _newton_steps(J, ra)
        r0 = _row_norms(ra)
        lo_a, hi_a = lo[active], hi[active]
        znew, fnew, r1, lam, n_evals = _damped(fun, za, step, r0, lo_a, hi_a, active)
        evals += n_evals
        # a row held against a bound whose residual no longer falls is stalled: stop it
        at_bound = np.any((znew <= lo_a) | (znew >= hi_a), axis=1)
        stalled = at_bound & (r1 > 0.9 * r0)
        if jac is None:
            Jac[active] = _broyden(J, za, znew, ra, fnew)
            need_J[active] = (r1 > 0.25 * r0) | (lam < 1.0) | (not broyden)
        z[active] = znew
        res[active] = fnew
        iters[active] += 1
        stalls = np.where(stalled, stall_count[active] + 1, 0)
        stall_count[active] = stalls
        active = active[stalls < 3]
    rmax = np.max(np.abs(res), axis=1)
    conv |= rmax < tol
    return NewtonResult(z=z, residual=res, converged=conv, iterations=iters, n_evaluations=evals)


def saturation_reason(z: np.ndarray, lo: np.ndarray, hi: np.ndarray, names, *, rtol=1e-9) -> str | None:
    """Name the bound a failed solution is held against, e.g. 'throttle saturated at 1.0'."""
    span = hi - lo
    for j, name in enumerate(names):
        if z[j] >= hi[j] - rtol * span[j]:
            return _bound_text(name, hi[j], True)
        if z[j] <= lo[j] + rtol * span[j]:
            return _bound_text(name, lo[j], False)
    return None


def unconverged_reason(nr: NewtonResult, lo, hi, names) -> str | None:
    """Why one spec's Newton (row 0 of ``nr``) did not converge: the bound its solution is
    held against (`saturation_reason`), else its scaled residual; None when it converged."""
    if nr.converged[0]:
        return None
    return saturation_reason(nr.z[0], np.asarray(lo), np.asarray(hi), names) or \
        f"no trim found (scaled residual {np.max(np.abs(nr.residual[0])):.2e})"


def saturation_reasons(z: np.ndarray, lo: np.ndarray, hi: np.ndarray, names, *,
                       rtol=1e-9) -> list[str | None]:
    """`saturation_reason` of every row of z (n, 6), ``names[i]`` row i's unknowns: the
    bounds compared for the batch at once (the same comparisons, the same first bound)."""
    span = hi - lo
    upper = z >= hi - rtol * span
    hit = upper | (z <= lo + rtol * span)
    out: list[str | None] = [None] * z.shape[0]
    rows = np.nonzero(hit.any(axis=1))[0]
    j = np.argmax(hit[rows], axis=1)
    up = upper[rows, j]
    bound = np.where(up, hi[rows, j], lo[rows, j])
    for i, jj, u, b in zip(rows.tolist(), j.tolist(), up.tolist(), bound.tolist(), strict=True):
        out[i] = _bound_text(names[i][jj], b, u)
    return out


def _bound_text(name: str, bound: float, upper: bool) -> str:
    """'throttle saturated at 1', 'elevator at limit (+0.4363 rad)'."""
    if name == "throttle":
        return f"{name} saturated at {bound:.6g}"
    return f"{name} at limit ({'+' if upper else ''}{bound:.4g} rad)"


def _newton_step_one(J, f) -> list:
    """-J^-1 f for one 6x6 system (least squares where J is singular), non-finite entries
    zeroed: LAPACK's gesv directly (np.linalg.solve's checks cost twice the solve on 6 x 6)."""
    _, _, x, info = lapack.dgesv(J, [-v for v in f])
    if info == 0:
        step = x.tolist()
    else:
        step = np.linalg.lstsq(np.asarray(J, dtype=float), [-v for v in f], rcond=None)[0].tolist()
    return [v if math.isfinite(v) else 0.0 for v in step]


def _damped_one(fun, z, step, r0, lo, hi):
    """The step from z, halved until the residual norm falls below ``r0`` (at most 6
    halvings), clipped to the box: (znew, fnew, |fnew|, lam, evaluations)."""
    lam = 1.0
    znew = [min(max(a + s, zl), zh) for a, s, zl, zh in zip(z, step, lo, hi, strict=True)]
    fnew = fun(znew)
    evals = 1
    r1 = math.sqrt(sum([v * v for v in fnew]))
    for _ in range(6):
        if r1 < r0:
            break
        lam *= 0.5
        znew = [min(max(a + lam * s, zl), zh) for a, s, zl, zh in zip(z, step, lo, hi, strict=True)]
        fnew = fun(znew)
        evals += 1
        r1 = math.sqrt(sum([v * v for v in fnew]))
    return znew, fnew, r1, lam, evals


def newton_one(fun: Callable[[list], list], jac: Callable[[list], object], z0, lo, hi, *,
               tol: float = 1e-11, max_iter: int = 40,
               fd_jac: Callable[[list, list], object] | None = None, poor: float = 0.5,
               reuse_below: float = 0.0) -> NewtonResult:
    """`bounded_newton`'s damped, box-bounded Newton for ONE 6x6 system on Python floats
    (numpy's per-call overhead on 6-vectors costs more than the arithmetic): the same
    damping (at most 6 halvings until the residual norm falls), clipping and stall rule
    (a step held against a bound that no longer lowers the residual three times running).

    ``jac(z)``: the Newton Jacobian (6 x 6, d f_i / d z_j) at z, e.g. an analytic one.
    ``fd_jac(z, f)``: a Jacobian of the residual itself (finite differences), used for the
    next step instead when a step fell short of reducing the residual norm by the factor
    ``poor`` (``jac`` is then not the residual's own, or the start is far).
    ``reuse_below``: once the residual is below it (max norm) and the last step was a full
    one, the previous Jacobian is used again (near the root it moves by the step, ~the
    residual: the step's error is then the square of the residual, as Newton's)."""
    z = [min(max(float(v), a), b) for v, a, b in zip(z0, lo, hi, strict=True)]
    lo, hi = [float(v) for v in lo], [float(v) for v in hi]
    f = fun(z)
    evals = 1
    refresh = False
    J = None
    lam = 1.0
    stall = iters = 0
    conv = False
    for _ in range(max_iter):
        rmax = max(map(abs, f))
        if rmax < tol:
            conv = True
            break
        if not math.isfinite(rmax):
            break
        if refresh:
            J = fd_jac(z, f)
            evals += 6
        elif J is None or rmax >= reuse_below or lam < 1.0:
            J = jac(z)
        step = _newton_step_one(J, f)
        r0 = math.sqrt(sum([v * v for v in f]))
        znew, fnew, r1, lam, n_evals = _damped_one(fun, z, step, r0, lo, hi)
        evals += n_evals
        at_bound = any(v <= zl or v >= zh for v, zl, zh in zip(znew, lo, hi, strict=True))
        stall = stall + 1 if at_bound and r1 > 0.9 * r0 else 0
        refresh = fd_jac is not None and not refresh and (r1 > poor * r0 or lam < 1.0)
        z, f = znew, fnew
        iters += 1
        if stall >= 3:
            break
    if not conv:
        conv = max(map(abs, f)) < tol
    return NewtonResult(z=np.array([z]), residual=np.array([f]), converged=np.array([conv]),
                        iterations=np.array([iters]), n_evaluations=evals)

