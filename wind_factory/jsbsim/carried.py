"""Evaluations carried from one to the next within one trim, for airframes whose engines
have a state of their own (`wind_factory.trim.jsbsim_engines`): a new state imposed without
the reset, the engines brought to steady state from the nearby one they hold. The reset
discipline (`state.Frozen.start`, docs/jsbsim-behaviour.md §3) is kept per trim, not per
evaluation: a trim starts and is verified from a full start.
"""

from __future__ import annotations

from operator import sub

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
    a full `Frozen.start`. The airframe parameters are those the last start wrote.
    (`restart_values` on plain values.)"""
    restart_values(fz, (state.latitude_deg, state.longitude_deg, state.altitude_m, state.phi_rad,
                        state.theta_rad, state.psi_rad), (state.u_b_mps, state.v_b_mps, state.w_b_mps),
                   (state.p_radps, state.q_radps, state.r_radps),
                   (state.elevator_cmd, state.aileron_cmd, state.rudder_cmd), state.throttle,
                   state.wind_ned_mps)


def restart_values(fz: Frozen, head, uvw, pqr, surfaces, throttle: float, wind_ned) -> None:
    """`restart` on plain values (`Frozen.start_values`' arguments, no `FrozenState`: a
    root-finder's inner loop): the same writes with the same values in the same order as
    `Frozen.start_values` between its reset and its engine start (`Frozen._start_plan`),
    which are those of `Frozen.set_ic`, `Frozen.set_controls`, `Frozen.set_wind`,
    run_ic(), `Frozen.set_wind` and the IC wind zeroed."""
    fz.write_values(head, uvw, pqr, surfaces, throttle, wind_ned)
    for set_ in fz._writes()["wind_ic"]:
        set_(0.0)


def _controls_values(fz: Frozen, surfaces, throttle: float) -> None:
    """`Frozen.set_controls` (the default propeller lever) on plain values, through
    `Frozen._start_plan`'s setters: the same writes and values in the same order."""
    varied = fz._start_plan()[1]
    for (set_, f), x in zip(varied[-3:], surfaces, strict=True):
        set_(x / f)
    fz.write_commands(throttle)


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
    of 5-7; near one CARRIED_SETTLE_ATOL rules). (`carried_values` on plain values.)"""
    return carried_values(fz, (state.latitude_deg, state.longitude_deg, state.altitude_m, state.phi_rad,
                               state.theta_rad, state.psi_rad), (state.u_b_mps, state.v_b_mps, state.w_b_mps),
                          (state.p_radps, state.q_radps, state.r_radps),
                          (state.elevator_cmd, state.aileron_cmd, state.rudder_cmd), state.throttle,
                          state.wind_ned_mps, ic=ic, engines=engines, max_passes=max_passes, memo=memo,
                          rtol=rtol)


def carried_values(fz: Frozen, head, uvw, pqr, surfaces, throttle: float, wind_ned, *, ic: bool = True,
                   engines: bool = True, max_passes: int = 40, memo: dict | None = None,
                   rtol: float = 0.0) -> list[float]:
    """`carried_accelerations` on plain values (`restart_values`' arguments)."""
    if ic:
        restart_values(fz, head, uvw, pqr, surfaces, throttle, wind_ned)
    else:
        _controls_values(fz, surfaces, throttle)
    return _settled(fz, engines=engines, load=not ic, max_passes=max_passes, memo=memo, rtol=rtol)


def started_values(fz: Frozen, head, uvw, pqr, surfaces, throttle: float, wind_ned, params=(), *,
                   max_passes: int = 40, memo: dict | None = None, rtol: float = 0.0) -> list[float]:
    """A trim's FIRST evaluation: `carried_values` from a full canonical start instead of
    the state the FDM holds (`Frozen.start_values` with the canonical IC: the reset, this
    state, run_ic(), the engines started), so that it and the evaluations carried from it
    depend on this trim alone; the engines brought to steady state from their start
    (`engines.near_steady_state`, the commands loaded first: the start left the engines
    at full throttle), then settled as `carried_values`. ``params``: the airframe's."""
    fz.start_values(head, uvw, pqr, surfaces, throttle, wind_ned, params, canonical=True)
    return _settled(fz, engines=True, load=True, max_passes=max_passes, memo=memo, rtol=rtol)


def _settled(fz: Frozen, *, engines: bool, load: bool, max_passes: int, memo: dict | None,
             rtol: float) -> list[float]:
    """`carried_values` after its writes: the engines to steady state (``engines``; ``load``:
    the commands into them first, `engines.near_steady_state`), then frozen passes until no
    acceleration moves by more than CARRIED_SETTLE_ATOL (or ``rtol`` x the largest)."""
    fdm = fz.fdm
    reads = fz._writes()["accelerations"]
    with suspended(fdm):
        if engines:
            eng.near_steady_state(fdm, fz.engines, load=load, memo=memo)
        prev = None
        for _ in range(max_passes):
            fdm.run()
            cur = [g() * f for g, f in reads]
            if prev is not None and max(map(abs, map(sub, cur, prev))) \
                    <= max(CARRIED_SETTLE_ATOL, rtol * max(map(abs, cur))):
                break
            prev = cur
        return cur
