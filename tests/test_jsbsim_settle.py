"""`state.Frozen.settle` where the frozen passes end in a two-pass cycle instead of a repeat.

At some Maraal full-level trims the accelerations and the one-frame lags (alpha-dot,
beta-dot) alternate bit for bit between two values for ever (8 of the default build's
first 250 trims, measured), so `settle` used to run all its ``max_passes`` passes. It
now stops at the cycle and leaves the FDM as ``max_passes`` passes would: the cycle's
state of that parity. The reference here is independent of that shortcut: the same
imposed state, then exactly ``max_passes`` plain ``run()`` calls, compared bit for bit
(accelerations and lags). The other parity differs from it at every cycling trim, so a
settle that stopped one pass early or late would fail the comparison.
"""

from __future__ import annotations

from wind_factory.factory.config import BuildConfig
from wind_factory.factory.work import sample_specs
from wind_factory.jsbsim import fdmexec
from wind_factory.jsbsim.properties import P
from wind_factory.trim import equations as eq
from wind_factory.trim import make_solver

MAX_PASSES = 40   # `Frozen.settle`'s default


def _observed(fz):
    """What `settle` compares between passes: the accelerations and the two lags."""
    return fz.read_accelerations(), fz.get(P.alphadot), fz.get(P.betadot)


def test_settle_ends_a_two_pass_cycle_where_max_passes_would():
    job = BuildConfig(samples=250).resolve().job()
    specs = sample_specs(job.sampling, job.seed, list(range(120)))
    solver = make_solver(backend="jsbsim", fidelity="full", method="root")
    fz = solver.fast_path.frozen
    cycling = 0
    for spec, r in zip(specs, solver.solve_many(specs), strict=True):
        if not r.converged:
            continue
        sa = eq.SpecArrays.from_specs([spec])
        state = solver._state(spec, sa.v_ground_ned_mps[0].tolist(), solver.unknowns(r))
        fz.one_pass(state, canonical=True)
        with fdmexec.suspended(solver.fdm):
            passes = fz.settle(max_passes=MAX_PASSES)
            settled = _observed(fz)
        # the reference: the same start, then exactly MAX_PASSES passes (the one before too)
        fz.one_pass(state, canonical=True)
        with fdmexec.suspended(solver.fdm):
            for _ in range(MAX_PASSES - 1):
                solver.fdm.run()
            before_last = _observed(fz)
            solver.fdm.run()
            reference = _observed(fz)
        assert settled == reference, spec
        if before_last != reference:          # no repeat within MAX_PASSES: a cycle
            cycling += 1
            assert passes < MAX_PASSES        # stopped at the cycle, not after every pass
    assert cycling >= 1                       # (the statement is exercised: 3 of these 120, measured)
