"""The fast JSBSim root-finder's warm start for one spec on Python floats (issue 23,
`wind_factory.trim.one_spec`) is its row of the batched warm start, bit for bit.

The reference is the batched numpy path (`jsbsim_fast.prepare` on a batch: `equations.
bounded_newton` on `inhouse.residual_batch` with `jacobian.jacobian_batch`, `SpecArrays.
from_specs`, `equations.initial_guess`), the code the datasets are built by; the twins are
written against it, and every comparison is exact (the bytes of the float64 values):

- each twin on thousands of rows (random unknowns about the initial guess, both lateral
  modes, the fast path's airframe, a randomised one with moment arms and a half-propeller
  thrust law and the paper level's, some specs with wind stronger than the airspeed);
- `JSBSimSolver.solve()` one spec at a time against one `solve_many()` of the same specs,
  every field of every result, on 200 specs of each lateral mode and 200 randomised ones
  (`aircraft/maraal/randomise.toml`) at the full level (the one-spec path then runs every
  twin: the spec arrays, the guess, the Newton, the lagged Jacobian, the earth step), 60 at
  the paper level (the linear thrust law, no earth step), and
  that solve() really takes the twin (the batched functions made to raise);
- the checks can fail: with ``math.atan2`` (the C library's, off numpy's in the last bit on
  ~3 % of values) in place of numpy's in `scalar.TWIN`, the probe `one_spec.agrees` (which
  `prepare` asks before it takes the twins) says so, the residual twin differs from the
  batch on some rows (measured 17 of 1484), the Jacobians on 14, and solve() from
  solve_many() on some trims (2 of 200: a last-bit change mostly vanishes in a converging
  Newton);
- where a twin raises (Python raises on a division by 0 where numpy gives inf), or where the
  probe fails, `prepare` takes the batched path for that spec: the same warm start.

Run: .venv/bin/python -m pytest tests/test_trim_one_spec.py -q   (~5 s)
"""

from __future__ import annotations

import math
from dataclasses import fields, replace

import numpy as np
import pytest
from trim_helpers import result_key as _key
from trim_helpers import value_bits as _bits

from wind_factory.factory.sampling import SamplingConfig, sample_specs
from wind_factory.model import atmosphere, scalar
from wind_factory.model.airframe import load_airframe
from wind_factory.randomise.spec import load_randomise
from wind_factory.trim import equations as eq
from wind_factory.trim import inhouse, make_solver, one_spec
from wind_factory.trim import jacobian as jac
from wind_factory.trim import jsbsim_fast as fast

RANDOMISE = "aircraft/maraal/randomise.toml"


def _specs(n: int, seed: int) -> list:
    """n specs of the default sampling, half sideslip, half crab, a few with a wind stronger
    than the airspeed (no ground velocity: NaN rows)."""
    specs = sample_specs(SamplingConfig(), seed, range(n))
    out = [replace(s, lateral="crab" if i % 2 else "sideslip") for i, s in enumerate(specs)]
    for i in range(0, n, 97):
        w, track = -3.0 * out[i].airspeed_mps, out[i].track_rad
        out[i] = replace(out[i], wind_ned_mps=(w * math.cos(track), w * math.sin(track), 0.0))
    return out


@pytest.fixture(scope="module")
def full():
    return make_solver(backend="jsbsim", fidelity="full", method="root")


def _airframes(full):
    """The fast path's airframe (the full level's propeller thrust), one with moment arms and
    a half-propeller thrust law, and the paper level's (linear thrust)."""
    from wind_factory.jsbsim.properties import Declared, P
    from wind_factory.randomise.parameters import airframe_with
    af = full.fast_path.airframe
    declared = lambda suffix: P.declared("maraal", suffix).name  # noqa: E731
    other = airframe_with(af, {"payload/mass-kg": 2.0, "payload/x-m": 0.95, "payload/z-m": 0.08,
                               declared(Declared.propeller_fraction): 0.5})
    assert any(other.aero_arm_b_m) and other.thrust.propeller_fraction == 0.5
    paper = load_airframe("maraal", fidelity="paper")
    assert af.thrust.propeller_fraction == 1.0 and paper.thrust.propeller_fraction == 0.0
    return af, other, paper


def _twin_mismatches(af, specs, seed):
    """Rows where a twin differs from the batch: (spec arrays, guess, residual, Jacobian,
    lagged Jacobian) counts, over the specs and random unknowns about their guesses."""
    sa = eq.SpecArrays.from_specs(specs, atmosphere.density_kgpm3)
    guess = eq.initial_guess(af, sa, sa.rho_kgpm3)
    bad = [0, 0, 0, 0, 0]
    for i, s in enumerate(specs):
        one = one_spec.spec_arrays(s, atmosphere.density_kgpm3)
        bad[0] += any(_bits(getattr(one, f.name)) != _bits(getattr(sa, f.name)[i:i + 1])
                      for f in fields(eq.SpecArrays))
        bad[1] += _bits(one_spec.initial_guess(af, sa, i)) != _bits(guess[i])
    idx = np.nonzero(np.isfinite(sa.ground_speed_mps))[0]
    z = guess[idx] + np.random.default_rng(seed).normal(0.0, 0.05, (len(idx), 6))
    res = inhouse.residual_batch(af, sa, z, idx)
    J, JL = jac.jacobian_batch(af, sa, z, idx), jac.jacobian_batch(af, sa, z, idx, lagged=True)
    for k, i in enumerate(idx.tolist()):
        row, zk = one_spec.spec_row(af, sa, i), z[k].tolist()
        bad[2] += _bits(inhouse.residual_one(af, row, zk)) != _bits(res[k])
        bad[3] += _bits(jac.jacobian_one(af, row, zk)) != _bits(J[k])
        bad[4] += _bits(jac.jacobian_one(af, row, zk, lagged=True)) != _bits(JL[k])
    return bad, len(idx)


