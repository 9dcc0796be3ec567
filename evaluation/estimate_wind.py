"""``estimate_wind.py`` / ``wf-estimate-wind``: per steady segment of flight logs, the wind by
every method on the same (noisy) samples, against the truth.

    python scripts/estimate_wind.py --log data/flights_test --noise typical --out reports/flights
    python scripts/estimate_wind.py --log F.parquet --model runs/windowed/model.onnx --out DIR
    python scripts/estimate_wind.py --log flight.ulg --out DIR             # a real PX4 log

Pipeline (the paper's Fig. 1): the detector (`wind_factory.flight.segments`) finds the
steady segments from the measured signals; each is cut into ``--segment-s`` pieces (30 s);
per piece, per method, the mean estimate:

- ``wind_triangle``: the estimation issue's wind triangle (alpha = beta = 0) per sample;
- ``ekf_px4`` / ``ekf_ardupilot`` / ``ekf_px4_3d``: the wind EKF (`wind_factory.flight.ekf`)
  run over the whole flight with PX4 EKF2's / ArduPilot EKF3's defaults (and the 3-D
  variant), its output averaged over the piece;
- ``windowed_cnn`` (``--model`` of kind 'windowed'): the windowed CNN on the windows that
  tile the piece (30 s = three 10-s windows), averaged;
- ``trim_cnn`` (``--model`` of any other kind: a trim model exported by ``train_cnn.py``,
  fed its ``input_columns`` by name per sample), averaged: the issue-11 CNN;
- ``ekf2_log``: EKF2's own wind when the log carries it (a PX4 log).

Truth (simulated logs): ``true_wind_*`` is the piece's mean total wind (steady plus
turbulence: what the aircraft flew through) and ``true_wind_steady_*`` its steady wind.
Simulated logs are read noise-free (their measured columns copy the truth) and get
``--noise`` (default typical) with ``--noise-seed``; a real log is used as it is.

Writes ``segments.parquet``, ``report.json`` (RMSE / MAE per method and component against
both truths, the turbulence floor, detection precision and recall), ``report.md`` and
``wind.png`` (truth and estimates against time for one flight, segments shaded).
Without ``--model`` the baselines alone.
"""
from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import polars as pl

from cnn.columns import COMPONENT_LETTERS
from wind_factory.cliargs import Parser, positive_float
from wind_factory.errors import InputError
from wind_factory.estimation import wind_triangle_frame
from wind_factory.fileio import atomic_path
from wind_factory.flight.ekf import PRESETS, run_wind_ekf
from wind_factory.flight.log import flights, read_log
from wind_factory.flight.noise import apply_noise, check_profile
from wind_factory.flight.segments import DetectorConfig, Segment, detect_flight, score, split_segments
from wind_factory.flight.ulog import EKF2_METHOD, read_ulog

from .flight_report import write_report
from .flight_windows import log_rate_hz

EKF_METHODS = {"ekf_px4": "px4_ekf2", "ekf_ardupilot": "ardupilot_ekf3", "ekf_px4_3d": "px4_ekf2_3d"}


@dataclass
class Model:
    kind: str
    session: object
    meta: dict

    @property
    def method(self) -> str:
        return "windowed_cnn" if self.kind == "windowed" else "trim_cnn"


def load_model(path: str | Path) -> Model:
    import onnxruntime as ort
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"--model {path}: no such file")
    try:
        sess = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    except Exception as exc:  # onnxruntime's own error types
        raise ValueError(f"--model {path}: not an ONNX model ({' '.join(str(exc).split())[:100]})") from None
    raw = sess.get_modelmeta().custom_metadata_map.get("wind_factory")
    if raw is None:
        raise ValueError(f"--model {path}: no wind_factory metadata (input columns) in the model")
    meta = json.loads(raw)
    if "input_columns" not in meta:
        raise ValueError(f"--model {path}: its metadata does not say which columns it takes")
    return Model(meta.get("kind", "trim"), sess, meta)


