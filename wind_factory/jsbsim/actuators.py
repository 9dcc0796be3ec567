"""The dead width (hysteresis, backlash) of each control path, command to surface, measured
on the model in time.

A JSBSim ``<actuator>`` may carry a ``<hysteresis_width>``: its output follows the input only
once the input has moved the width past where it last reversed (FGActuator::Hysteresis:
output = max(previous, input - w/2) while the input rises, min(previous, input + w/2) while
it falls). c172x's elevator actuator has 0.05 rad of it (its ailerons 0.005 rad); Maraal has
none. Frozen evaluations run with trim status on, where actuators pass their input through
(`fdmexec.suspended`), so the derivatives of `flight.linearize` never see it; in a flight it
is a backlash inside the pitch loop, and with the loops' integrators a backlash makes a limit
cycle (c172x: +-0.2-0.25 m/s of climb rate with a 3.5-s period).

Measured here with the rigid body frozen (JSBSim's integrators set to none) and time running
for the FCS, at the commands of a given state: the command is driven past the point from
above and below and held (``hold_s`` each, so that lags and rate limits settle); the width
is the difference of the two surface positions at the same command over the slope of the
surface in the command on the way up. In command units (normalised, as the autopilot
writes). Widths up to ``travel - step`` (0.25 by default) are measured; a model whose
command cannot move ``travel`` either side of the point (a trim near a stop) gets the room
it has.
"""

from __future__ import annotations

from .properties import P, Prop, get, put
from .state import Frozen, FrozenState

#: widths below this [normalised command] are round-off: 0
MIN_WIDTH = 1e-9

#: (name, command property, surface position property) of the paths measured
SURFACES: tuple[tuple[str, Prop, Prop], ...] = (
    ("elevator", P.elevator_cmd, P.elevator_pos),
    ("aileron", P.aileron_cmd, P.aileron_pos),
    ("rudder", P.rudder_cmd, P.rudder_pos),
)


def command_backlash(fdm, state: FrozenState, *, travel: float = 0.3, step: float = 0.05,
                     hold_s: float = 1.0, dt_s: float = 1.0 / 120.0) -> dict[str, float]:
    """Dead width [normalised command] of the elevator, aileron and rudder paths at the
    commands of ``state`` (the FDM is started at ``state``; its integrators and time step are
    restored afterwards, its time has moved on)."""
    Frozen(fdm).start(state)
    saved = [get(fdm, x) for x in P.integrators]
    saved_dt = fdm.get_delta_t()
    n = max(1, round(hold_s / dt_s))
    out: dict[str, float] = {}
    try:
        for x in P.integrators:
            put(fdm, x, 0)
        fdm.set_dt(dt_s)

        def hold(cmd: Prop, pos: Prop, c: float) -> float:
            put(fdm, cmd, c)
            for _ in range(n):
                fdm.run()
            return get(fdm, pos)

        for name, cmd, pos in SURFACES:
            c0 = getattr(state, f"{name}_cmd")
            a = max(0.0, min(travel, 1.0 - abs(c0)))
            if a <= step:
                out[name] = 0.0
                continue
            hold(cmd, pos, c0 + a)
            hold(cmd, pos, c0 - a)
            below_lo = hold(cmd, pos, c0 - step)
            below = hold(cmd, pos, c0)          # reached from below
            hold(cmd, pos, c0 + a)
            above = hold(cmd, pos, c0)          # reached from above
            hold(cmd, pos, c0)
            slope = (below - below_lo) / step
            w = (above - below) / slope if slope != 0.0 else 0.0
            out[name] = w if w > MIN_WIDTH else 0.0
    finally:
        put(fdm, P.elevator_cmd, state.elevator_cmd)
        put(fdm, P.aileron_cmd, state.aileron_cmd)
        put(fdm, P.rudder_cmd, state.rudder_cmd)
        for x, v in zip(P.integrators, saved, strict=True):
            put(fdm, x, v)
        fdm.set_dt(saved_dt)
    return out
