"""The fast JSBSim root-finder's warm starts (issue 23, `wind_factory.trim.jsbsim_fast.prepare`)
against independent references.

- The batched warm start (the in-house trims of a whole batch by `equations.bounded_newton`
  on `inhouse.residual_batch`) is the in-house trim: the row code's residual
  (`inhouse.residual_row`, scalar math, written separately) is below the warm start's
  tolerance there (WARM_TOL = 1e-8 of scaled residual), and the row solver (`inhouse.solve_row`,
  another Newton) finds the same unknowns to 1e-7: both stop inside the 1e-8 ball of the same
  root, |dz| <= 2 |J^-1| 1e-8 with |J^-1| of order 1 for Maraal (measured 6.5e-9). And a spec's
  warm start and Jacobian are the same bits in any batch (alone, reversed).
- The lagged Newton Jacobian computed for the batch (`jacobian.jacobian_batch(lagged=True)`)
  is the row one (`jacobian_row(lagged=True)`, the one checked against JSBSim in
  tests/test_trim_jacobian.py) to 1e-12 of its largest entry (the same expressions on arrays).
- The warm start's thrust law is the level's: at the full level JSBSim's thrust at the warm
  start equals the in-house law's there to 1e-7 relative (the density differs by 1e-8,
  thrust.xml's slug conversion by 1.4e-8), so no throttle probes are needed; the paper law
  (T = throttle T_max) is off by > 1 %: the check can fail.
- JSBSim's rotating WGS84 Earth (J2 gravity, centrifugal and Coriolis accelerations,
  `model.earth`), which the in-house model lacks, is most of the full level's residual at the
  warm start (~3e-4 of scaled residual): the step it asks for (`jsbsim_fast.earth_step`)
  brings JSBSim's own residual at the start below half of that at the in-house trim in every
  row (measured 0.03-0.28 of it, mean 0.14, on 16 specs; the rest is the one-frame lags and
  the constants' rounding), and to a quarter on average. At the paper level JSBSim flies the
  in-house model's planet: no step there.
- Randomised airframes (`TrimSpec.params`) warm-started from their own airframe take <= 4
  Newton iterations a trim on average (the issue's goal; measured 2.08 on these 40 specs,
  nominal specs 2.0), and more than 8 when the nominal airframe's warm start and Jacobian are
  used instead (measured 12.4 on the same specs; 12.5 before issue 23): the check fails with
  the nominal warm start.

Run: .venv/bin/python -m pytest tests/test_trim_fast_warm.py -q   (~3 s)
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from wind_factory.model.airframe import load_airframe
from wind_factory.model.propulsion import thrust_N
from wind_factory.randomise.spec import load_randomise
from wind_factory.trim import inhouse, make_solver
from wind_factory.trim import jacobian as jac
from wind_factory.trim import jsbsim_fast as fast
from wind_factory.trim.crosscheck import crosscheck_specs

RANDOMISE = "aircraft/maraal/randomise.toml"


@pytest.fixture(scope="module")
def full():
    return make_solver(backend="jsbsim", fidelity="full", method="root")


def _finite(batch):
    return [i for i in range(len(batch.warm)) if np.isfinite(batch.sa.ground_speed_mps[i])]


def test_batched_warm_start_is_the_in_house_trim_in_any_batch(full):
    fp = full.fast_path
    specs = crosscheck_specs(60, seed=13)
    b = fast.prepare(fp, specs)
    rows = _finite(b)
    assert len(rows) >= 50 and b.sa.crab[rows].any() and (~b.sa.crab[rows]).any()
    for i in rows:
        assert max(abs(v) for v in inhouse.residual_row(fp.airframe, b.sa, b.warm[i], i)) < fast.WARM_TOL
        row = inhouse.solve_row(fp.airframe, b.sa, i, b.lo[i], b.hi[i], b.guess[i], tol=fast.WARM_TOL)
        assert row.converged[0]
        assert np.max(np.abs(np.array(b.warm[i]) - row.z[0])) < 1e-7
    alone = [fast.prepare(fp, [specs[i]]) for i in rows[:4]]
    assert [a.warm[0] for a in alone] == [b.warm[i] for i in rows[:4]]
    assert [a.jacobians[0] for a in alone] == [b.jacobians[i] for i in rows[:4]]
    rev = fast.prepare(fp, specs[::-1])
    assert rev.warm[::-1] == b.warm and rev.jacobians[::-1] == b.jacobians


def test_lagged_batched_jacobian_is_the_row_one(full):
    fp = full.fast_path
    b = fast.prepare(fp, crosscheck_specs(30, seed=14))
    rows = np.array(_finite(b))
    Jb = jac.jacobian_batch(fp.airframe, b.sa, np.array(b.warm)[rows], rows, lagged=True)
    for k, i in enumerate(rows.tolist()):
        Jr = np.array(fast._row_jacobian(fp.airframe, b.sa, i, b.warm[i]))
        np.testing.assert_allclose(Jb[k], Jr, rtol=0, atol=1e-12 * np.abs(Jr).max())
    # the lag changes the Jacobian (a few %): the comparison is not of two unlagged ones
    Ju = jac.jacobian_batch(fp.airframe, b.sa, np.array(b.warm)[rows], rows)
    assert np.max(np.abs(Ju - Jb)) > 1e-3 * np.abs(Jb).max()


def test_warm_start_thrust_is_jsbsims_at_the_full_level(full):
    fp = full.fast_path
    paper = load_airframe("maraal", fidelity="paper")
    assert fp.airframe.thrust != paper.thrust and fp.airframe.thrust.propeller_fraction == 1.0
    specs = crosscheck_specs(8, seed=15)
    b = fast.prepare(fp, specs)
    rows = _finite(b)
    assert len(rows) >= 6
    for i in rows:
        z = b.warm[i]
        fast.evaluate_one_pass(fp, specs[i], b.v_ground_ned[i], z, canonical=True)
        T = fp.frozen.thrust()
        V, rho = specs[i].airspeed_mps, float(b.sa.rho_kgpm3[i])
        assert abs(T - float(thrust_N(fp.airframe, z[5], V, rho))) <= fast.THRUST_RTOL * abs(T)
        assert abs(T - float(thrust_N(paper, z[5], V, rho))) > 1e-2 * abs(T)


def test_earth_step_removes_most_of_the_full_levels_residual_at_the_warm_start(full):
    fp = full.fast_path
    assert fp.rotating_earth
    specs = crosscheck_specs(16, seed=17)
    b = fast.prepare(fp, specs)
    rows = _finite(b)
    assert len(rows) >= 12
    inv = np.array(fast._INV_SCALE)

    def residual(i, z):
        acc = fast.evaluate_one_pass(fp, specs[i], b.v_ground_ned[i], z, canonical=True)
        return np.abs(np.array(acc) * inv)

    ratio = np.array([residual(i, b.start[i]).max() / residual(i, b.warm[i]).max() for i in rows])
    assert np.all(ratio < 0.5) and ratio.mean() < 0.25, ratio
    paper = make_solver(backend="jsbsim", fidelity="paper", method="root").fast_path
    assert not paper.rotating_earth
    bp = fast.prepare(paper, specs)
    assert bp.start == bp.warm


def _randomised_sideslip(n):
    rs = load_randomise(RANDOMISE, load_airframe("maraal", fidelity="full"))
    sides = [s for s in crosscheck_specs(3 * n, seed=16) if s.lateral == "sideslip"][:n]
    return [replace(s, params=rs.draw(0, i)) for i, s in enumerate(sides)]


def _mean_iterations(solver, specs):
    res = [r for b0 in range(0, len(specs), 25) for r in solver.solve_many(specs[b0:b0 + 25])]
    return np.mean([r.iterations for r in res]), sum(r.converged for r in res)


def test_randomised_specs_warm_start_from_their_own_airframe(full, monkeypatch):
    specs = _randomised_sideslip(40)
    assert all(s.params for s in specs)
    own, n_own = _mean_iterations(full, specs)
    assert own <= 4.0 and n_own >= 34
    monkeypatch.setattr(fast, "own_airframe", lambda airframe, params: airframe)
    nominal, n_nominal = _mean_iterations(full, specs)
    assert nominal > 8.0, nominal
