"""The fast trims' pieces against independent references (issue 15).

- The in-house analytic Jacobian (`wind_factory.trim.jacobian`) against central differences
  of the in-house residual itself. Tolerance 1e-7 of the largest entry: central differences
  with h = 1e-6 carry ~h^2 (1e-12) of truncation and ~1e-16 / 1e-6 of round-off relative
  to the residual's scale; a wrong sign or a missing term is O(1e-3..1).
- The lagged Jacobian (alpha-dot and beta-dot in the forces, as JSBSim computes them)
  against central differences of JSBSim's own settled accelerations at the paper level,
  where the in-house model is JSBSim's physics: at trimmed states (where the left-out
  term, of the order of the residual, vanishes) to 1e-5 of the largest entry (the
  differences of JSBSim's settled state, ~1e-12 noise over h = 1e-6). The unlagged
  Jacobian fails that tolerance (a few % off): the check can fail.
- The root-finder's residual after run_ic and ONE frozen pass (`state.Frozen.one_pass`)
  equals the settled residual at every converged trim to round-off (1e-13 m/s^2, rad/s^2;
  measured 3e-15), both levels: the pass changes nothing more there.
- The single-spec in-house root (analytic Jacobian) and the batched one (finite
  differences) agree on every trim to 1e-9 (both solve to 1e-11 of scaled residual: the
  throttle then to ~1e-11 g m / T_max = 1.5e-11, the angles and deflections alike).

Run: .venv/bin/python -m pytest tests/test_trim_jacobian.py -q   (~3 s)
"""

from __future__ import annotations

import numpy as np
import pytest

from wind_factory.jsbsim import fdmexec
from wind_factory.model import atmosphere
from wind_factory.model.airframe import load_airframe
from wind_factory.trim import equations as eq
from wind_factory.trim import jacobian as jac
from wind_factory.trim import make_solver
from wind_factory.trim.crosscheck import crosscheck_specs
from wind_factory.trim.inhouse import InhouseSolver


def _row_jacobian(af, sa, i, z, *, lagged=False, rho=None):
    return np.array(jac.jacobian_row(
        af, crab=bool(sa.crab[i]), z=z, v_ground_ned=sa.v_ground_ned_mps[i], wind_ned=sa.wind_ned_mps[i],
        altitude_m=float(sa.altitude_m[i]), rho_kgpm3=float(sa.rho_kgpm3[i] if rho is None else rho),
        track_rad=float(sa.track_rad[i]), lagged=lagged), dtype=float)


def _central_jacobian(solver, sa, z, idx, h=1e-6):
    """Central differences (step h) of the in-house residual in each of the 6 unknowns: the
    independent reference of the analytic Jacobian (truncation error ~h^2, round-off ~eps/h)."""
    Jn = np.empty((len(idx), 6, 6))
    for j in range(6):
        zp, zm = z.copy(), z.copy()
        zp[:, j] += h
        zm[:, j] -= h
        Jn[:, :, j] = (solver._residual(sa, zp, idx) - solver._residual(sa, zm, idx)) / (2 * h)
    return Jn


def test_analytic_jacobian_matches_central_differences_of_the_residual():
    solver = InhouseSolver(method="batched")
    specs = crosscheck_specs(300, seed=2)
    sa = eq.SpecArrays.from_specs(specs, atmosphere.density_kgpm3)
    idx = np.nonzero(np.isfinite(sa.ground_speed_mps))[0]
    assert sa.crab[idx].any() and (~sa.crab[idx]).any()
    z = eq.initial_guess(solver.airframe, sa, sa.rho_kgpm3)[idx]
    z = z + np.random.default_rng(0).normal(0.0, 0.03, z.shape)   # off the trims too
    Ja = jac.jacobian_batch(solver.airframe, sa, z, idx)
    Jn = _central_jacobian(solver, sa, z, idx)
    scale = np.abs(Jn).max(axis=(1, 2))[:, None, None]
    assert np.max(np.abs(Ja - Jn) / scale) < 1e-7
    # one spec on Python floats: the same expressions
    for k in range(0, len(idx), 17):
        Jr = _row_jacobian(solver.airframe, sa, idx[k], z[k].tolist())
        np.testing.assert_allclose(Jr, Ja[k], rtol=0, atol=1e-12 * scale[k, 0, 0])


@pytest.fixture(scope="module")
def paper_trims():
    solver = make_solver(backend="jsbsim", fidelity="paper", method="root")
    out = [(s, solver.unknowns(r)) for s in crosscheck_specs(12, seed=4) if (r := solver.solve(s)).converged]
    assert len(out) >= 6
    return solver, out


def test_lagged_jacobian_is_jsbsims_at_trims_and_the_unlagged_one_is_not(paper_trims):
    solver, trims = paper_trims
    af = load_airframe("maraal")
    h = 1e-6
    worst_lagged = worst_plain = 0.0
    for spec, z in trims[:4]:
        sa = eq.SpecArrays.from_specs([spec], atmosphere.density_kgpm3)
        rho = solver.air_and_airframe(spec)[0]          # JSBSim's density at the altitude
        Jn = np.empty((6, 6))
        for j in range(6):
            zp, zm = z.copy(), z.copy()
            zp[j] += h
            zm[j] -= h
            Jn[:, j] = (solver._accelerations(spec, sa, zp) - solver._accelerations(spec, sa, zm)) / (
                2 * h * eq.RESIDUAL_SCALE)
        scale = np.abs(Jn).max()
        worst_lagged = max(worst_lagged,
                           np.abs(_row_jacobian(af, sa, 0, z.tolist(), lagged=True, rho=rho) - Jn).max()
                           / scale)
        worst_plain = max(worst_plain,
                          np.abs(_row_jacobian(af, sa, 0, z.tolist(), rho=rho) - Jn).max() / scale)
    assert worst_lagged < 1e-5
    assert worst_plain > 1e-3


