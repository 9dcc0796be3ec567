"""The steady-segment detector on a synthetic log with known segments (kinematics written
by hand, not simulated): straight legs, banked turns between them, a speed change flown
without a turn, a steady climb; white noise on every measured signal of the size of the
'typical' profile. The detector sees only the measured columns."""

import math

import numpy as np
import polars as pl

from wind_factory.flight import log as flog
from wind_factory.flight.segments import DetectorConfig, detect, score, split_segments

RATE = 50.0


def synthetic_log(seed: int = 0) -> tuple[pl.DataFrame, list[tuple[float, float]]]:
    """Phases (duration s, kind): kinds 'straight' (steady), 'turn' (25 deg bank, 10 deg/s),
    'accel' (straight, airspeed ramps 1 m/s^2, throttle moves), 'climb' (steady 2 m/s)."""
    rng = np.random.default_rng(seed)
    phases = [(40, "straight"), (12, "turn"), (50, "straight"), (4, "accel"), (30, "straight"),
              (9, "turn"), (45, "climb"), (15, "turn"), (35, "straight")]
    t, phi, track, V, climb, thr = [], [], [], [], [], []
    tt, chi, v, steady, prev = 0.0, 0.3, 25.0, [], None
    for dur, kind in phases:
        n = int(dur * RATE)
        for _ in range(n):
            t.append(tt)
            phi.append(math.radians(25) if kind == "turn" else 0.0)
            if kind == "turn":
                chi += math.radians(10) / RATE
            if kind == "accel":
                v += 1.0 / RATE
            track.append(chi)
            V.append(v)
            climb.append(2.0 if kind == "climb" else 0.0)
            thr.append(0.6 + (0.1 if kind == "accel" else 0.0) + 0.02 * (kind == "climb"))
            tt += 1 / RATE
        steady.append((kind in ("straight", "climb"), t[-n], tt, prev == "turn"))
        prev = kind
    t, phi, track, V, climb, thr = map(np.asarray, (t, phi, track, V, climb, thr))
    wind = np.array([3.0, -2.0])
    vg = V[:, None] * np.stack([np.cos(track), np.sin(track)], -1) + wind
    n = len(t)
    cols = {c: np.zeros(n) for c in flog.MEASURED_COLUMNS}
    cols.update(flight_id=np.zeros(n, dtype=np.int64), time_s=t,
                phi_rad=phi + rng.normal(0, math.radians(0.5), n),
                v_n_mps=vg[:, 0] + rng.normal(0, 0.1, n), v_e_mps=vg[:, 1] + rng.normal(0, 0.1, n),
                v_d_mps=-climb + rng.normal(0, 0.15, n), airspeed_mps=V + rng.normal(0, 0.3, n),
                psi_rad=track, throttle=thr + rng.normal(0, 0.005, n))
    truth = [(a, b, after_turn) for ok, a, b, after_turn in steady if ok]
    return pl.DataFrame(cols), truth


def truth_mask(t, truth, guard):
    """The steady phases, minus the guard when a turn precedes them."""
    m = np.zeros(len(t), bool)
    for a, b, after_turn in truth:
        m |= (t >= a + (guard if after_turn else 0.0)) & (t < b)
    return m


def test_finds_the_known_segments():
    df, truth = synthetic_log()
    cfg = DetectorConfig()
    segs, out = detect(df, cfg)
    t = out["time_s"].to_numpy()
    expect = truth_mask(t, truth, cfg.guard_s)
    # straight 40, straight 50 (broken by the speed change: 50 + 30), climb 45, straight 35
    assert len(segs) == 5
    s = score(out["detected_steady"].to_numpy(), expect, 1 / RATE, len(segs))
    assert s.precision > 0.97 and s.recall > 0.9
    # the speed change without a turn is not steady (the 4-s window blurs its edges by ~1 s);
    # it splits the straight flight around it in two
    accel = (t >= 103) & (t < 105)
    assert not out["detected_steady"].to_numpy()[accel].any()


def test_score_fails_a_bad_detector():
    """The score is able to fail: a detector marking everything steady has the turns in it."""
    df, truth = synthetic_log()
    t = df["time_s"].to_numpy()
    s = score(np.ones(len(t), bool), truth_mask(t, truth, 10.0), 1 / RATE, 1)
    assert s.recall == 1.0 and s.precision < 0.9


def test_thresholds_matter():
    """Tightening the bank threshold below the noise makes recall collapse; loosening it
    past the turns' bank takes turns in."""
    df, truth = synthetic_log()
    t = df["time_s"].to_numpy()
    exp = truth_mask(t, truth, 10.0)
    tight = detect(df, DetectorConfig(max_bank_deg=0.01))[1]["detected_steady"].to_numpy()
    loose = detect(df, DetectorConfig(max_bank_deg=40, max_track_rate_dps=40, guard_s=0))[1][
        "detected_steady"].to_numpy()
    assert score(tight, exp, 1 / RATE, 0).recall < 0.2
    assert score(loose, exp, 1 / RATE, 0).precision < 0.95


def test_split_segments():
    df, _ = synthetic_log()
    segs, _ = detect(df)
    pieces = split_segments(segs, 10.0, RATE)
    assert all(p.i_end - p.i_start == 500 for p in pieces)
    assert sum(int(s.duration_s // 10) for s in segs) == len(pieces)
