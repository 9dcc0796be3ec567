"""The JSBSim root-finder for airframes whose engines have a state of their own (pa28: a
constant-speed propeller; c172x: fixed pitch), `wind_factory.trim.jsbsim_engines`, and the
cheaper engine steady state it uses (issue 23).

References are independent of the code under test: `state.evaluate` on a FRESH FDM with
the old steady state (`engines.steady_state` without ``presolve``: a reset, the Newton
steps in time from the engine start) and the governor RPM from the propeller file
(min + (max - min) x advance). Each comparison has a case beside it that the same check
rejects, so that it can fail."""

import dataclasses

import numpy as np
import pytest

from wind_factory.jsbsim import carried
from wind_factory.jsbsim import engines as jeng
from wind_factory.jsbsim import state as jst
from wind_factory.jsbsim.fdmexec import open_fdm, suspended
from wind_factory.jsbsim.properties import P, get
from wind_factory.trim import TrimSpec, make_solver
from wind_factory.trim import equations as eq

#: a trim of each airframe in its envelope (the sampled envelopes: pa28 37-54 m/s, gamma
#: -6.2..0.2 deg; c172x 27-54 m/s, -1.6..1.2 deg), a crosswind and a vertical wind
SPECS = {
    "pa28": [TrimSpec(airspeed_mps=45.0, altitude_m=800.0, gamma_rad=-0.05, wind_ned_mps=(1.0, 3.0, 0.1)),
             TrimSpec(airspeed_mps=40.0, altitude_m=1500.0, gamma_rad=-0.02, wind_ned_mps=(-2.0, 1.0, -0.1))],
    "c172x": [TrimSpec(airspeed_mps=40.0, altitude_m=800.0, gamma_rad=0.01, wind_ned_mps=(1.0, 2.5, 0.3)),
              TrimSpec(airspeed_mps=30.0, altitude_m=1500.0, gamma_rad=-0.01,
                       wind_ned_mps=(-2.0, 1.0, -0.4))],
}
#: accelerations [m/s^2, rad/s^2]: two evaluations of one state whose engine steady states
#: agree to ~1e-12 (relative RPM) and whose passes settle to ~1e-13 differ by ~1e-11
SAME_TOL = 1e-9


@pytest.fixture(scope="module", params=sorted(SPECS))
def solved(request):
    name = request.param
    solver = make_solver(backend="jsbsim", aircraft=name, method="root")
    return name, solver, solver.solve_many(SPECS[name])


def _state(solver, r, **changes):
    sa = eq.SpecArrays.from_specs([r.spec])
    st = solver._state(r.spec, sa.v_ground_ned_mps[0].tolist(), solver.unknowns(r))
    return dataclasses.replace(st, **changes)


def _fresh(name, st):
    """The settled accelerations at st with the engines in steady state the old way, on a new FDM."""
    fdm = open_fdm(name)
    return jst.evaluate(fdm, st, steady_engines=True, engines=jeng.propulsion_info(fdm))


def test_root_trims_converge_and_recheck_on_a_fresh_fdm(solved):
    """Every trim converges, and the stored state re-evaluated on a fresh FDM (old steady
    state) has accelerations below SAME_TOL (the root-finder stops below 1e-11 g ~ 1e-10);
    the same state with the throttle 1e-5 off does not (thrust ~1e-5 of full power: ~1e-5 g)."""
    name, solver, res = solved
    for r in res:
        assert r.converged, (name, r.fail_reason)
        assert np.max(np.abs(_fresh(name, _state(solver, r)))) < SAME_TOL, name
    r = res[0]
    off = _fresh(name, _state(solver, r, throttle=r.throttle + 1e-5))
    assert np.max(np.abs(off)) > 100 * SAME_TOL, (name, off)


def test_a_trim_depends_on_its_spec_alone(solved):
    """Solved after another spec on the same solver, or first on a new solver, a trim is
    the same bit for bit (the determinism rule: nothing carried from one trim to the next);
    the other spec's own trim differs (the comparison sees a change)."""
    name, solver, res = solved
    a, b = SPECS[name]
    again = solver.solve_many([b, a])[1]
    fresh = make_solver(backend="jsbsim", aircraft=name, method="root").solve(a)
    for other in (again, fresh):
        assert solver.unknowns(other).tolist() == solver.unknowns(res[0]).tolist(), name
        assert other.residuals == res[0].residuals and other.engines == res[0].engines, name
    assert solver.unknowns(res[1]).tolist() != solver.unknowns(res[0]).tolist()


