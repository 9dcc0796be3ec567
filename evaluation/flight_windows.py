"""Windows of flight logs for the windowed CNN (`cnn.windowed`): ``[inputs x n samples]``
cut from the steady segments a log's detector finds, at the model's rate.

Which pieces (``pieces``): ``straight`` (default) the straight steady segments
(`segments.detect_flight`); ``all`` every piece `segments.detect_kinds` labels: straight
segments, steady turns and orbits (training on flights that turn: loiter and survey
missions, whose straight stretches are few or none).

The log (50 Hz) is block-averaged down to the model's rate (10 Hz by default: each model
sample is the mean of 5 log samples; headings through the mean of their sines and cosines),
which is the anti-aliasing. A window lies entirely inside one detected segment. Its target
is the mean true wind over the window: by default the total wind (steady plus turbulence:
what the window's signals carry; a 10-s mean of light turbulence is ~0.5-1 m/s away from
the steady wind), or the steady wind.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import polars as pl

from cnn.windowed import WINDOW_COLUMNS
from wind_factory.flight.log import flights
from wind_factory.flight.segments import DetectorConfig, Segment, detect_flight, detect_kinds

STEADY_WIND = ("true_wind_steady_n_mps", "true_wind_steady_e_mps", "true_wind_steady_d_mps")
TOTAL_WIND = ("true_wind_n_mps", "true_wind_e_mps", "true_wind_d_mps")
#: what a window's target is: the mean of the total wind it flew through (steady plus
#: turbulence: what its signals carry), or of the steady wind alone
TARGETS = {"total": TOTAL_WIND, "steady": STEADY_WIND}
DEFAULT_DETECTOR = DetectorConfig()
#: which detected pieces windows are cut from (see the module docstring)
PIECES = ("straight", "all")


def log_rate_hz(f: pl.DataFrame) -> float:
    t = f["time_s"].to_numpy()
    return float(1.0 / np.median(np.diff(t))) if len(t) > 1 else 1.0


def block_factor(log_rate: float, model_rate: float) -> int:
    k = log_rate / model_rate
    if abs(k - round(k)) > 1e-6 or round(k) < 1:
        raise ValueError(f"the log rate ({log_rate:g} Hz) must be an integer multiple of the model's "
                         f"({model_rate:g} Hz)")
    return int(round(k))


def decimate(x: np.ndarray, k: int, *, angle_rows: tuple[int, ...] = ()) -> np.ndarray:
    """Block means over k samples along the last axis of ``x`` [C, T] (the last T % k
    samples dropped); rows in ``angle_rows`` are averaged through their sine and cosine."""
    T = (x.shape[-1] // k) * k
    b = x[..., :T].reshape(x.shape[:-1] + (T // k, k))
    out = b.mean(-1)
    for r in angle_rows:
        out[r] = np.arctan2(np.sin(b[r]).mean(-1), np.cos(b[r]).mean(-1))
    return out


@dataclass
class FlightWindows:
    """The model-rate signals of one flight and where its segments lie on that grid."""
    flight_id: int
    x: np.ndarray                # [C, T] at the model rate
    target_wind: np.ndarray | None   # [T, 3] or None (a real log)
    segments: list[tuple[int, int]]  # model-rate [start, end) of each detected segment
    k: int                           # log samples per model sample


def detected_pieces(f: pl.DataFrame, detector: DetectorConfig = DEFAULT_DETECTOR,
                    pieces: str = "straight") -> list[Segment]:
    """The pieces of one flight windows are cut from (`PIECES`)."""
    if pieces == "straight":
        return detect_flight(f, detector)[0]
    if pieces == "all":
        return detect_kinds(f, detector)[0]
    raise ValueError(f"unknown pieces {pieces!r} (known: {', '.join(PIECES)})")


def prepare_flight(f: pl.DataFrame, model_rate_hz: float, segments: list[Segment] | None = None,
                   detector: DetectorConfig = DEFAULT_DETECTOR, target: str = "total",
                   pieces: str = "straight") -> FlightWindows:
    """One flight (sorted by time) at the model rate, with its detected segments (``segments``
    given, or the detector's ``pieces``)."""
    k = block_factor(log_rate_hz(f), model_rate_hz)
    x = np.stack([f[c].to_numpy().astype(float) for c in WINDOW_COLUMNS])
    xd = decimate(x, k, angle_rows=(WINDOW_COLUMNS.index("psi_rad"),))
    w = None
    if all(c in f.columns for c in TARGETS[target]):
        w = decimate(np.stack([f[c].to_numpy() for c in TARGETS[target]]), k).T
    if segments is None:
        segments = detected_pieces(f, detector, pieces)
    # nearest model samples (a piece of 30 s stays 300 samples at 10 Hz; its edges move by
    # at most half a model sample, 0.05 s)
    spans = [(int(round(s.i_start / k)), min(xd.shape[1], int(round(s.i_end / k)))) for s in segments]
    return FlightWindows(int(f["flight_id"][0]), xd, w, [(a, b) for a, b in spans if b > a], k)


def windows(fw: FlightWindows, n: int, stride: int, spans: list[tuple[int, int]] | None = None):
    """(X [M, C, n], y [M, 3] or None, span index [M]) of every window of n samples at
    ``stride`` inside each span (default: the flight's segments)."""
    spans = fw.segments if spans is None else spans
    xs, ys, idx = [], [], []
    for j, (a, b) in enumerate(spans):
        for s in range(a, b - n + 1, stride):
            xs.append(fw.x[:, s:s + n])
            if fw.target_wind is not None:
                ys.append(fw.target_wind[s:s + n].mean(0))
            idx.append(j)
    C = fw.x.shape[0]
    X = np.stack(xs) if xs else np.zeros((0, C, n))
    y = (np.stack(ys) if ys else np.zeros((0, 3))) if fw.target_wind is not None else None
    return (X.astype(np.float32), (None if y is None else y.astype(np.float32)),
            np.asarray(idx, dtype=np.int64))


def dataset(df: pl.DataFrame, model_rate_hz: float, n: int, stride: int,
            detector: DetectorConfig = DEFAULT_DETECTOR, target: str = "total",
            pieces: str = "straight") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Training windows of every flight of ``df`` inside its ``pieces``: (X, y, flight id per
    window)."""
    X, Y, F = [], [], []
    for fid, f in flights(df):
        fw = prepare_flight(f, model_rate_hz, detector=detector, target=target, pieces=pieces)
        x, y, _ = windows(fw, n, stride)
        if len(x):
            X.append(x)
            Y.append(y)
            F.append(np.full(len(x), fid, dtype=np.int64))
    if not X:
        raise ValueError(f"no window fits in the detected {'segments' if pieces == 'straight' else 'pieces'} "
                         "of these flights")
    return np.concatenate(X), np.concatenate(Y), np.concatenate(F)