def _run(model: Model, x: np.ndarray) -> np.ndarray:
    s = model.session
    return s.run(None, {s.get_inputs()[0].name: x.astype(np.float32)})[0]


def ekf_columns(frames: list[pl.DataFrame]) -> list[dict[str, np.ndarray]]:
    """Per-sample EKF winds [T, 3] per EKF method, for each flight: all flights in one batch
    (padded with NaN to the longest, which the filter skips)."""
    T = max(f.height for f in frames)

    def pad(f, cols):
        a = np.full((T, len(cols)), np.nan)
        a[:f.height] = f.select(cols).to_numpy()
        return a
    t = np.stack([pad(f, ["time_s"])[:, 0] for f in frames])
    for row, f in zip(t, frames):      # a clock that goes on over the padding (skipped samples)
        dt = np.median(np.diff(row[:f.height])) if f.height > 1 else 1.0
        row[f.height:] = row[f.height - 1] + dt * np.arange(1, T - f.height + 1)
    v = np.stack([pad(f, ["v_n_mps", "v_e_mps", "v_d_mps"]) for f in frames])
    other = [np.stack([pad(f, [c])[:, 0] for f in frames]) for c in ("airspeed_mps", "phi_rad", "theta_rad", "psi_rad")]
    res = {m: run_wind_ekf(t, v, *other, PRESETS[p]) for m, p in EKF_METHODS.items()}
    return [{m: w[i, :f.height] for m, w in res.items()} for i, f in enumerate(frames)]


def windowed_estimates(model: Model, f: pl.DataFrame, pieces: list[Segment]) -> np.ndarray:
    """Mean windowed-CNN estimate per piece [P, 3] (NaN where no window fits)."""
    from .flight_windows import prepare_flight, windows
    n, rate = int(model.meta["window"]), float(model.meta["rate_hz"])
    fw = prepare_flight(f, rate, segments=pieces)
    X, _, idx = windows(fw, n, n, spans=fw.segments)     # tiles: every sample weighs the same
    out = np.full((len(pieces), 3), np.nan)
    if len(X):
        p = _run(model, X)
        for j in range(len(pieces)):
            if np.any(idx == j):
                out[j] = p[idx == j].mean(0)
    return out


def trim_estimates(model: Model, f: pl.DataFrame) -> np.ndarray:
    cols = model.meta["input_columns"]
    missing = [c for c in cols if c not in f.columns]
    if missing:
        raise ValueError(f"--model takes column(s) the log lacks: {', '.join(missing)}")
    return _run(model, f.select(cols).to_numpy())


def estimate_flight(f: pl.DataFrame, pieces: list[Segment], models: list[Model],
                    ekf: dict[str, np.ndarray]) -> list[dict]:
    """One row per piece: flight, times, per-method means, truth means."""
    per_sample: dict[str, np.ndarray] = {"wind_triangle": wind_triangle_frame(f)}
    per_sample.update(ekf)
    if all(f"wind_{c}_mps_{EKF2_METHOD}" in f.columns for c in COMPONENT_LETTERS):
        per_sample[EKF2_METHOD] = f.select([f"wind_{c}_mps_{EKF2_METHOD}"
                                            for c in COMPONENT_LETTERS]).to_numpy()
    for m in models:
        if m.kind != "windowed":
            per_sample[m.method] = trim_estimates(m, f)
    truth = {k: f.select([f"{k}_{c}_mps" for c in COMPONENT_LETTERS]).to_numpy()
             for k in ("true_wind", "true_wind_steady") if f"{k}_n_mps" in f.columns}
    win = {m.method: windowed_estimates(m, f, pieces) for m in models if m.kind == "windowed"}
    rows = []
    for j, s in enumerate(pieces):
        sl = slice(s.i_start, s.i_end)
        row = {"flight_id": s.flight_id, "t_start_s": s.t_start_s, "t_end_s": s.t_end_s}
        for method, w in per_sample.items():
            mean = np.nanmean(w[sl], axis=0) if np.isfinite(w[sl]).any() else np.full(3, np.nan)
            for c, v in zip(COMPONENT_LETTERS, mean):
                row[f"wind_{c}_mps_{method}"] = float(v)
        for method, w in win.items():
            for c, v in zip(COMPONENT_LETTERS, w[j]):
                row[f"wind_{c}_mps_{method}"] = float(v)
        for k, w in truth.items():
            for c, v in zip(COMPONENT_LETTERS, w[sl].mean(0)):
                row[f"{k}_{c}_mps"] = float(v)
        rows.append(row)
    return rows