def test_carried_accelerations_are_the_fresh_steady_ones(solved):
    """`carried.carried_accelerations` at a trimmed state, carried from a state with another
    throttle and attitude (the engines start from that state's steady state), agrees with a
    fresh FDM's old-style evaluation to SAME_TOL; carried without bringing the engines to
    steady state (``engines=False``) it does not (the throttle moved by 0.05)."""
    name, solver, res = solved
    r = res[0]
    st = _state(solver, r)
    before = _state(solver, r, throttle=r.throttle + 0.05, theta_rad=r.theta_rad + 0.01)
    ref = _fresh(name, st)
    fz = solver._frozen
    for engines, ok in ((True, True), (False, False)):
        fz.start(before, canonical=False)
        with suspended(fz.fdm):
            jeng.steady_state(fz.fdm, fz.engines)
        acc = np.array(carried.carried_accelerations(fz, st, engines=engines))
        assert (np.max(np.abs(acc - ref)) < SAME_TOL) == ok, (name, engines, acc - ref)


def test_a_newton_steps_loosely_settled_residual_is_the_settled_one_to_its_digits(solved):
    """A Newton step's residual (`jsbsim_engines.STEP_RTOL`: passes until no acceleration
    moves by more than STEP_RTOL x the largest) away from the trim (throttle 0.05, pitch
    0.01 rad off: accelerations ~1e-1), carried from the trimmed state, agrees with a fresh
    FDM's fully settled evaluation to 10 x STEP_RTOL of its largest acceleration (the lags
    contract by <= ~1e-2 a pass, so what the last pass leaves is ~1e-2 of its own move,
    below STEP_RTOL); with the engines left in the state before's steady state (throttle
    0.05 lower) it does not. (At STEP_RTOL 1e-3 one pass alone is within the tolerance for
    pa28, whose lags contract by ~3e-3 a pass: a pass count is no failing case here.)"""
    from wind_factory.trim import jsbsim_engines as je
    name, solver, res = solved
    r = res[0]
    st = _state(solver, r, throttle=r.throttle + 0.05, theta_rad=r.theta_rad + 0.01)
    ref = _fresh(name, st)
    tol = 10 * je.STEP_RTOL * np.max(np.abs(ref))
    assert np.max(np.abs(ref)) > 1e-2, ref
    fz = solver._frozen
    for engines, ok in ((True, True), (False, False)):
        fz.start(_state(solver, r), canonical=False)
        with suspended(fz.fdm):
            jeng.steady_state(fz.fdm, fz.engines)
        acc = np.array(carried.carried_accelerations(fz, st, rtol=je.STEP_RTOL, engines=engines))
        assert (np.max(np.abs(acc - ref)) < tol) == ok, (name, engines, np.max(np.abs(acc - ref)), tol)


def test_the_first_steps_attitude_columns_follow_the_specs_kinematics(solved):
    """The first step's Jacobian (`jsbsim_engines._polar_jacobian` given the guess): its
    theta and bank columns, the polar's derivatives by alpha and beta turned by the spec's
    own d(alpha, beta)/d(theta, phi) plus gravity's share, agree with forward differences
    on JSBSim at the guess (the independent reference) to 3 % of each column's norm (the
    polar's aerodynamic derivatives, interpolated in equivalent airspeed, are ~1 % off at
    another altitude and alpha: the elevator and rudder columns, which need no kinematics,
    are off by ~0.1-1.5 %); the polar's own bank column (wings level, no wind: crosswind
    and bank turn alpha and beta differently) is not (~80 % off)."""
    from wind_factory.model.airframe import ControlLimits
    from wind_factory.trim import envelope
    from wind_factory.trim import jsbsim_engines as je
    name, solver, _ = solved
    polar = solver.level_polar()
    for spec in SPECS[name]:
        sa = eq.SpecArrays.from_specs([spec])
        _, hi = eq.bounds(ControlLimits(*solver.limits), sa)
        vg = sa.v_ground_ned_mps[0].tolist()
        solver._start(spec, sa.v_ground_ned_mps[0], phi_rad=0.0, theta_rad=spec.gamma_rad,
                      psi_rad=spec.track_rad)
        rho = get(solver.fdm, P.rho)
        z0 = envelope.polar_guess(polar, spec, sa, rho)
        ev = je.Evaluations(solver._frozen, lambda z, spec=spec, vg=vg: solver._state_values(spec, vg, z),
                            dict(solver._counts), spec.wind_ned_mps)
        z = [float(v) for v in z0[0]]
        ref = ev.jacobian(z, ev.residual(z), hi[0].tolist())
        for J0, ok in ((je._polar_jacobian(solver, polar, spec, rho, vg, z0), True),
                       (je._polar_jacobian(solver, polar, spec, rho), False)):
            err = [np.linalg.norm(J0[:, j] - ref[:, j]) / np.linalg.norm(ref[:, j]) for j in (0, 1)]
            assert (max(err) < 0.03) == ok, (name, spec, err)


