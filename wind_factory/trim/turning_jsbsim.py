"""Steady coordinated turns on JSBSim (lateral mode 'coordinated'; physics and unknowns in
`turning`): Newton on JSBSim's own body accelerations at frozen states, less the turn's
(`turning.turn_accelerations`), the body rates written as the IC (``ic/{p,q,r}-rad_sec``).

- Residual: the accelerations after run_ic and PASSES = 4 frozen passes, not the one pass of
  the straight fast path: in a turn in wind the alpha-dot and beta-dot JSBSim takes from
  the previous pass's accelerations are those of the non-zero target, not 0, so the lag's
  error does not scale with the residual and one pass has a root of its own. Each pass
  contracts it by ~1e-2 (Maraal): after 4 the root is the settled one's to round-off (100
  sampled turns: settled residual at the result <= 9.3e-11 m/s^2 with 4 passes, as with
  `Frozen.evaluate`'s run-until-bit-repeat, which takes 7-9 passes and on a few per cent of
  evaluations never repeats and runs to its 40; 1.9e-9 with 3, 1.4e-7 with 2).
- Warm start: the in-house turn trim (`turning.solve_row`) on the level's thrust law
  (`jsbsim_fast.warm_airframe`), on JSBSim's rotating Earth plus the Newton step its
  gravity and Coriolis ask for there (`earth_start`, the straight trims' `jsbsim_fast.
  earth_step`: 200 bench_turning turns, full level, scaled residual at the start median
  4.0e-4 without it); where the thrust laws still differ its throttle moved to where
  JSBSim's thrust equals the in-house model's (`jsbsim_fast.throttle_for`), else the first
  evaluation is Newton's first (4.65 evaluations a trim on those 200 turns, 6.09 with
  neither). Newton Jacobian:
  the in-house model's forward-difference Jacobian of the warm start's last step, its throttle
  column rescaled by JSBSim's thrust slope over the in-house one (one `Frozen.thrust_at`
  probe; the full level's thrust law is not the in-house one), then Broyden's update at
  every step (100 sampled turns, full level, before the start above: 6.2 evaluations per
  trim, 7.4 without; 200 bench_turning turns now: 3.65 Newton steps a trim, 4.09 without
  the earth step); a forward-difference JSBSim Jacobian after a step that fell short
  (`equations.newton_one`).
- Verification, as straight trims: at the result the settled accelerations must equal the
  turn's to JSBSim's trim tolerances, and airspeed, air-relative flight-path angle, heading,
  sideslip 0, body rates and wind are re-read from JSBSim.

JSBSim's own turn trim (tTurn, ``do_simple_trim`` 5 with a bank) assumes calm air and level
flight and solves the sideslip at a given bank: it is a reference in calm level flight only
(tests/test_trim_turning.py), never a solver of these specs. Needs an airframe with an
in-house model (Maraal); others get a failed result saying so.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..jsbsim import fdmexec
from ..jsbsim import state as jst
from ..jsbsim.properties import P, get
from ..model import atmosphere
from ..model.airframe import ControlLimits
from ..model.dynamics import gravity_mps2
from ..model.frames import body_to_ned_components, wrap_angle
from ..model.propulsion import thrust_N
from . import equations as eq
from . import turning
from .jacobian import thrust_slope_N
from .jsbsim_fast import ROOT_TOL, THRUST_RTOL, WARM_TOL, TimeLimit, check_time, earth_residual, throttle_for
from .spec import TrimResult, TrimSpec

FD_STEP = 1e-7
#: frozen passes per residual evaluation after run_ic (see the module docstring)
PASSES = 4
THROTTLE_PROBE = 1e-4      # throttle step of the thrust-slope probe
_INV_SCALE = [1.0 / float(k) for k in eq.RESIDUAL_SCALE]


def frozen_state(solver, spec: TrimSpec, z) -> tuple[jst.FrozenState, turning.TurnState]:
    """The JSBSim frozen state of unknowns z (rates included) and its `turning.TurnState`."""
    (lat, lon, h, phi, theta, psi), (u, v, w), (p, q, r), (ce, ca, cr), thr, st = \
        start_values(spec, z, solver.limits)
    fs = jst.FrozenState(phi_rad=phi, theta_rad=theta, psi_rad=psi, u_b_mps=u, v_b_mps=v, w_b_mps=w,
                         p_radps=p, q_radps=q, r_radps=r, altitude_m=h, latitude_deg=lat, longitude_deg=lon,
                         wind_ned_mps=spec.wind_ned_mps, elevator_cmd=ce, aileron_cmd=ca, rudder_cmd=cr,
                         throttle=thr, params=spec.params)
    return fs, st


def start_values(spec: TrimSpec, z, limits) -> tuple:
    """`frozen_state` on plain floats, as `state.Frozen.start_values` takes them (what the
    inner loop can afford): (head, body velocity, body rates, surface commands, throttle)
    and the `turning.TurnState`; ``limits``: the surfaces' deflection at full command."""
    st = turning.turn_state(spec, float(z[0]), float(z[1]))
    return ((spec.latitude_deg, spec.longitude_deg, spec.altitude_m, st.phi, st.theta, st.psi),
            (st.u, st.v, st.w), (st.p, st.q, st.r),
            (float(z[2]) / limits[0], float(z[3]) / limits[1], float(z[4]) / limits[2]), float(z[5]), st)


