"""Evaluations carried from one to the next within one trim, for airframes whose engines
have a state of their own (`wind_factory.trim.jsbsim_engines`): a new state imposed without
the reset, the engines brought to steady state from the nearby one they hold. The reset
discipline (`state.Frozen.start`, docs/jsbsim-behaviour.md §3) is kept per trim, not per
evaluation: a trim starts and is verified from a full start.
"""

from __future__ import annotations

from . import engines as eng
from .fdmexec import suspended
from .state import Frozen, FrozenState


def restart(fz: Frozen, state: FrozenState) -> None:
    """`Frozen.start` WITHOUT the reset: the IC items of ``state`` (the same zero baseline
    and writes as `Frozen.set_ic`, body-axis velocity), its commands and wind, run_ic();
    the engines are not started again and keep what they hold (running, propeller RPM,
    manifold pressure), so that their steady state at a nearby state is found from there.
    What else the reset clears (one-frame lags, the IC wind's round-off) is carried too:
    the result depends on the sequence of states since the last `Frozen.start`, so a
    caller that evaluates a sequence fixed by one case from one start gets results that
    depend on that case alone (a trim's own evaluations), and verifies the end point from
    a full `Frozen.start`. The airframe parameters are those the last start wrote."""
    plan = fz._writes()
    for set_ in plan["ic_zero"]:
        set_(0.0)
    ic = state.initial_state()
    head = (ic.latitude_deg, ic.longitude_deg, ic.altitude_m, ic.phi_rad, ic.theta_rad, ic.psi_rad)
    for (set_, f), v in zip(plan["ic_head"], head, strict=True):
        set_(v / f)
    for (set_, f), v in zip(plan["ic_body"], (ic.u_b_mps, ic.v_b_mps, ic.w_b_mps), strict=True):
        set_(v / f)
    for (set_, f), v in zip(plan["ic_tail"], (ic.p_radps, ic.q_radps, ic.r_radps), strict=True):
        set_(v / f)
    fz.set_controls(elevator_cmd=state.elevator_cmd, aileron_cmd=state.aileron_cmd,
                    rudder_cmd=state.rudder_cmd, throttle=state.throttle)
    fz.set_wind(state.wind_ned_mps)
    fz.fdm.run_ic()
    fz.set_wind(state.wind_ned_mps)
    for set_ in plan["wind_ic"]:
        set_(0.0)


#: `carried_accelerations`' settling tolerance [m/s^2, rad/s^2]: passes until no
#: acceleration moves by more than this (the one-frame lags contract by ~1e-2 a pass for
#: c172x, ~3e-3 for pa28, so what is left is ~1e-13, below a root-finder's 1e-11 x g)
CARRIED_SETTLE_ATOL = 1e-11


def carried_accelerations(fz: Frozen, state: FrozenState, *, ic: bool = True, engines: bool = True,
                          max_passes: int = 40, memo: dict | None = None, rtol: float = 0.0) -> list[float]:
    """A root-finder's residual within one trim, carried from the evaluation before: the
    state imposed (`restart`; ``ic`` False: only its commands, on the state the FDM holds),
    the engines brought to steady state from the one they hold (``engines``:
    `engines.near_steady_state`; False: they keep theirs), then frozen passes until the
    accelerations move by at most CARRIED_SETTLE_ATOL (`Frozen.settle` waits for a repeat
    bit for bit, ~3 passes more; with one pass only, the one-frame lags would carry a share
    of the evaluation before, which differs between a residual and its finite differences).
    Verify a root from a full `Frozen.start`, settled (`engines.steady_state`). ``memo``:
    `engines.near_steady_state`'s, kept over ONE trim's evaluations. ``rtol``: settled
    once no acceleration moves by more than ``rtol`` x the largest of them either (far from
    a root a root-finder's step needs its residual to a few digits only: 3-4 passes instead
    of 5-7; near one CARRIED_SETTLE_ATOL rules)."""
    if ic:
        restart(fz, state)
    else:
        fz.set_controls(elevator_cmd=state.elevator_cmd, aileron_cmd=state.aileron_cmd,
                        rudder_cmd=state.rudder_cmd, throttle=state.throttle)
    with suspended(fz.fdm):
        if engines:
            eng.near_steady_state(fz.fdm, fz.engines, load=not ic, memo=memo)
        prev = None
        for _ in range(max_passes):
            fz.fdm.run()
            cur = fz.read_accelerations()
            if prev is not None and max(abs(a - b) for a, b in zip(cur, prev, strict=True)) \
                    <= max(CARRIED_SETTLE_ATOL, rtol * max(abs(a) for a in cur)):
                break
            prev = cur
        return cur
