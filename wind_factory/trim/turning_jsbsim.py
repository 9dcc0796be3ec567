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
- Warm start, for a batch of specs at once (`prepare`, as `jsbsim_fast.prepare` for straight
  trims; `solve` of one spec is a batch of one, so a row is the same bit for bit alone or in
  any batch; a batch of at most ONE_BY_ONE specs runs the same numbers on Python floats,
  `one_turn`'s twins): the in-house turn trims (`turning.solve_rows`, vectorised) on the level's
  thrust law (`jsbsim_fast.warm_airframe`), on JSBSim's rotating Earth plus the Newton step
  its gravity and Coriolis ask for there (`earth_starts`, the straight trims' `jsbsim_fast.
  earth_step`: 200 bench_turning turns, full level, scaled residual at the start median
  4.0e-4 without it); where the thrust laws still differ its throttle moved to where
  JSBSim's thrust equals the in-house model's (`jsbsim_fast.throttle_for`), else the first
  evaluation is Newton's first.
- Newton Jacobian: the in-house forward-difference Jacobian at the warm start, made that of
  the settled residual, whose alpha-dot and beta-dot come from its own accelerations, not
  the target's (`turning.newton_jacobians`: (I - A)^-1 J, A the lags' feedback, eigenvalues
  ~1e-2), its throttle column rescaled by JSBSim's thrust slope over the in-house one (one
  `Frozen.thrust_at` probe; the full level's thrust law is not the in-house one), then
  Broyden's update at every step; a forward-difference JSBSim Jacobian after a step that
  fell short (`equations.newton_one`); one step more where a converged residual is still
  above POLISH_ABOVE. 200 bench_turning turns, full level: 3.02
  evaluations a trim (2 Newton steps, a few turns 3; scaled residual median 1.8e-5 at the
  start, 7.4e-10 after one step); 4.08 without the lag correction; 4.65 with the warm-start
  Newton's last Jacobian (from where its residual was still >= 1e-4) and no correction.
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
import weakref
from dataclasses import dataclass

import numpy as np

from ..jsbsim import fdmexec
from ..jsbsim import state as jst
from ..jsbsim.properties import P
from ..model.airframe import ControlLimits
from ..model.dynamics import gravity_mps2
from ..model.frames import body_to_ned_components, wrap_angle
from ..model.propulsion import thrust_N
from . import equations as eq
from . import one_spec, one_turn, turning
from .jacobian import thrust_slope_N
from .jsbsim_fast import ROOT_TOL, THRUST_RTOL, WARM_TOL, TimeLimit, check_time, earth_residual, throttle_for
from .spec import TrimResult, TrimSpec

FD_STEP = 1e-7
#: frozen passes per residual evaluation after run_ic (see the module docstring)
PASSES = 4
THROTTLE_PROBE = 1e-4      # throttle step of the thrust-slope probe
#: a converged turn whose scaled residual is still above this takes one Newton step more:
#: ROOT_TOL (1e-11) leaves ~1e-11 rad in the bank, 2e-8 of a bank of 3.5e-4 rad (a turn rate
#: near 0), between two Newton paths to the same root; one step more puts it at the round-off
#: floor (~1e-14). Measured: 13 of 1,000 bench_turning turns take it, 1 of the 1,000 of
#: ``build_dataset.py --samples 1000 --lateral coordinated`` (whose bank moved by 1.9e-8 without)
POLISH_ABOVE = 1e-12
#: batches of at most this many turn specs are warm-started one by one on Python floats
#: (`one_turn`: the same bits). Measured (2 shared cores, full level, ms a turn of solve_many,
#: one by one / batched): alone 1.09 / 3.13, in 4s 0.97 / 0.92, in 8s 0.99 / 0.78
ONE_BY_ONE = 3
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


@dataclass
class TurnBatch:
    """What the JSBSim Newton of each turn of a batch starts from (`prepare`), per spec: the
    in-house density, the warm start (the in-house turn trim, converged or not), where the
    Newton starts (the warm start, or the turn's guess where that is not finite, plus
    `earth_starts`' step), the warm start's last Jacobian (None: it computed none); and the
    CPU-side seconds of the batch per spec (a result's solve time includes its share)."""
    rho_kgpm3: list
    warm: list
    start: list
    jacobians: list
    seconds_each: float


def prepare(fp, specs) -> TurnBatch:
    """The warm starts of turn specs, all at once (as `jsbsim_fast.prepare` does for straight
    ones): `turning.solve_rows` (the batched in-house turn trim, to WARM_TOL) on the level's
    thrust law (``fp.airframe``, `jsbsim_fast.warm_airframe`), then where JSBSim flies its
    rotating Earth `earth_starts`. Every value is elementwise (one LAPACK solve per row), so
    a spec's row is the same in any batch (tests/test_trim_turning_batch.py). A batch of at
    most ONE_BY_ONE specs (`solve`'s one) is computed one by one on Python floats
    instead (`one_turn`: the same bits; a spec where a twin raises, batched, and all where
    `one_turn.agrees` does not hold)."""
    t0 = time.perf_counter()
    n = len(specs)
    rows = _prepare_one_by_one(fp, specs) if n <= ONE_BY_ONE and one_turn.agrees() else [None] * n
    rest = [i for i, r in enumerate(rows) if r is None]
    if rest:
        batched = _prepare_batched(fp, [specs[i] for i in rest])
        for k, i in enumerate(rest):
            rows[i] = (batched[0][k], batched[1][k], batched[2][k], batched[3][k])
    rho, warm, start, jacobians = (list(c) for c in zip(*rows, strict=True)) if rows else ([], [], [], [])
    return TurnBatch(rho, warm, start, jacobians, (time.perf_counter() - t0) / max(n, 1))


def _prepare_batched(fp, specs) -> tuple[list, list, list, list]:
    """`prepare`'s batched path: (density, warm start, start, Jacobian) lists, per spec."""
    af = fp.airframe
    ta = turning.TurnArrays.from_specs(specs)
    guess = turning.initial_guesses(af, ta)
    nr = turning.solve_rows(af, ta, guess, tol=WARM_TOL)
    warm = nr.z       # (and nr.residual its residual: the last evaluated)
    finite = np.all(np.isfinite(warm), axis=1)
    start = np.where(finite[:, None], warm, guess)
    rows = np.nonzero(finite)[0]
    jacobians: list = [None] * len(specs)
    if rows.size:
        # the in-house Jacobian at the warm start (the Newton's last one is from where the
        # residual was still >= 1e-4: ~1e-3 off), and that of JSBSim's settled residual
        J, J_settled = turning.newton_jacobians(af, ta, warm[rows], rows, nr.residual[rows])
        if fp.rotating_earth:
            lo, hi = turning.bounds(ControlLimits(*fp.limits))
            start[rows] = earth_starts(af, ta, specs, warm[rows], J, rows, lo, hi)
        for i, Ji in zip(rows.tolist(), J_settled, strict=True):
            jacobians[i] = Ji
    return ta.rho_kgpm3.tolist(), warm.tolist(), start.tolist(), jacobians


def _prepare_one_by_one(fp, specs) -> list:
    """`_prepare_batched`'s rows, spec by spec on Python floats (`one_turn`'s twins, the same
    bits): (density, warm start, start, Jacobian) per spec, None where a twin raised (what
    numpy lets become inf or NaN, Python may raise on)."""
    af = fp.airframe
    lo_ih, hi_ih = turning.bounds(af.limits)
    lo, hi = turning.bounds(ControlLimits(*fp.limits))
    out: list = []
    for s in specs:
        try:
            row = one_turn.turn_row(af, s)
            g = one_turn.initial_guess_one(af, row)
            warm, f, _, _, st = one_turn.solve_row_one(af, row, g, lo_ih, hi_ih, tol=WARM_TOL)
            if not all(map(math.isfinite, warm)):
                out.append((row.rho_kgpm3, warm, g, None))
                continue
            J, J_settled = one_turn.newton_jacobians_one(af, row, warm, f, hi_ih, st_z=st)
            start = warm
            if fp.rotating_earth:
                start = earth_start_one(row, warm, J, float(s.latitude_deg), float(s.longitude_deg), lo, hi,
                                        st)
        except (ArithmeticError, ValueError):
            out.append(None)
            continue
        out.append((row.rho_kgpm3, warm, start, J_settled))
    return out


def solve(solver, spec: TrimSpec, tolerances) -> TrimResult:
    """One turn trim on ``solver`` (a `jsbsim_trim.JSBSimSolver`), verified with
    ``tolerances`` (accelerations (6), kinematic, wind: those of straight trims): `solve_many`
    of the one spec (the same code as in any batch)."""
    return solve_many(solver, [spec], tolerances)[0]


def solve_many(solver, specs, tolerances, parameters=None) -> list[TrimResult]:
    """The turn trims of ``specs`` (`prepare` for all, then each on JSBSim in turn);
    ``parameters(params)``: the context that sets a spec's airframe parameters on the FDM
    for its trim (`JSBSimSolver._airframe_parameters`), if any."""
    fp = solver.fast_path   # the solver's public interface to its root-finders
    if fp is None or fp.airframe is None or solver.steady_engines:
        t0 = time.perf_counter()
        return [solver.failed(s, "jsbsim-root", "coordinated turns need an airframe with an in-house model "
                              "and no engine states (the warm start and Newton Jacobian)", t0) for s in specs]
    batch = prepare(fp, specs)
    out = []
    for i, s in enumerate(specs):
        if parameters is None:
            out.append(solve_prepared(solver, s, batch, i, tolerances))
        else:
            with parameters(s.params):
                out.append(solve_prepared(solver, s, batch, i, tolerances))
    return out


def solve_prepared(solver, spec: TrimSpec, batch: TurnBatch, i: int, tolerances) -> TrimResult:
    """Turn ``i`` of ``batch`` (`prepare`) on JSBSim: Newton from its start, then `verify`."""
    t0 = time.perf_counter() - batch.seconds_each
    limit = solver.time_limit_s
    fp = solver.fast_path
    af = fp.airframe
    lo, hi = turning.bounds(ControlLimits(*solver.limits))
    rho_ih = batch.rho_kgpm3[i]
    J_warm, thr_warm = batch.jacobians[i], batch.warm[i][5]
    z0 = batch.start[i]
    frozen, scale = fp.frozen, _INV_SCALE
    ctx: dict = {"last": None}
    fp.counts["trims"] += 1

    fdm, lim = frozen.fdm, solver.limits
    wind, params = spec.wind_ned_mps, spec.params
    values = _values(spec, lim)

    def fun(z):
        check_time(t0, limit)
        fp.counts["evaluations"] += 1
        head, uvw, pqr, surfaces, throttle, target = values(z)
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
        ctx["f"] = [(a - t) * k for a, t, k in zip(acc, target, scale, strict=True)]
        return ctx["f"]

    def model_jac(z):
        if "J" not in ctx:   # first call: the FDM holds the evaluation at z
            rho = frozen.get(P.rho)
            T0 = frozen.thrust()
            k_jsb = (frozen.thrust_at(z[5] + THROTTLE_PROBE) - T0) / THROTTLE_PROBE
            if J_warm is not None:   # the warm start's last (the in-house density is 1e-8 off JSBSim's)
                J, thr = np.array(J_warm), float(thr_warm)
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
        z, iterations = nr.z[0].tolist(), int(nr.iterations[0])
        if ctx["last"] != z:
            fun(z)
        if nr.converged[0] and max(map(abs, ctx["f"])) > POLISH_ABOVE:
            # one Newton step more (kept where it lowers the residual)
            f = ctx["f"]
            step = eq._newton_step_one(model_jac(z), f)
            z2 = [min(max(a + d, zl), zh) for a, d, zl, zh in zip(z, step, lo, hi, strict=True)]
            if max(map(abs, fun(z2))) < max(map(abs, f)):
                z, iterations = z2, iterations + 1
            else:
                fun(z)
    except TimeLimit:
        return solver.failed(spec, "jsbsim-root", f"time limit {limit:g} s reached", t0)
    reason = eq.unconverged_reason(nr, lo, hi, turning.UNKNOWNS)
    return verify(solver, spec, z, t0, reason, tolerances, iterations=iterations)


def _values(spec: TrimSpec, limits):
    """`start_values` of ``spec`` as a function of z, with the target accelerations (6) in
    place of the `turning.TurnState`: the same operations on the same values (`turning.
    turn_state`'s), what depends on the spec alone computed once."""
    V, psi, omega, lim0, lim1, lim2 = spec.airspeed_mps, spec.heading_rad, spec.turn_rate_radps, *limits
    cs, ss, sg = math.cos(psi), math.sin(psi), math.sin(spec.gamma_air_rad)
    wn, we, wd = spec.wind_ned_mps
    lat, lon, h = spec.latitude_deg, spec.longitude_deg, spec.altitude_m
    cos, sin, atan2, asin, hypot = math.cos, math.sin, math.atan2, math.asin, math.hypot

    def values(z):
        alpha, phi = float(z[0]), float(z[1])
        ca, sa = cos(alpha), sin(alpha)
        cf, sf = cos(phi), sin(phi)
        b = cf * sa
        theta = atan2(b, ca) + asin(max(-1.0, min(1.0, sg / hypot(ca, b))))     # (`turning.theta_for`)
        ct, st = cos(theta), sin(theta)
        # (`frames.dcm_elements_trig` and `dcm_apply`: the wind in body axes)
        sfst = sf * st
        cfst = cf * st
        wx = ct * cs * wn + ct * ss * we + -st * wd
        wy = (sfst * cs - cf * ss) * wn + (sfst * ss + cf * cs) * we + sf * ct * wd
        wz = (cfst * cs + sf * ss) * wn + (cfst * ss - sf * cs) * we + cf * ct * wd
        p, q, r = -omega * st, omega * sf * ct, omega * cf * ct     # (`turning.body_rates`)
        target = (-(q * wz - r * wy), -(r * wx - p * wz), -(p * wy - q * wx), 0.0, 0.0, 0.0)
        return ((lat, lon, h, phi, theta, psi), (V * ca + wx, 0.0 + wy, V * sa + wz), (p, q, r),
                (float(z[2]) / lim0, float(z[3]) / lim1, float(z[4]) / lim2), float(z[5]), target)

    return values


def earth_starts(af, ta: turning.TurnArrays, specs, z: np.ndarray, J: np.ndarray, rows: np.ndarray, lo,
                 hi) -> np.ndarray:
    """Where JSBSim's Newton starts on a rotating Earth, for specs ``rows`` of ``ta``: their
    in-house turn trims z (len(rows), 6) plus the Newton step (through their in-house
    Jacobians J) that the residual JSBSim's WGS84 Earth adds there asks for (`jsbsim_fast.
    earth_residual`: J2 gravity, centrifugal term, Coriolis at the turn's ground velocity),
    clipped to the box [lo, hi]: the straight trims' `jsbsim_fast.earth_step` for a turn.
    Elementwise, one LAPACK solve per row (`equations._newton_steps`)."""
    st = turning.turn_states(ta, z[:, 0], z[:, 1], rows)
    att = (st.phi, st.theta, st.psi)
    lat = np.array([specs[i].latitude_deg for i in rows.tolist()], dtype=float)
    lon = np.array([specs[i].longitude_deg for i in rows.tolist()], dtype=float)
    alt = ta.altitude_m[rows]
    r = earth_residual(lat, lon, alt, body_to_ned_components(st.u, st.v, st.w, *att), att,
                       np.asarray(gravity_mps2(af, alt), dtype=float))
    return np.clip(z + eq._newton_steps(J, r), lo, hi)


def earth_start_one(row: one_turn.TurnRow, z: list, J: np.ndarray, latitude_deg: float, longitude_deg: float,
                    lo, hi, st: one_turn.TurnStateOne | None = None) -> list:
    """`earth_starts` of one spec (its `one_turn.TurnRow`, in-house trim z, Jacobian J (6, 6)),
    the same bits: the turn state and the body-to-NED rotation on floats (`one_turn`), the
    Earth's residual on the scalars (`jsbsim_fast.earth_residual`: numpy's functions on a
    scalar are its loops on arrays), the step by `equations._newton_steps` on the one-row
    arrays, ``np.clip``'s map on floats (`one_spec._clip`). ``st``: z's turn state, where the
    caller has it."""
    if st is None:
        st = one_turn.turn_state_one(row, z[0], z[1])
    att = (st.phi, st.theta, row.heading_rad)
    r = earth_residual(latitude_deg, longitude_deg, row.altitude_m,
                       body_to_ned_components(st.u, st.v, st.w, *att), att, row.g_mps2)
    step = eq._newton_steps(np.asarray(J)[None], r[None])[0].tolist()
    return [one_spec._clip(a + d, a_lo, a_hi) for a, d, a_lo, a_hi in zip(z, step, lo, hi, strict=True)]


#: what `verify` reads, in its unpacking order
_VERIFY_READS = (P.vt, P.psi, P.beta, P.vn, P.ve, P.vd, P.wind_n_total, P.wind_e_total, P.wind_d_total, P.p,
                 P.q, P.r, P.alpha_min, P.alpha, P.alpha_max, P.throttle_pos, P.theta, P.phi, P.u, P.v, P.w)
_READERS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _reads(frozen) -> list[float]:
    """`_VERIFY_READS` in SI through the FDM's property nodes, looked up once per `Frozen`
    (`Frozen.reader`: the values `properties.get` reads by name)."""
    readers = _READERS.get(frozen)
    if readers is None:
        readers = _READERS[frozen] = [frozen.reader(p) for p in _VERIFY_READS]
    return [g() * f for g, f in readers]


def verify(solver, spec: TrimSpec, z, t0: float, reason: str | None, tolerances, *,
           iterations: int) -> TrimResult:
    """The straight trims' verification for a turn, on the FDM left at unknowns z: the
    settled accelerations less the turn's within JSBSim's trim tolerances, and airspeed,
    air-relative flight-path angle, heading, sideslip, body rates and wind as asked."""
    acc_tol, KINEMATIC_TOL, WIND_TOL_MPS = tolerances
    fdm, frozen = solver.fdm, solver.fast_path.frozen
    with fdmexec.suspended(fdm):
        frozen.settle()
        acc = frozen.read_accelerations()
    _, _, pqr, _, _, target = _values(spec, solver.limits)(z)   # (`turning.turn_state`'s)
    res = [a - t for a, t in zip(acc, target, strict=True)]
    (V, psi, beta, vn, ve, vd, w_n, w_e, w_d, p, q, r, alpha_min, alpha, alpha_max, throttle, theta, phi,
     u_b, v_b, w_b) = _reads(frozen)
    wind = (w_n, w_e, w_d)
    an, ae, ad = vn - wind[0], ve - wind[1], vd - wind[2]
    gamma_air = math.atan2(-ad, math.hypot(an, ae))
    rates = (p, q, r)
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
                 zip(rates, pqr, strict=True)), lambda: f"body rates off ({rates})"),
            (all(abs(w - s) <= WIND_TOL_MPS for w, s in zip(wind, spec.wind_ned_mps, strict=True)),
             lambda: f"wind not held ({np.array(wind)})"),
            (all(abs(a) <= t for a, t in zip(res, acc_tol, strict=True)),
             lambda: f"residual accelerations left (max {np.max(np.abs(res)):.2e})"),
            (not alpha_max > alpha_min or alpha_min <= alpha <= alpha_max,
             lambda: f"alpha {math.degrees(alpha):.2f} deg outside the airframe's alpha limits"),
        ]
        reason = next((msg() for ok, msg in checks if not ok), None)
    (de, da, dr), (ce, ca, cr) = solver.flown_controls()
    return TrimResult(
        spec=spec, method="jsbsim-root", converged=reason is None, fail_reason=reason,
        elevator_rad=de, aileron_rad=da, rudder_rad=dr, throttle=throttle,
        elevator_cmd=ce, aileron_cmd=ca, rudder_cmd=cr, alpha_rad=alpha, beta_rad=beta,
        theta_rad=theta, phi_rad=phi, psi_rad=float(wrap_angle(psi)), u_b_mps=u_b,
        v_b_mps=v_b, w_b_mps=w_b, ground_speed_mps=math.sqrt(vn * vn + ve * ve + vd * vd),
        p_radps=rates[0], q_radps=rates[1], r_radps=rates[2], residuals=tuple(float(a) for a in res),
        iterations=iterations, engines=solver.engine_states(), solve_time_s=time.perf_counter() - t0)