def solve(solver, spec: TrimSpec, tolerances) -> TrimResult:
    """One turn trim on ``solver`` (a `jsbsim_trim.JSBSimSolver`), verified with
    ``tolerances`` (accelerations (6), kinematic, wind: those of straight trims)."""
    t0 = time.perf_counter()
    limit = solver.time_limit_s
    fp = solver.fast_path   # the solver's public interface to its root-finders
    af = fp.airframe
    if af is None or solver.steady_engines:
        return solver.failed(spec, "jsbsim-root", "coordinated turns need an airframe with an in-house "
                            "model and no engine states (the warm start and Newton Jacobian)", t0)
    lo, hi = turning.bounds(ControlLimits(*solver.limits))
    rho_ih = float(atmosphere.density_kgpm3(spec.altitude_m))
    jacobians: list = []
    warm = turning.solve_row(af, spec, rho_ih, tol=WARM_TOL, jacobians=jacobians)
    z0 = warm.z[0] if np.all(np.isfinite(warm.z[0])) else np.array(turning.initial_guess(af, spec, rho_ih))
    frozen, scale = fp.frozen, _INV_SCALE
    ctx: dict = {"last": None}
    fp.counts["trims"] += 1

    fdm, lim = frozen.fdm, solver.limits
    wind, params = spec.wind_ned_mps, spec.params

    def fun(z):
        check_time(t0, limit)
        fp.counts["evaluations"] += 1
        head, uvw, pqr, surfaces, throttle, st = start_values(spec, z, lim)
        # the first evaluation from the canonical IC, then this trim's own: the result
        # depends on the spec alone
        frozen.start_values(head, uvw, pqr, surfaces, throttle, wind, params, canonical=ctx["last"] is None)
        fdm.suspend_integration()     # (`fdmexec.suspended`, inline: it runs at every evaluation)
        fdm.set_trim_status(True)
        try:
            for _ in range(PASSES):
                fdm.run()
            acc = frozen.read_accelerations()
        finally:
            fdm.set_trim_status(False)
            fdm.resume_integration()
        ctx["last"] = list(z)
        ctx["f"] = [(a - t) * k for a, t, k in zip(acc, st.target, scale, strict=True)]
        return ctx["f"]

    def model_jac(z):
        if "J" not in ctx:   # first call: the FDM holds the evaluation at z
            rho = frozen.get(P.rho)
            T0 = frozen.thrust()
            k_jsb = (frozen.thrust_at(z[5] + THROTTLE_PROBE) - T0) / THROTTLE_PROBE
            if jacobians:   # the warm start's last (the in-house density is 1e-8 off JSBSim's)
                J, thr = np.array(jacobians[-1]), float(warm.z[0][5])
            else:
                f_ih = lambda zz: turning.residual_row(af, spec, zz, rho)  # noqa: E731
                J, thr = turning.fd_jacobian(f_ih, list(z), f_ih(list(z)), hi), z[5]
            k_ih = float(thrust_slope_N(af, thr, spec.airspeed_mps, rho))
            if k_ih != 0.0 and math.isfinite(k_jsb):
                J[:, 5] *= k_jsb / k_ih
            ctx["J"] = J
        else:   # Broyden's update from the last Jacobian's point to here
            dz = np.subtract(z, ctx["zJ"])
            dzz = float(dz @ dz)
            if dzz > 0.0:
                J = ctx["J"]
                ctx["J"] = J + np.outer(np.subtract(ctx["f"], ctx["fJ"]) - J @ dz, dz) / dzz
        ctx["zJ"], ctx["fJ"] = list(z), list(ctx["f"])
        return ctx["J"]

    def fd_jac(z, f):
        fp.counts["fd_jacobians"] += 1
        return turning.fd_jacobian(fun, z, f, hi, FD_STEP)

    if fp.rotating_earth and jacobians and np.all(np.isfinite(warm.z[0])):
        z0 = earth_start(af, spec, z0, jacobians[-1], lo, hi)
    try:
        # where the thrust laws differ: from the first evaluation (at the start), the
        # throttle at which JSBSim's thrust is the in-house model's there
        z0 = [min(max(float(v), a), b) for v, a, b in zip(z0, lo, hi, strict=True)]   # (as newton_one)
        f0 = fun(z0)
        V = spec.airspeed_mps
        target = float(thrust_N(af, z0[5], V, rho_ih))
        T = frozen.thrust()
        first = fun
        if abs(T - target) > THRUST_RTOL * max(abs(target), 1.0):
            z0[5] = throttle_for(frozen, target, z0[5], lo[5], hi[5], T,
                                 float(thrust_slope_N(af, z0[5], V, rho_ih)))[0]
        else:   # Newton's first evaluation is this one (the FDM holds it, as model_jac needs)
            def first(z):
                nonlocal first
                first = fun
                return f0 if z == z0 else fun(z)
        nr = eq.newton_one(lambda z: first(z), model_jac, z0, lo, hi, tol=ROOT_TOL, max_iter=30,
                           fd_jac=fd_jac)
        z = nr.z[0]
        if ctx["last"] != z.tolist():
            fun(z)
    except TimeLimit:
        return solver.failed(spec, "jsbsim-root", f"time limit {limit:g} s reached", t0)
    reason = eq.unconverged_reason(nr, lo, hi, turning.UNKNOWNS)
    return verify(solver, spec, z, t0, reason, tolerances, iterations=int(nr.iterations[0]))