@pytest.mark.parametrize("fidelity", ["paper", "full"])
def test_one_frozen_pass_after_run_ic_is_the_settled_residual_at_every_trim(fidelity):
    solver = make_solver(backend="jsbsim", fidelity=fidelity, method="root")
    n = 0
    for spec in crosscheck_specs(30, seed=7):
        r = solver.solve(spec)
        if not r.converged:
            continue
        sa = eq.SpecArrays.from_specs([spec])
        state = solver._state(spec, sa.v_ground_ned_mps[0].tolist(), solver.unknowns(r))
        one = np.array(solver.fast_path.frozen.one_pass(state, canonical=True))
        with fdmexec.suspended(solver.fdm):
            passes = solver.fast_path.frozen.settle()
            settled = np.array(solver.fast_path.frozen.read_accelerations())
        assert passes >= 2                       # the settled value took passes of its own
        assert np.max(np.abs(one - settled)) < 1e-13
        n += 1
    assert n >= 20


def test_single_spec_root_agrees_with_the_batched_root():
    specs = crosscheck_specs(200, seed=9)
    one = InhouseSolver(method="root").solve_many(specs)
    many = InhouseSolver(method="batched").solve_many(specs)
    assert [a.converged for a in one] == [b.converged for b in many]
    assert sum(a.converged for a in one) > 150
    for a, b in zip(one, many, strict=True):
        if a.converged:
            assert a.fail_reason is None and a.residual_max < 1e-9
            for k in ("theta_rad", "phi_rad", "psi_rad", "elevator_rad", "aileron_rad", "rudder_rad",
                      "throttle"):
                assert abs(getattr(a, k) - getattr(b, k)) < 1e-9, k


def test_a_fast_trim_depends_on_its_spec_alone():
    """The fast root-finder prepares a batch's specs at once (`jsbsim_fast.prepare`) and
    each trim starts from the canonical IC: a spec solved alone, in a batch, after others or
    in another order gives the same result bit for bit."""
    specs = crosscheck_specs(12, seed=11)
    solver = make_solver(backend="jsbsim", fidelity="full", method="root")
    key = lambda r: (r.converged, r.fail_reason, r.theta_rad, r.phi_rad, r.psi_rad, r.throttle,  # noqa: E731
                     r.elevator_cmd, r.aileron_cmd, r.rudder_cmd, r.residuals, r.iterations)
    batch = [key(r) for r in solver.solve_many(specs)]
    alone = [key(make_solver(backend="jsbsim", fidelity="full", method="root").solve(s)) for s in specs[:3]]
    reversed_ = [key(r) for r in solver.solve_many(specs[::-1])][::-1]
    assert batch[:3] == alone and batch == reversed_
    assert sum(b[0] for b in batch) >= 8


def test_analytic_jacobian_of_a_randomised_airframe():
    """A randomised airframe (`randomise.airframe_with`): a payload off the CG (moment arms of
    the aerodynamic force and of the thrust) and a thrust half linear, half propeller (the
    thrust family): the Jacobian still matches central differences (1e-7, as above), and the
    in-house root converges there as it does on the nominal airframe."""
    from wind_factory.jsbsim.properties import Declared, P
    from wind_factory.randomise.parameters import airframe_with
    solver = InhouseSolver(method="root")
    declared = lambda suffix: P.declared("maraal", suffix).name  # noqa: E731
    af = airframe_with(solver.airframe, {"payload/mass-kg": 2.0, "payload/x-m": 0.95, "payload/z-m": 0.08,
                                         declared(Declared.propeller_fraction): 0.5,
                                         declared(Declared.propeller_c): 1.0,
                                         declared(Declared.propeller_k_motor_mps): 50.0})
    assert any(af.aero_arm_b_m) and any(af.thrust_arm_b_m) and af.thrust.propeller_fraction == 0.5
    solver.airframe = af
    specs = crosscheck_specs(120, seed=5)
    sa = eq.SpecArrays.from_specs(specs, atmosphere.density_kgpm3)
    idx = np.nonzero(np.isfinite(sa.ground_speed_mps))[0]
    z = (eq.initial_guess(af, sa, sa.rho_kgpm3)[idx]
         + np.random.default_rng(1).normal(0.0, 0.03, (len(idx), 6)))
    Ja = jac.jacobian_batch(af, sa, z, idx)
    Jn = _central_jacobian(solver, sa, z, idx)
    assert np.max(np.abs(Ja - Jn) / np.abs(Jn).max(axis=(1, 2))[:, None, None]) < 1e-7
    res = solver.solve_many(specs)
    nominal = InhouseSolver(method="root").solve_many(specs)
    assert sum(r.converged for r in res) >= sum(r.converged for r in nominal) - 5
    assert all(r.residual_max < 1e-9 for r in res if r.converged)
