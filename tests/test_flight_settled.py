"""flight.settled.settled_mask at a 180-deg reversal (a survey's legs): a leg whose aircraft
has not turned yet is 180 deg off its track, not on it. Synthetic truth at 50 Hz: leg 0 on
track 0 for 30 s, then leg 1 on track 180 deg. Flown without turning, leg 1 has no settled
part (the sines of 0 and 180 deg are both 0: a window across the leg's start, or the sine
alone, read it as on track; the mask before this check labelled it settled from 10 s on).
Reversed at once, its settled part starts SETTLE_S after the leg's start (within a sample)."""

import numpy as np

from wind_factory.flight.settled import SETTLE_S, settled_mask

RATE = 50.0


def flight(turn_at_s: float | None):
    t = np.arange(1, int(60 * RATE) + 1) / RATE
    leg = (t > 30.0).astype(np.int64)
    leg_track = np.where(leg == 1, np.pi, 0.0)
    track = np.where((leg == 1) & (turn_at_s is not None) & (t > 30.0 + (turn_at_s or 0.0)), np.pi, 0.0)
    v_n, v_e = 25.0 * np.cos(track), 25.0 * np.sin(track)
    return t, leg, leg_track, v_n, v_e, np.zeros_like(t)


def test_not_turned_is_not_settled():
    t, leg, *rest = flight(None)
    m = settled_mask(t, leg, *rest, RATE)
    assert m[leg == 0].all()
    assert not m[leg == 1].any()


def test_reversed_is_settled_after_settle_time():
    t, leg, *rest = flight(0.0)
    m = settled_mask(t, leg, *rest, RATE)
    first = t[(leg == 1) & m][0]
    assert abs(first - (30.0 + SETTLE_S)) <= 1.5 / RATE + 1e-9