@pytest.mark.parametrize("lateral", ["sideslip", "crab"])
def test_attitude_kinematics_are_the_frames_differences(lateral):
    """`jsbsim_engines._attitude_kinematics` (analytic: each Euler rotation's derivative a
    cross product) against central differences (step 1e-6 rad: error ~1e-12) of alpha,
    beta and gravity's body components computed with `model.frames.ned_to_body_components`
    (the independent reference), to 1e-8; the other lateral mode's second column (the
    heading instead of the bank, or back) is not that."""
    import math

    from wind_factory.model.atmosphere import G0_MPS2
    from wind_factory.model.frames import ned_to_body_components
    from wind_factory.trim import jsbsim_engines as je
    solver = make_solver(backend="jsbsim", aircraft="c172x", method="root")
    spec = TrimSpec(airspeed_mps=40.0, altitude_m=800.0, gamma_rad=0.03, wind_ned_mps=(1.0, 2.5, 0.3),
                    lateral=lateral, track_rad=0.7)
    vg = eq.SpecArrays.from_specs([spec]).v_ground_ned_mps[0].tolist()
    z = [0.08, 0.05, 0.0, 0.0, 0.0, 0.5]

    def kin(z, lat):
        phi, psi = (0.0, z[1]) if lat == "crab" else (z[1], spec.track_rad)
        air = [g - w for g, w in zip(vg, spec.wind_ned_mps, strict=True)]
        u, v, w = (float(c) for c in ned_to_body_components(*air, phi, z[0], psi))
        g = [float(c) / G0_MPS2 for c in ned_to_body_components(0.0, 0.0, G0_MPS2, phi, z[0], psi)]
        return [math.atan2(w, u), math.asin(v / math.sqrt(u * u + v * v + w * w)), *g]

    A, G = je._attitude_kinematics(solver, spec, vg, z)
    other = "crab" if lateral == "sideslip" else "sideslip"
    for lat, ok in ((lateral, True), (other, False)):
        ref = np.empty((5, 2))
        for j in (0, 1):
            zp, zm = list(z), list(z)
            zp[j] += 1e-6
            zm[j] -= 1e-6
            ref[:, j] = (np.array(kin(zp, lat)) - np.array(kin(zm, lat))) / 2e-6
        got = np.vstack([A, G[:3]])
        assert (np.max(np.abs(got - ref)) < 1e-8) == ok, (lat, got - ref)
        assert np.all(G[3:] == 0.0)


def test_presolved_steady_state_is_the_old_one(solved):
    """`engines.steady_state` with ``presolve`` (JSBSim's GetSteadyState first) ends at the
    RPM and blade angle of the old solve (1e-10 relative, 1e-8 deg: both end on RPM steps
    below 1e-13 and, for a governed propeller, the pitch search's 1e-12); at a throttle 0.01
    higher the RPM or the blade angle moves by far more than that."""
    name, solver, res = solved
    fz = solver._frozen
    rpm, blade = P.engine(0, "propeller-rpm"), P.engine(0, "blade-angle")

    def steady(st, presolve):
        fz.start(st, canonical=False)
        with suspended(fz.fdm):
            ok = jeng.steady_state(fz.fdm, fz.engines, presolve=presolve)
        return ok, get(fz.fdm, rpm), get(fz.fdm, blade)

    st = _state(solver, res[0])
    ok0, r0, b0 = steady(st, False)
    ok1, r1, b1 = steady(st, True)
    assert ok0 and ok1
    assert abs(r1 - r0) <= 1e-10 * r0 and abs(b1 - b0) <= 1e-8, (name, r1 - r0, b1 - b0)
    _, r2, b2 = steady(dataclasses.replace(st, throttle=st.throttle + 0.01), True)
    assert abs(r2 - r0) > 1e-6 * r0 or abs(b2 - b0) > 1e-4, (name, r2, b2)


