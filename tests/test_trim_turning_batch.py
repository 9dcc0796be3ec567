"""Turning trims in batches (issue 23, `wind_factory.trim.turning_jsbsim.prepare`), against
independent references.

- A turn row is the same bit for bit whether its spec is solved alone (`solve`), in a block
  (`solve_many`, mixed with straight specs) or in the block reversed: every field of the
  result but the solve time; on JSBSim and in-house (`turning.solve_inhouse_many`). The
  check can fail: the same spec from a start 1e-9 rad off in alpha (still converged) gives
  a row that differs.
- The batched in-house turn trim (`turning.solve_rows`, numpy on arrays) is the row one
  (`turning.solve_row`, Python floats, `equations.newton_one`, written separately): the same
  unknowns to 1e-12 relative (the two libraries' transcendental functions may differ in the
  last bit, which Newton passes on: measured 7e-15) and the same iterations.
- The Newton Jacobian of JSBSim's residual (`turning.newton_jacobians`: the in-house Jacobian
  with alpha-dot and beta-dot fed back from the accelerations) is JSBSim's own, forward
  differences of the 4-pass residual at the paper level (the in-house model's physics), at
  a converged turn: every column to 1e-6 relative (measured 1.6e-7 on the bank column,
  <= 3e-9 on the others; forward differences of 1e-7 carry ~1e-7 of truncation). Without
  the feedback the alpha column is off by > 1e-2 (measured 0.16): the check can fail.
- The inner loop's turn state and target (`turning_jsbsim._values`, floats) are
  `turning.turn_state`'s bit for bit (30 sampled specs at random unknowns).
- With that Jacobian a turn takes <= 3.5 JSBSim evaluations on average (20 sampled turns,
  full level; measured 3.02 on 200 bench_turning turns, 4.65 before issue 23's batching).

Run: .venv/bin/python -m pytest tests/test_trim_turning_batch.py -q   (~2 s)
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from wind_factory.factory.sampling import SamplingConfig, sample_specs
from wind_factory.jsbsim.properties import P
from wind_factory.trim import make_solver, turning, turning_jsbsim
from wind_factory.trim.jsbsim_fast import WARM_TOL
from wind_factory.trim.jsbsim_trim import JSBSIM_ACC_TOL, KINEMATIC_TOL, WIND_TOL_MPS

TURNS = SamplingConfig(lateral="coordinated", turn_rate_range_degps=(-25.0, 25.0), track_mode="uniform",
                       wind_h_max_mps=8.0)
STRAIGHT = SamplingConfig(track_mode="uniform", wind_h_max_mps=8.0)
TOLERANCES = (JSBSIM_ACC_TOL, KINEMATIC_TOL, WIND_TOL_MPS)


@pytest.fixture(scope="module")
def full():
    return make_solver(backend="jsbsim", fidelity="full")


@pytest.fixture(scope="module")
def paper():
    return make_solver(backend="jsbsim", fidelity="paper")


def _fields(r) -> dict:
    """Every field of a result but its solve time (NaN compared as equal by its bits)."""
    out = {}
    for f in dataclasses.fields(r):
        if f.name != "solve_time_s":
            v = getattr(r, f.name)
            out[f.name] = repr(v) if isinstance(v, float) else v
    return out


def test_a_turn_row_is_the_same_alone_and_in_any_block(full):
    turns = sample_specs(TURNS, 3, range(8))
    straight = sample_specs(STRAIGHT, 3, range(3))
    block = [turns[0], straight[0], *turns[1:5], straight[1], *turns[5:], straight[2]]
    rows = full.solve_many(block)
    back = full.solve_many(block[::-1])[::-1]
    assert sum(r.converged for r in rows) >= 10
    for spec, r, b in zip(block, rows, back, strict=True):
        alone = full.solve(spec)
        assert _fields(r) == _fields(alone), spec
        assert _fields(b) == _fields(alone), spec


@pytest.mark.parametrize("method", ["root", "batched"])
def test_an_inhouse_turn_row_is_the_same_alone_and_in_any_block(method):
    solver = make_solver(backend="inhouse", method=method)
    block = [*sample_specs(TURNS, 8, range(6)), *sample_specs(STRAIGHT, 8, range(2))]
    rows = solver.solve_many(block)
    back = solver.solve_many(block[::-1])[::-1]
    assert sum(r.converged for r in rows) >= 6
    for spec, r, b in zip(block, rows, back, strict=True):
        alone = solver.solve(spec)
        assert _fields(r) == _fields(alone) == _fields(b), spec


def test_a_perturbed_start_gives_a_different_row(full):
    """What the equality above would see if a row depended on its batch: the turn's start
    moved by 1e-9 rad of alpha (within the warm start's tolerance) leaves a converged row
    that is not the same bits."""
    spec = sample_specs(TURNS, 3, range(1))[0]
    ref = full.solve(spec)
    batch = turning_jsbsim.prepare(full.fast_path, [spec])
    again = turning_jsbsim.solve_prepared(full, spec, batch, 0, TOLERANCES)
    assert _fields(again) == _fields(ref)
    batch.start[0][0] += 1e-9
    moved = turning_jsbsim.solve_prepared(full, spec, batch, 0, TOLERANCES)
    assert ref.converged and moved.converged
    assert _fields(moved) != _fields(ref)


def test_batched_inhouse_turn_trim_is_the_row_one(full):
    af = full.fast_path.airframe
    specs = sample_specs(TURNS, 4, range(40))
    ta = turning.TurnArrays.from_specs(specs)
    nr = turning.solve_rows(af, ta, tol=WARM_TOL)
    assert nr.converged.all()
    for i, s in enumerate(specs):
        row = turning.solve_row(af, s, float(ta.rho_kgpm3[i]), tol=WARM_TOL)
        np.testing.assert_allclose(nr.z[i], row.z[0], rtol=1e-12, atol=1e-15)
        assert nr.iterations[i] == row.iterations[0]


def _jsbsim_residual(solver, spec, z, passes=turning_jsbsim.PASSES):
    fz = solver.fast_path.frozen
    fdm = fz.fdm
    head, uvw, pqr, surfaces, throttle, target = turning_jsbsim._values(spec, solver.limits)(z)
    fz.start_values(head, uvw, pqr, surfaces, throttle, spec.wind_ned_mps, spec.params, canonical=False)
    fdm.suspend_integration()
    fdm.set_trim_status(True)
    for _ in range(passes):
        fdm.run()
    acc = fz.read_accelerations()
    fdm.set_trim_status(False)
    fdm.resume_integration()
    return np.array([(a - t) / k for a, t, k in zip(acc, target, [9.80665] * 3 + [1.0] * 3, strict=True)])


def test_lag_fed_back_jacobian_is_jsbsims(paper):
    spec = sample_specs(TURNS, 0, range(2))[1]
    r = paper.solve(spec)
    assert r.converged
    lim = paper.limits
    z = np.array([r.alpha_rad, r.phi_rad, r.elevator_cmd * lim[0], r.aileron_cmd * lim[1],
                  r.rudder_cmd * lim[2], r.throttle])
    h = 1e-7
    f0 = _jsbsim_residual(paper, spec, z)
    J_jsb = np.stack([(_jsbsim_residual(paper, spec, z + h * e) - f0) / h for e in np.eye(6)], -1)
    af = paper.fast_path.airframe
    ta = turning.TurnArrays.from_specs([spec])
    rho = paper.fast_path.frozen.get(P.rho)
    ta = dataclasses.replace(ta, rho_kgpm3=np.array([rho]))    # JSBSim's density (1e-8 off US76)
    idx = np.array([0])
    J, J_lag = turning.newton_jacobians(af, ta, z[None], idx, turning.residual_batch(af, ta, z[None], idx))
    J_lag = J_lag[0]

    def column_error(Jm):
        return np.linalg.norm(Jm - J_jsb, axis=0) / np.linalg.norm(J_jsb, axis=0)

    assert np.all(column_error(J_lag) <= 1e-6), column_error(J_lag)
    assert column_error(J[0])[0] > 1e-2


def test_turns_take_about_as_many_jsbsim_evaluations_as_straight_trims(full):
    specs = sample_specs(TURNS, 6, range(20))
    before = dict(full.fast_path.counts)
    res = full.solve_many(specs)
    trims = full.fast_path.counts["trims"] - before["trims"]
    evaluations = full.fast_path.counts["evaluations"] - before["evaluations"]
    assert trims == 20 and all(r.converged for r in res)
    assert evaluations / trims <= 3.5


def test_the_jsbsim_loops_turn_values_are_turn_states():
    """`turning_jsbsim._values` (the inner loop's state and target, written out on floats with
    what depends on the spec alone computed once) is `turning.turn_state` bit for bit."""
    specs = sample_specs(TURNS, 7, range(30))
    rng = np.random.default_rng(7)
    limits = (0.4, 0.35, 0.3)
    for s in specs:
        z = [float(rng.uniform(-0.2, 0.3)), float(rng.uniform(-1.0, 1.0)),
             *rng.uniform(-0.3, 0.3, 3).tolist(), float(rng.uniform(0, 1))]
        head, uvw, pqr, surfaces, throttle, target = turning_jsbsim._values(s, limits)(z)
        st = turning.turn_state(s, z[0], z[1])
        assert head == (s.latitude_deg, s.longitude_deg, s.altitude_m, st.phi, st.theta, st.psi)
        assert uvw == (st.u, st.v, st.w) and pqr == (st.p, st.q, st.r) and target == st.target
        assert surfaces == tuple(a / b for a, b in zip(z[2:5], limits, strict=True)) and throttle == z[5]