def load_logs(path: Path, mapping: str | None) -> tuple[pl.DataFrame, bool]:
    """(log frame, simulated?)."""
    if path.suffix.lower() == ".ulg":
        return read_ulog(path, mapping=mapping)[0], False
    df = read_log(path, require_truth=False)
    return df, "true_wind_n_mps" in df.columns


def build_parser() -> Parser:
    p = Parser(prog="estimate_wind", description="Steady segments of flight logs and the wind per segment by "
               "every method (wind triangle, EKFs, CNNs), against the truth.")
    p.add_argument("--log", required=True, help="a flight log (.parquet), a folder of them, or a PX4 .ulg")
    p.add_argument("--model", action="append", default=[], help="an exported CNN (.onnx); repeatable")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--noise", default="typical", help="noise profile for simulated logs (default typical)")
    p.add_argument("--noise-seed", type=int, default=0, help="noise seed (default 0)")
    p.add_argument("--segment-s", type=positive_float, default=30.0, help="piece length [s] (default 30)")
    p.add_argument("--mapping", default=None, help="ULog mapping file (default: the bundled fixed-wing one)")
    p.add_argument("--figure-flight", type=int, default=None, help="flight shown in the figure (default: the first)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    out = Path(args.out)
    t0 = time.perf_counter()
    try:
        models = [load_model(m) for m in args.model]
        df, simulated = load_logs(Path(args.log), args.mapping)
        if simulated:
            check_profile(args.noise)
            df = apply_noise(df, args.noise, seed=args.noise_seed)
        rows, detected, settled, n_segments, dt = [], [], [], 0, None
        figure_data = None
        all_flights = list(flights(df))
        ekfs = ekf_columns([f for _, f in all_flights])
        for (fid, f), ekf in zip(all_flights, ekfs):
            rate = log_rate_hz(f)
            dt = 1.0 / rate
            segs, mask = detect_flight(f, DetectorConfig())
            n_segments += len(segs)
            if "mission_settled" in f.columns:
                detected.append(mask)
                settled.append(f["mission_settled"].to_numpy())
            pieces = split_segments(segs, args.segment_s, rate)
            flight_rows = estimate_flight(f, pieces, models, ekf)
            rows += flight_rows
            if figure_data is None and (args.figure_flight is None or args.figure_flight == fid):
                figure_data = (fid, f, segs, flight_rows)
    except (InputError, ValueError) as exc:
        sys.stderr.write(f"estimate_wind: error: {' '.join(str(exc).split())}\n")
        return 2
    if not rows:
        sys.stderr.write(f"estimate_wind: error: no steady segment of {args.segment_s:g} s found in {args.log}\n")
        return 2
    seg = pl.DataFrame(rows)
    detection = (score(np.concatenate(detected), np.concatenate(settled), dt, n_segments).to_dict()
                 if detected else None)
    out.mkdir(parents=True, exist_ok=True)
    with atomic_path(out / "segments.parquet") as tmp:
        seg.write_parquet(tmp)
    info = {"log": str(args.log), "models": [str(m) for m in args.model], "noise": args.noise if simulated else None,
            "noise_seed": args.noise_seed if simulated else None, "segment_s": args.segment_s,
            "detector": DetectorConfig().to_dict(), "detection": detection, "wall_s": time.perf_counter() - t0,
            "flights": int(df["flight_id"].n_unique())}
    report = write_report(out, seg, info, figure_data)
    print(report["summary"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