def test_each_twin_is_its_batch_bit_for_bit(full):
    assert one_spec.agrees()     # (the probe `prepare` asks before it takes the twins)
    for af, seed, n_specs in zip(_airframes(full), (1, 2, 8), (1500, 1500, 500), strict=True):
        bad, n = _twin_mismatches(af, _specs(n_specs, seed), seed)
        assert n > 0.95 * n_specs and bad == [0, 0, 0, 0, 0], bad


def test_the_twin_check_fails_with_math_atan2(full, monkeypatch):
    monkeypatch.setattr(scalar.TWIN, "atan2", math.atan2)
    bad, _ = _twin_mismatches(full.fast_path.airframe, _specs(1500, 3), 3)
    assert bad[2] > 0 and bad[3] > 0, bad      # (the guess and spec arrays use no atan2 of TWIN)
    assert not one_spec.agrees.__wrapped__()   # (the probe sees it: `prepare` would not use the twins)


def _solve_mismatches(solver, specs):
    many = solver.solve_many(specs)
    bad = sum(_key(solver.solve(s)) != _key(m) for s, m in zip(specs, many, strict=True))
    return bad, sum(m.converged for m in many)


def _randomised(n):
    rs = load_randomise(RANDOMISE, load_airframe("maraal", fidelity="full"))
    return [replace(s, params=rs.draw(0, i)) for i, s in enumerate(_specs(n, 5))]


def test_solve_is_solve_many_bit_for_bit(full):
    specs = _specs(400, 4)
    for lateral in ("sideslip", "crab"):     # (measured 197 and 198 converged of 200)
        bad, conv = _solve_mismatches(full, [s for s in specs if s.lateral == lateral])
        assert bad == 0 and conv >= 185, (lateral, bad, conv)
    bad, conv = _solve_mismatches(full, _randomised(200))
    assert bad == 0 and conv >= 180, (bad, conv)      # (measured 191)
    paper = make_solver(backend="jsbsim", fidelity="paper", method="root")    # (no earth step)
    bad, conv = _solve_mismatches(paper, specs[:60])
    assert bad == 0 and conv >= 45, (bad, conv)      # (measured 51 converged)


def test_the_solve_check_fails_with_math_atan2(full, monkeypatch):
    specs = _specs(200, 6)
    monkeypatch.setattr(scalar.TWIN, "atan2", math.atan2)
    bad, _ = _solve_mismatches(full, specs)
    assert bad > 0


def test_one_spec_takes_the_twin_and_falls_back_to_the_batch(full, monkeypatch):
    fp = full.fast_path
    specs = _specs(12, 7)[1:11]
    batch = fast.prepare(fp, specs)

    def raises(*args, **kwargs):
        raise AssertionError("the batched path ran")

    with monkeypatch.context() as m:    # the twin alone: no batched residual, Jacobian or guess
        m.setattr(inhouse, "residual_batch", raises)
        m.setattr(jac, "jacobian_batch", raises)
        m.setattr(eq, "initial_guess", raises)
        alone = [fast.prepare(fp, [s]) for s in specs]
        five = fast.prepare(fp, specs[:5])      # (a small batch: one by one too, `ONE_BY_ONE`)
    with monkeypatch.context() as m:    # a twin that raises: the batched path, the same bits

        def divide(*args):
            raise ZeroDivisionError

        m.setattr(inhouse, "residual_one", divide)
        m.setattr(one_spec, "initial_guess", divide)
        fallback = [fast.prepare(fp, [s]) for s in specs]
        m.setattr(one_spec, "agrees", lambda: False)     # (a numpy whose functions differ: batched)
        fallback += [fast.prepare(fp, [s]) for s in specs]
    assert fast.ONE_BY_ONE < len(specs) <= 2 * fast.ONE_BY_ONE    # (``batch`` is batched)
    n = len(specs)
    pairs = [(b, 0, i % n) for i, b in enumerate(alone + fallback)]
    for b, j, i in pairs + [(five, i, i) for i in range(5)]:
        assert [_bits(v) for v in (b.warm[j], b.jacobians[j], b.start[j], b.guess[j])] == \
            [_bits(v) for v in (batch.warm[i], batch.jacobians[i], batch.start[i], batch.guess[i])]
