"""Steady-segment detection (the paper's Fig. 1: "the flight data stream is continuously
observed and trim is identified"), from the measured signals of a log only.

A sample is *quasi-steady* when, over a centred window of ``window_s`` seconds:

- the mean bank is within ``max_bank_deg`` of level (turns are banked);
- the ground track changes by less than ``max_track_rate_dps`` (least-squares slope of the
  unwrapped GNSS track atan2(v_e, v_n));
- the airspeed and the climb rate (-v_d) trend by less than ``max_airspeed_rate_mps2`` and
  ``max_climb_accel_mps2`` (slopes: a steady climb is steady; a speed or altitude change
  is not);
- the throttle command trends by less than ``max_throttle_rate_ps`` (control activity: the
  autopilot still trimming out after a change);

and at least ``guard_s`` seconds have passed since the last sample that was banked or
turning (the transients of the roll-out). Runs of quasi-steady samples lasting at least
``min_duration_s`` are the segments. The thresholds are documented on `DetectorConfig`,
with how they were chosen; `score` measures a detection against the mission's truth label
(`log.mission_settled`): precision = the fraction of detected time that is settled,
recall = the fraction of settled time that is detected.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import polars as pl

from .log import flights


@dataclass(frozen=True)
class DetectorConfig:
    """Thresholds. Chosen on calibration flights (``simulate_flight.py --flights 4 --seed 100
    --wind-random 8 1 --rotate-mission``, default mission, turbulence none / light /
    moderate, noise 'none'), never on the flights a report scores. Inside the settled
    label (3 s from its edges) those flights reach at most, in moderate turbulence: bank
    2.1 deg (4-s mean), track rate 0.76 deg/s, airspeed trend 0.34 m/s^2, climb-rate trend
    1.06 m/s^2, throttle trend 0.084 /s; in calm air all are below 0.05. Each threshold is
    about twice the moderate-turbulence maximum (bank: 8 deg, well below the 25 deg of a
    turn), so moderate turbulence is not mistaken for manoeuvring. The guard (10 s) is the
    roll-out and capture transient of the autopilot in calm air (airspeed within 0.5 m/s,
    altitude within 1 m 10 s after the turn; `settled.SETTLE_S`); 15 s is the shortest run
    kept. In the default mission every leg starts with a turn, so the guard does most of the
    work there; the trend criteria catch a speed or altitude change flown without a turn
    (tests/test_flight_segments.py). Typical sensor noise moves 4-s means and slopes little
    (GNSS velocity 0.05-0.3 m/s per sample; 200 samples)."""
    window_s: float = 4.0
    max_bank_deg: float = 8.0
    max_track_rate_dps: float = 2.0
    max_airspeed_rate_mps2: float = 0.7
    max_climb_accel_mps2: float = 2.0
    max_throttle_rate_ps: float = 0.15
    guard_s: float = 10.0
    min_duration_s: float = 15.0

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Segment:
    flight_id: int
    t_start_s: float
    t_end_s: float
    i_start: int      # first row (of the flight's rows sorted by time)
    i_end: int        # one past the last row

    @property
    def duration_s(self) -> float:
        return self.t_end_s - self.t_start_s


def _rolling_slope(t: np.ndarray, x: np.ndarray, n: int) -> np.ndarray:
    """Least-squares slope of x(t) over a centred window of n samples (edges: shorter)."""
    k = np.ones(n)
    s1 = np.convolve(np.ones_like(x), k, mode="same")
    st = np.convolve(t, k, mode="same")
    sx = np.convolve(x, k, mode="same")
    stt = np.convolve(t * t, k, mode="same")
    stx = np.convolve(t * x, k, mode="same")
    den = s1 * stt - st * st
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, (s1 * stx - st * sx) / den, 0.0)


def _rolling_mean(x: np.ndarray, n: int) -> np.ndarray:
    k = np.ones(n)
    return np.convolve(x, k, mode="same") / np.convolve(np.ones_like(x), k, mode="same")


def features(f: pl.DataFrame, cfg: DetectorConfig) -> dict[str, np.ndarray]:
    """The per-sample statistics the detector thresholds (one flight, sorted by time)."""
    t = f["time_s"].to_numpy()
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    n = max(3, int(round(cfg.window_s / dt)))
    tc = t - t[0]
    track = np.unwrap(np.arctan2(f["v_e_mps"].to_numpy(), f["v_n_mps"].to_numpy()))
    return {
        "bank_deg": np.degrees(np.abs(_rolling_mean(f["phi_rad"].to_numpy(), n))),
        "track_rate_dps": np.degrees(np.abs(_rolling_slope(tc, track, n))),
        "airspeed_rate_mps2": np.abs(_rolling_slope(tc, f["airspeed_mps"].to_numpy(), n)),
        "climb_accel_mps2": np.abs(_rolling_slope(tc, -f["v_d_mps"].to_numpy(), n)),
        "throttle_rate_ps": np.abs(_rolling_slope(tc, f["throttle"].to_numpy(), n)),
    }


def steady_mask(f: pl.DataFrame, cfg: DetectorConfig = DetectorConfig()) -> np.ndarray:
    """Quasi-steady samples of one flight (sorted by time), before the minimum duration."""
    ft = features(f, cfg)
    turning = (ft["bank_deg"] >= cfg.max_bank_deg) | (ft["track_rate_dps"] >= cfg.max_track_rate_dps)
    quiet = ((ft["airspeed_rate_mps2"] < cfg.max_airspeed_rate_mps2)
             & (ft["climb_accel_mps2"] < cfg.max_climb_accel_mps2)
             & (ft["throttle_rate_ps"] < cfg.max_throttle_rate_ps))
    t = f["time_s"].to_numpy()
    # time since the last turning sample (inf before the first one)
    last = np.where(turning, t, -np.inf)
    since = t - np.maximum.accumulate(last)
    return ~turning & quiet & (since >= cfg.guard_s)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    if not mask.any():
        return []
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True))


def detect_flight(f: pl.DataFrame,
                  cfg: DetectorConfig = DetectorConfig()) -> tuple[list[Segment], np.ndarray]:
    """Segments of one flight and the detected mask (segments only)."""
    t = f["time_s"].to_numpy()
    fid = int(f["flight_id"][0])
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    mask = steady_mask(f, cfg)
    out = np.zeros_like(mask)
    segs = []
    for i0, i1 in _runs(mask):
        if (i1 - i0) * dt + 1e-9 >= cfg.min_duration_s:
            segs.append(Segment(fid, float(t[i0]), float(t[i1 - 1]) + dt, int(i0), int(i1)))
            out[i0:i1] = True
    return segs, out


def detect(df: pl.DataFrame, cfg: DetectorConfig = DetectorConfig()) -> tuple[list[Segment], pl.DataFrame]:
    """Segments of every flight of a log, and the log (sorted by flight and time) with a
    boolean column ``detected_steady``."""
    segs, parts = [], []
    for _, f in flights(df):
        s, m = detect_flight(f, cfg)
        segs += s
        parts.append(f.with_columns(pl.Series("detected_steady", m)))
    return segs, pl.concat(parts)


def split_segments(segs: list[Segment], length_s: float, rate_hz: float) -> list[Segment]:
    """Each segment cut into consecutive pieces of ``length_s`` (a shorter remainder is
    dropped): the per-30-s segments estimation is scored on."""
    n = int(round(length_s * rate_hz))
    out = []
    for s in segs:
        for i0 in range(s.i_start, s.i_end - n + 1, n):
            t0 = s.t_start_s + (i0 - s.i_start) / rate_hz
            out.append(Segment(s.flight_id, t0, t0 + length_s, i0, i0 + n))
    return out


@dataclass(frozen=True)
class DetectionScore:
    precision: float
    recall: float
    detected_s: float
    settled_s: float
    segments: int

    def to_dict(self) -> dict:
        return asdict(self)


def score(detected: np.ndarray, settled: np.ndarray, dt_s: float, segments: int) -> DetectionScore:
    detected = np.asarray(detected, bool)
    settled = np.asarray(settled, bool)
    tp = float(np.sum(detected & settled))
    nd, ns = float(detected.sum()), float(settled.sum())
    return DetectionScore(precision=tp / nd if nd else float("nan"), recall=tp / ns if ns else float("nan"),
                          detected_s=nd * dt_s, settled_s=ns * dt_s, segments=segments)
