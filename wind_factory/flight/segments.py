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
  autopilot still trimming out after a change), when the log has a throttle;

and at least ``guard_s`` seconds have passed since the last sample that was banked or
turning (the transients of the roll-out). Runs of quasi-steady samples lasting at least
``min_duration_s`` are the segments. The thresholds are documented on `DetectorConfig`,
with how they were chosen; `score` measures a detection against the mission's truth label
(`log.mission_settled`): precision = the fraction of detected time that is settled,
recall = the fraction of settled time that is detected.

Kinds (`detect_kinds`, from measured signals only): a sample is in a *steady turn* when,
over the same window, the mean bank is at least ``turn_min_bank_deg``, the bank trends by
less than ``turn_max_bank_rate_dps``, the **heading** (the magnetometer/AHRS yaw, not the
GNSS track: in wind the track does not turn steadily) turns at least
``turn_min_heading_rate_dps`` in the bank's direction, and airspeed and climb rate are
steady as for a straight segment. A run of such samples lasting ``turn_min_s`` or more is an
``orbit`` when its heading sweeps 360 deg or more, else a ``turn``; the straight segments are
``straight``; everything else is ``manoeuvre`` (not estimated on). `split_orbits` cuts an
orbit run into consecutive whole orbits (360 deg of heading each), the pieces an orbit
fit uses; `score_kinds` gives precision and recall per kind against ``mission_kind``.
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
    # steady turns and orbits: an orbit in wind banks 5-20 deg (25 m/s, 8 m/s of wind, the
    # default loiter radius), slowly (< 1 deg/s); a roll-in or roll-out moves the bank at
    # the roll loop's pace (tens of deg/s). Assumptions checked on loiter and default-mission
    # flights (tests/test_flight_segments_kinds.py), not tuned on a scored set.
    turn_min_bank_deg: float = 3.0
    turn_max_bank_rate_dps: float = 3.0
    turn_min_heading_rate_dps: float = 0.5
    turn_min_s: float = 5.0

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Segment:
    flight_id: int
    t_start_s: float
    t_end_s: float
    i_start: int      # first row (of the flight's rows sorted by time)
    i_end: int        # one past the last row
    kind: str = "straight"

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
        # the throttle trend only when the log has a throttle (a real log often has none)
        "throttle_rate_ps": (np.abs(_rolling_slope(tc, f["throttle"].to_numpy(), n))
                             if "throttle" in f.columns and np.isfinite(f["throttle"].to_numpy()).any()
                             else np.zeros(len(t))),
        "bank_signed_deg": np.degrees(_rolling_mean(f["phi_rad"].to_numpy(), n)),
        "bank_rate_dps": np.degrees(_rolling_slope(tc, f["phi_rad"].to_numpy(), n)),
        "heading_rate_dps": np.degrees(_rolling_slope(tc, np.unwrap(f["psi_rad"].to_numpy()), n)),
    }


def steady_turn_mask(f: pl.DataFrame, cfg: DetectorConfig = DetectorConfig()) -> np.ndarray:
    """Samples of one flight (sorted by time) in a steady turn (see the module docstring)."""
    ft = features(f, cfg)
    bank, rate = ft["bank_signed_deg"], ft["heading_rate_dps"]
    banked = np.abs(bank) >= cfg.turn_min_bank_deg
    banked &= np.abs(ft["bank_rate_dps"]) < cfg.turn_max_bank_rate_dps
    turning = (np.abs(rate) >= cfg.turn_min_heading_rate_dps) & (np.sign(rate) == np.sign(bank))
    quiet = ft["airspeed_rate_mps2"] < cfg.max_airspeed_rate_mps2
    quiet &= ft["climb_accel_mps2"] < cfg.max_climb_accel_mps2
    return banked & turning & quiet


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


def detect_kinds(f: pl.DataFrame, cfg: DetectorConfig = DetectorConfig()) -> tuple[list[Segment], np.ndarray]:
    """Pieces of every kind of one flight (sorted by time): straight segments, turns and
    orbits, in time order, and the per-sample kind ('manoeuvre' outside every piece). A log
    without measured heading and bank (`_has` psi_rad and phi_rad) gets no turn or orbit:
    they are told by heading rate and bank, never by the ground track."""
    t = f["time_s"].to_numpy()
    fid = int(f["flight_id"][0])
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    straight, smask = detect_flight(f, cfg)
    labels = np.full(len(t), "manoeuvre", dtype=object)
    labels[smask] = "straight"
    if not (_has(f, "psi_rad") and _has(f, "phi_rad")):
        return sorted(straight, key=lambda s: s.i_start), labels.astype(str)
    heading = np.unwrap(f["psi_rad"].to_numpy())
    pieces = list(straight)
    for i0, i1 in _runs(steady_turn_mask(f, cfg) & ~smask):
        if (i1 - i0) * dt + 1e-9 < cfg.turn_min_s:
            continue
        kind = "orbit" if abs(heading[i1 - 1] - heading[i0]) >= 2 * np.pi else "turn"
        pieces.append(Segment(fid, float(t[i0]), float(t[i1 - 1]) + dt, int(i0), int(i1), kind))
        labels[i0:i1] = kind
    return sorted(pieces, key=lambda s: s.i_start), labels.astype(str)


def _has(f: pl.DataFrame, column: str) -> bool:
    """The log has `column` with a finite value somewhere."""
    return column in f.columns and bool(np.isfinite(f[column].to_numpy()).any())


def split_orbits(f: pl.DataFrame, pieces: list[Segment]) -> list[Segment]:
    """Each orbit piece cut into consecutive whole orbits (360 deg of measured heading each;
    a shorter remainder is dropped); other pieces are left out."""
    t = f["time_s"].to_numpy()
    heading = np.unwrap(f["psi_rad"].to_numpy())
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    out = []
    for s in pieces:
        if s.kind != "orbit":
            continue
        i0 = s.i_start
        while True:
            after = np.flatnonzero(np.abs(heading[i0:s.i_end] - heading[i0]) >= 2 * np.pi)
            if not after.size:
                break
            i1 = i0 + int(after[0])
            out.append(Segment(s.flight_id, float(t[i0]), float(t[i1 - 1]) + dt, i0, i1, "orbit"))
            i0 = i1
    return out


def score_kinds(detected: np.ndarray, truth: np.ndarray, dt_s: float) -> dict[str, "DetectionScore"]:
    """Precision and recall of each kind: detected samples of the kind against the truth's."""
    detected, truth = np.asarray(detected).astype(str), np.asarray(truth).astype(str)
    out = {}
    for kind in ("straight", "orbit", "turn", "manoeuvre"):
        d = detected == kind
        out[kind] = score(d, truth == kind, dt_s, int(np.sum(np.diff(np.r_[0, d.astype(np.int8)]) == 1)))
    return out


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