def earth_start(af, spec: TrimSpec, z, J, lo, hi) -> list:
    """Where JSBSim's Newton starts on a rotating Earth: the in-house turn trim z plus the
    Newton step (through the in-house Jacobian J) that the residual JSBSim's WGS84 Earth adds
    there asks for (`jsbsim_fast.earth_residual`: J2 gravity, centrifugal term, Coriolis at
    the turn's ground velocity), clipped to the box: the straight trims' `jsbsim_fast.
    earth_step` for a turn."""
    st = turning.turn_state(spec, float(z[0]), float(z[1]))
    att = (st.phi, st.theta, st.psi)
    v_ned = body_to_ned_components(st.u, st.v, st.w, *att)
    r = earth_residual(spec.latitude_deg, spec.longitude_deg, spec.altitude_m, v_ned, att,
                       float(gravity_mps2(af, spec.altitude_m)))
    step = eq._newton_step_one(np.asarray(J, dtype=float), r.tolist())
    return [min(max(float(a) + s, zl), zh) for a, s, zl, zh in zip(z, step, lo, hi, strict=True)]


def verify(solver, spec: TrimSpec, z, t0: float, reason: str | None, tolerances, *,
           iterations: int) -> TrimResult:
    """The straight trims' verification for a turn, on the FDM left at unknowns z: the
    settled accelerations less the turn's within JSBSim's trim tolerances, and airspeed,
    air-relative flight-path angle, heading, sideslip, body rates and wind as asked."""
    acc_tol, KINEMATIC_TOL, WIND_TOL_MPS = tolerances
    fdm = solver.fdm
    g = lambda p: get(fdm, p)  # noqa: E731
    with fdmexec.suspended(fdm):
        solver.fast_path.frozen.settle()
        acc = solver.fast_path.frozen.read_accelerations()
    st = turning.turn_state(spec, float(z[0]), float(z[1]))
    res = [a - t for a, t in zip(acc, st.target, strict=True)]
    V, psi, beta = g(P.vt), g(P.psi), g(P.beta)
    vn, ve, vd = g(P.vn), g(P.ve), g(P.vd)
    wind = (g(P.wind_n_total), g(P.wind_e_total), g(P.wind_d_total))
    an, ae, ad = vn - wind[0], ve - wind[1], vd - wind[2]
    gamma_air = math.atan2(-ad, math.hypot(an, ae))
    rates = (g(P.p), g(P.q), g(P.r))
    if reason is None:
        checks = [
            (abs(V - spec.airspeed_mps) <= KINEMATIC_TOL * spec.airspeed_mps,
             lambda: f"airspeed off ({V:.9g} m/s)"),
            (abs(gamma_air - spec.gamma_air_rad) <= KINEMATIC_TOL,
             lambda: f"air-relative flight-path angle off ({gamma_air:.9g} rad)"),
            (abs(wrap_angle(psi - spec.heading_rad)) <= KINEMATIC_TOL,
             lambda: f"heading off ({psi:.9g} rad)"),
            (abs(beta) <= KINEMATIC_TOL, lambda: f"sideslip not zero ({beta:.3g} rad)"),
            (all(abs(a - b) <= KINEMATIC_TOL * max(1.0, abs(spec.turn_rate_radps)) for a, b in
                 zip(rates, (st.p, st.q, st.r), strict=True)), lambda: f"body rates off ({rates})"),
            (all(abs(w - s) <= WIND_TOL_MPS for w, s in zip(wind, spec.wind_ned_mps, strict=True)),
             lambda: f"wind not held ({np.array(wind)})"),
            (all(abs(a) <= t for a, t in zip(res, acc_tol, strict=True)),
             lambda: f"residual accelerations left (max {np.max(np.abs(res)):.2e})"),
            (not g(P.alpha_max) > g(P.alpha_min) or g(P.alpha_min) <= g(P.alpha) <= g(P.alpha_max),
             lambda: f"alpha {math.degrees(g(P.alpha)):.2f} deg outside the airframe's alpha limits"),
        ]
        reason = next((msg() for ok, msg in checks if not ok), None)
    (de, da, dr), (ce, ca, cr) = solver.flown_controls()
    return TrimResult(
        spec=spec, method="jsbsim-root", converged=reason is None, fail_reason=reason,
        elevator_rad=de, aileron_rad=da, rudder_rad=dr, throttle=g(P.throttle_pos),
        elevator_cmd=ce, aileron_cmd=ca, rudder_cmd=cr, alpha_rad=g(P.alpha), beta_rad=beta,
        theta_rad=g(P.theta), phi_rad=g(P.phi), psi_rad=float(wrap_angle(psi)), u_b_mps=g(P.u),
        v_b_mps=g(P.v), w_b_mps=g(P.w), ground_speed_mps=math.sqrt(vn * vn + ve * ve + vd * vd),
        p_radps=rates[0], q_radps=rates[1], r_radps=rates[2], residuals=tuple(float(a) for a in res),
        iterations=iterations, engines=solver.engine_states(), solve_time_s=time.perf_counter() - t0)
