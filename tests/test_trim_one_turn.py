"""Turn trims of one spec on Python floats (issue 23, `wind_factory.trim.one_turn`) are their
rows of the batched turn trims, bit for bit.

The reference is the batched numpy path (`turning.turn_states`, `residual_batch`,
`fd_jacobians`, `newton_jacobians`, `solve_rows`, `turning_jsbsim.earth_starts`), the code
blocks of turns are solved by; the twins are written against it, and every comparison is
exact (the bytes of the float64 values):

- each twin on a few thousand random turn states (the factory's turn sampling, turn rates to
  +-25 deg/s, winds to 8 m/s, random unknowns about the turn's guess), on the full level's
  warm-start airframe, the paper level's (a spherical planet's g) and a randomised one with
  moment arms and a half-propeller thrust law; the Newton twin on a few hundred specs;
- `solve()` one turn at a time and a batch of 3 against one `solve_many()` of the same turns
  (batched: above `one_turn.ONE_BY_ONE` and `turning_jsbsim.ONE_BY_ONE`), every field of
  every result, JSBSim full level and in-house; that `solve()` and a batch of 3 really take
  the twins (the batched functions made to raise), and that where a twin raises, or where
  `one_turn.agrees` does not hold, the batched path gives the same row;
- the checks can fail: ``math``'s atan2, asin or hypot in a twin (each differs from numpy's
  in the last bit on some values), or g by Python's ``** 2`` (C's pow, not numpy's ``x * x``),
  make some rows differ, and ``math.asin`` some solve() results.

Run: .venv/bin/python -m pytest tests/test_trim_one_turn.py -q   (~10 s)
"""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np
import pytest
from trim_helpers import result_key as _key
from trim_helpers import value_bits as _bits

from wind_factory.factory.sampling import SamplingConfig, sample_specs
from wind_factory.jsbsim.properties import Declared, P
from wind_factory.model import scalar
from wind_factory.model.airframe import ControlLimits
from wind_factory.randomise.parameters import airframe_with
from wind_factory.trim import make_solver, one_turn, turning, turning_jsbsim
from wind_factory.trim.jsbsim_fast import WARM_TOL

TURNS = SamplingConfig(lateral="coordinated", turn_rate_range_degps=(-25.0, 25.0), track_mode="uniform",
                       wind_h_max_mps=8.0)


@pytest.fixture(scope="module")
def full():
    return make_solver(backend="jsbsim", fidelity="full", method="root")


@pytest.fixture(scope="module")
def airframes(full):
    """The full level's warm-start airframe, the paper level's (a planet), and one with moment
    arms and a half-propeller thrust law."""
    af = full.fast_path.airframe
    declared = P.declared("maraal", Declared.propeller_fraction).name
    other = airframe_with(af, {"payload/mass-kg": 2.0, "payload/x-m": 0.95, "payload/z-m": 0.08,
                               declared: 0.5})
    assert any(other.aero_arm_b_m) and other.thrust.propeller_fraction == 0.5
    paper = make_solver(backend="inhouse", fidelity="paper").airframe
    assert paper.planet is not None
    return af, paper, other


def _states(af, n: int, seed: int):
    """n turn specs, their `TurnArrays`, random unknowns about their guesses and random
    lag-rate offsets."""
    specs = sample_specs(TURNS, seed, range(n))
    ta = turning.TurnArrays.from_specs(specs)
    rng = np.random.default_rng(seed)
    z = turning.initial_guesses(af, ta) + rng.normal(0.0, [0.05, 0.2, 0.05, 0.05, 0.05, 0.1], (n, 6))
    return specs, ta, z, rng.normal(0.0, 1e-3, (n, 2))