@pytest.mark.parametrize("throttle, governs", [(0.9, True), (0.5, False)])
def test_a_constant_speed_propeller_near_steady_state(throttle, governs):
    """pa28's constant-speed propeller, `engines.near_steady_state` from a steady state at
    another throttle: at high power the RPM is the governor's 2700 (propC8v: 700 + (2700 -
    700) x advance 1) to 1e-12 with the blade off its fine stop (11 deg); at low power the
    governor cannot reach it: the blade sits on the stop, the RPM below 2700. Each state
    agrees with `steady_state` (the old pitch search) to 1e-8 deg. (Below ~0.35 the old
    search's RPM steps do not settle in their 80 steps at this state: no reference there.)"""
    solver = make_solver(backend="jsbsim", aircraft="pa28", method="root")
    e = solver.engines[0]
    assert e.governed and e.governor_rpm(1.0) == 2700.0 and e.min_pitch_deg == 11.0
    spec = TrimSpec(airspeed_mps=45.0, altitude_m=800.0)
    sa = eq.SpecArrays.from_specs([spec])
    st = solver._state(spec, sa.v_ground_ned_mps[0].tolist(), [0.03, 0.0, 0.0, 0.0, 0.0, 0.5])
    fz = solver._frozen
    fz.start(dataclasses.replace(st, throttle=0.7), canonical=False)
    with suspended(fz.fdm):
        jeng.steady_state(fz.fdm, fz.engines)
    carried.restart(fz, dataclasses.replace(st, throttle=throttle))
    with suspended(fz.fdm):
        jeng.near_steady_state(fz.fdm, fz.engines, load=False)
    rpm, blade = get(fz.fdm, P.engine(0, "propeller-rpm")), get(fz.fdm, P.engine(0, "blade-angle"))
    if governs:
        assert abs(rpm - 2700.0) <= 1e-12 * 2700.0 * 1.01 and blade > 11.0 + 0.1, (rpm, blade)
    else:
        assert rpm < 2700.0 - 1.0 and blade == 11.0, (rpm, blade)
    fz.start(dataclasses.replace(st, throttle=throttle), canonical=False)
    with suspended(fz.fdm):
        assert jeng.steady_state(fz.fdm, fz.engines)
    assert abs(get(fz.fdm, P.engine(0, "blade-angle")) - blade) <= 1e-8


def test_a_climb_beyond_full_power_fails_with_its_reason():
    """pa28 at 40 m/s climbing 15 deg needs more than full throttle: not converged, the
    reason names the throttle or the residual left (never a silent row)."""
    solver = make_solver(backend="jsbsim", aircraft="pa28", method="root")
    r = solver.solve(TrimSpec(airspeed_mps=40.0, altitude_m=800.0, gamma_rad=0.26))
    assert not r.converged
    assert "throttle saturated" in r.fail_reason or "no trim found" in r.fail_reason, r.fail_reason


def test_polar_density_is_jsbsims_density(solved):
    """`jsbsim_engines.polar_density` (what a trim's guess uses before its start) against
    JSBSim's own density (``atmosphere/rho-slugs_ft3``, read after a start at each altitude:
    the independent reference) to 1e-10 relative, 100-2000 m (the standard atmosphere's
    density ratio is JSBSim's to ~5e-11 there); the standard atmosphere's density alone,
    without the polar's factor, is not (1.3e-8 below JSBSim's: its unit constants)."""
    from wind_factory.model import atmosphere as atm
    from wind_factory.trim import jsbsim_engines as je
    name, solver, _ = solved
    polar = solver.level_polar()
    for h in (100.0, 733.3, 1500.0, 2000.0):
        spec = TrimSpec(airspeed_mps=40.0, altitude_m=h)
        solver._start(spec, np.array([40.0, 0.0, 0.0]), phi_rad=0.0, theta_rad=0.0, psi_rad=0.0)
        ref = get(solver.fdm, P.rho)
        for got, ok in ((je.polar_density(solver, polar, h), True), (float(atm.density_kgpm3(h)), False)):
            assert (abs(got / ref - 1.0) <= 1e-10) == ok, (name, h, got / ref - 1.0)