def _twin_mismatches(af, n: int, seed: int) -> dict:
    """Rows where a twin differs from its batch, by function (and the rows where one raised)."""
    specs, ta, z, lag = _states(af, n, seed)
    idx = np.arange(n)
    st = turning.turn_states(ta, z[:, 0], z[:, 1], idx)
    f = turning.residual_batch(af, ta, z, idx)
    f_lag = turning.residual_batch(af, ta, z, idx, (lag[:, 0], lag[:, 1]))
    J = turning.fd_jacobians(af, ta, z, idx, f)
    Jn, Js = turning.newton_jacobians(af, ta, z, idx, f)
    lo, hi = turning.bounds(ControlLimits(0.4, 0.35, 0.3))
    earth = turning_jsbsim.earth_starts(af, ta, specs, z, Jn, idx, lo, hi)
    _, hi_ih = turning.bounds(af.limits)
    guess = turning.initial_guesses(af, ta)
    names = ("row", "guess", "state", "residual", "lagged", "fd_jacobian", "newton_jacobians", "earth",
             "raised")
    bad = dict.fromkeys(names, 0)
    for i, s in enumerate(specs):
        zi = z[i].tolist()
        try:
            row = one_turn.turn_row(af, s)
            gam = ta.gamma_air_rad[i:i + 1]
            batch_row = (ta.airspeed_mps[i], ta.altitude_m[i], gam[0], np.cos(gam)[0], np.sin(gam)[0],
                         ta.heading_rad[i], ta.turn_rate_radps[i], *ta.wind_ned_mps[i], ta.rho_kgpm3[i],
                         ta.cos_psi[i], ta.sin_psi[i])
            one_row = (*(getattr(row, f.name) for f in fields(row)[:7]), *row.wind_ned_mps, row.rho_kgpm3,
                       row.cos_psi, row.sin_psi)
            bad["row"] += _bits(one_row) != _bits(batch_row)
            bad["guess"] += _bits(one_turn.initial_guess_one(af, row)) != _bits(guess[i])
            one = one_turn.turn_state_one(row, zi[0], zi[1])
            batch = (st.phi[i], st.theta[i], st.u[i], st.v[i], st.w[i], st.p[i], st.q[i], st.r[i],
                     *(t[i] for t in st.target), st.alphadot[i], st.betadot[i])
            bad["state"] += _bits((one.phi, one.theta, one.u, one.v, one.w, one.p, one.q, one.r, *one.target,
                                   one.alphadot, one.betadot)) != _bits(batch)
            fi = one_turn.residual_one(af, row, zi)
            bad["residual"] += _bits(fi) != _bits(f[i])
            lagged = one_turn.residual_one(af, row, zi, tuple(lag[i].tolist()))
            bad["lagged"] += _bits(lagged) != _bits(f_lag[i])
            bad["fd_jacobian"] += _bits(one_turn.fd_jacobian_one(af, row, zi, fi, hi_ih)) != _bits(J[i])
            a, b = one_turn.newton_jacobians_one(af, row, zi, fi, hi_ih)
            bad["newton_jacobians"] += (_bits(a), _bits(b)) != (_bits(Jn[i]), _bits(Js[i]))
            e = turning_jsbsim.earth_start_one(row, zi, a, float(s.latitude_deg), float(s.longitude_deg), lo,
                                               hi)
            bad["earth"] += _bits(e) != _bits(earth[i])
        except (ArithmeticError, ValueError):
            bad["raised"] += 1
    return bad


def _newton_mismatches(af, n: int, seed: int, tol: float) -> tuple[int, int]:
    specs = sample_specs(TURNS, seed, range(n))
    ta = turning.TurnArrays.from_specs(specs)
    guess = turning.initial_guesses(af, ta)
    nr = turning.solve_rows(af, ta, guess, tol=tol)
    lo, hi = turning.bounds(af.limits)
    bad = 0
    for i in range(n):
        row = one_turn.turn_row(af, specs[i])
        z, f, conv, iters, st = one_turn.solve_row_one(af, row, guess[i].tolist(), lo, hi, tol=tol)
        bad += _bits(st.theta) != _bits(one_turn.turn_state_one(row, z[0], z[1]).theta)
        bad += (_bits(z), _bits(f), conv, iters) != (_bits(nr.z[i]), _bits(nr.residual[i]), nr.converged[i],
                                                     nr.iterations[i])
    return bad, int(nr.converged.sum())


def test_each_turn_twin_is_its_batch_bit_for_bit(airframes):
    for af, seed in zip(airframes, (1, 2, 3), strict=True):
        bad = _twin_mismatches(af, 1200, seed)
        assert set(bad.values()) == {0}, bad


def test_the_turn_newton_twin_is_solve_rows_bit_for_bit(airframes):
    for af, seed, tol in zip(airframes, (4, 5, 6), (WARM_TOL, turning.TOL, turning.TOL), strict=True):
        bad, conv = _newton_mismatches(af, 150, seed, tol)
        assert bad == 0 and conv >= 140, (bad, conv)


@pytest.mark.parametrize("swap", ["atan2", "asin", "hypot", "pow"])
def test_the_twin_check_fails_with_maths_functions_or_pow(airframes, monkeypatch, swap):
    """Each departure from numpy's values changes some rows (a last bit of a state, hence
    of the residual), on the paper level's airframe (g of its planet). Measured, rows of
    1200 differing in any twin: atan2 6, asin 167, hypot 1, pow 2."""
    af = airframes[1]
    if swap == "atan2":
        monkeypatch.setattr(scalar.TWIN, "atan2", math.atan2)
    elif swap == "pow":
        monkeypatch.setattr(one_turn, "gravity_mps2", lambda a, h: [a.planet.GM_m3ps2 / (a.planet.radius_m
                                                                                        + float(h[0])) ** 2])
    else:
        monkeypatch.setattr(one_turn, swap, getattr(math, swap))
    bad = _twin_mismatches(af, 1200, 7)
    assert bad.pop("raised") == 0 and sum(bad.values()) > 0, bad


def _solve_mismatches(solver, specs) -> tuple[int, int]:
    many = solver.solve_many(specs)
    small = solver.solve_many(specs[:3])          # (a small batch: one by one too)
    bad = sum(_key(solver.solve(s)) != _key(m) for s, m in zip(specs, many, strict=True))
    bad += sum(_key(a) != _key(m) for a, m in zip(small, many[:3], strict=True))
    return bad, sum(m.converged for m in many)


def test_solve_is_solve_many_bit_for_bit(full):
    assert 3 <= turning_jsbsim.ONE_BY_ONE <= one_turn.ONE_BY_ONE < 60     # (3: `small` one by one)
    bad, conv = _solve_mismatches(full, sample_specs(TURNS, 8, range(60)))
    assert bad == 0 and conv >= 55, (bad, conv)
    bad, conv = _solve_mismatches(make_solver(backend="inhouse"), sample_specs(TURNS, 9, range(200)))
    assert bad == 0 and conv >= 170, (bad, conv)


def test_the_solve_check_fails_with_math_asin(full, monkeypatch):
    """``math.asin`` in the turn state's twin (theta's; numpy's differs on ~8 % of values)
    changes some solve() results (measured: in-house 44 of 200, JSBSim 14 of 60; ``math.atan2``
    changes none of 200 in-house trims: a last bit mostly vanishes in a converging Newton)."""
    monkeypatch.setattr(one_turn, "asin", math.asin)
    bad, _ = _solve_mismatches(make_solver(backend="inhouse"), sample_specs(TURNS, 10, range(200)))
    assert bad > 0
    bad, _ = _solve_mismatches(full, sample_specs(TURNS, 10, range(60)))
    assert bad > 0


def test_solve_takes_the_twins_and_falls_back_to_the_batch(full, monkeypatch):
    specs = sample_specs(TURNS, 11, range(12))
    inhouse = make_solver(backend="inhouse")
    ref = [_key(r) for r in full.solve_many(specs)] + [_key(r) for r in inhouse.solve_many(specs)]

    def raises(*args, **kwargs):
        raise AssertionError("the batched path ran")

    with monkeypatch.context() as m:      # the twins alone: no batched residual or Newton
        m.setattr(turning, "residual_batch", raises)
        m.setattr(turning, "solve_rows", raises)
        alone = [_key(full.solve(s)) for s in specs] + [_key(inhouse.solve(s)) for s in specs]
        three = [_key(r) for solver in (full, inhouse) for r in solver.solve_many(specs[:3])]
    with monkeypatch.context() as m:      # a twin that raises: the batched path, the same bits

        def divide(*args):
            raise ZeroDivisionError

        m.setattr(one_turn, "residual_one", divide)
        fallback = [_key(full.solve(s)) for s in specs] + [_key(inhouse.solve(s)) for s in specs]
    with monkeypatch.context() as m:      # functions that do not agree with numpy's: batched
        m.setattr(one_turn, "agrees", lambda: False)
        m.setattr(one_turn, "residual_one", divide)
        m.setattr(one_turn, "solve_row_one", divide)
        disagree = [_key(full.solve(s)) for s in specs] + [_key(inhouse.solve(s)) for s in specs]
    assert one_turn.agrees()
    assert alone == ref and fallback == ref and disagree == ref
    assert three == ref[:3] + ref[len(specs):len(specs) + 3]