def test_a_trims_first_evaluation_starts_from_nothing_the_fdm_held(solved):
    """A trim's first evaluation (`jsbsim_engines.Evaluations` with ``start_params``: the
    canonical start, `carried.started_values`) at one state is the same bit for bit whatever
    the FDM held before (each of the two trims' states, engines in steady state there); the
    same evaluation carried from what the FDM held (no start) is not: the engines' steady
    state is then found from the RPM they had (JSBSim's GetSteadyState stops on a 1e-4 lbf
    thrust repeat, so where it ends depends on where it began), and the one-frame lags
    start from the state before (settled to STEP_RTOL, as a Newton step's residual)."""
    from wind_factory.trim import jsbsim_engines as je
    name, solver, res = solved
    spec = res[0].spec
    vg = eq.SpecArrays.from_specs([spec]).v_ground_ned_mps[0].tolist()
    z = (solver.unknowns(res[0]) + np.array([0.01, 0.0, 0.0, 0.0, 0.0, 0.05])).tolist()
    fz = solver._frozen
    for start, same in (((), True), (None, False)):
        got = []
        for before in res:
            fz.start(_state(solver, before), canonical=False)
            with suspended(fz.fdm):
                jeng.steady_state(fz.fdm, fz.engines)
            ev = je.Evaluations(fz, lambda z: solver._state_values(spec, vg, z), dict(solver._counts),
                                spec.wind_ned_mps, start_params=start)
            got.append(ev.residual(z, rtol=je.STEP_RTOL))   # (as a Newton step's)
        assert (got[0] == got[1]) == same, (name, start, np.subtract(got[0], got[1]))


def test_broydens_update_meets_the_secant_condition_and_changes_j_along_the_step_only():
    """`jsbsim_engines._broyden` (the Newton's update, on float lists) against what
    Broyden's update is defined by, independently of its code: the new J maps the step dz
    onto the residual's change df (the secant condition) and equals the old J on every
    direction orthogonal to dz (the least change). Random 6 x 6 systems at the scales of a
    trim's (J entries 1e-3..1e3, steps 1e-8..1e-1); tolerances 1e-9 of the terms' size
    (round-off of six products). A zero step leaves J as it was (bit for bit). An update
    whose outer product is transposed (dz corr^T instead of corr dz^T) fails the same
    secant check."""
    from wind_factory.trim import jsbsim_engines as je
    rng = np.random.default_rng(23)
    for _ in range(50):
        J = rng.standard_normal((6, 6)) * 10.0 ** rng.uniform(-3, 3, (6, 6))
        z = rng.standard_normal(6).tolist()
        dz = rng.standard_normal(6) * 10.0 ** rng.uniform(-8, -1)
        znew = (np.array(z) + dz).tolist()
        dz = np.subtract(znew, z)   # the step as floats hold it
        f = rng.standard_normal(6).tolist()
        fnew = (np.array(f) + rng.standard_normal(6) * 1e-2).tolist()
        df = np.subtract(fnew, f)
        Jn = je._broyden(J, z, znew, f, fnew)
        scale = np.abs(J) @ np.abs(dz) + np.abs(df)
        assert np.all(np.abs(Jn @ dz - df) <= 1e-9 * scale)
        v = rng.standard_normal(6)
        v -= (v @ dz) / (dz @ dz) * dz   # orthogonal to the step
        assert np.all(np.abs((Jn - J) @ v) <= 1e-9 * (np.abs(Jn) + np.abs(J)) @ np.abs(v))
        wrong = J + np.outer(dz, (df - J @ dz) / (dz @ dz))
        assert not np.all(np.abs(wrong @ dz - df) <= 1e-9 * scale)
    assert je._broyden(J, z, z, f, fnew) is J
