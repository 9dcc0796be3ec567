"""``estimate_wind.py`` / ``wf-estimate-wind``: per steady segment of flight logs, the wind by
every method on the same (noisy) samples, against the truth.

    python scripts/estimate_wind.py --log data/flights_test --noise typical --out reports/flights
    python scripts/estimate_wind.py --log F.parquet --model runs/windowed/model.onnx --out DIR
    python scripts/estimate_wind.py --log flight.ulg --out DIR             # a real PX4 log
    python scripts/estimate_wind.py --log flight.bin --out DIR             # a real ArduPilot log
    python scripts/estimate_wind.py --log my.csv [--mapping my.toml] --out DIR   # any table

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
- ``ekf2_log``: EKF2's own wind when the log carries it (a PX4 log); ``ardupilot_ekf3_log`` /
  ``ardupilot_ekf2_log``: EKF3's / EKF2's own wind of an ArduPilot log (any ``wind_*_mps_M``
  columns a log carries are its method M);
- ``ekf_px4_scale``: the wind estimator of PX4's airspeed selector (wind N/E + airspeed
  scale, `wind_factory.flight.scale_ekf`) over the whole flight, averaged over the piece;
  its scale as ``airspeed_scale_ekf_px4_scale``;
- ``orbit_fit``: on orbit pieces (whole orbits of 360 deg of heading, `segments.split_orbits`),
  the circle fit of the GNSS ground-velocity hodograph (`wind_factory.estimation.orbit`):
  horizontal wind from GNSS velocity alone, ``airspeed_scale_orbit_fit`` from the pitot's
  mean against the radius; NaN on other pieces.

Pieces carry ``kind`` (straight or orbit); ``true_airspeed_scale`` (simulated logs) is the
piece's mean pitot reading over its mean true airspeed.

Each method declares the columns it needs (`wind_factory.flight.logs.requirements`; a CNN:
its ONNX metadata's ``input_columns``): every method the log can feed runs, the others are
listed in ``report.json`` under ``unavailable`` with the columns each lacked; a log that feeds
no method is refused (one line, exit 2).

Truth (simulated logs): ``true_wind_*`` is the piece's mean total wind (steady plus
turbulence: what the aircraft flew through) and ``true_wind_steady_*`` its steady wind.
Every log is used as it is (its own noise, recorded in a simulated log's metadata). ``--noise P``
(with ``--noise-seed``) adds noise to a noise-free simulated log only: asked of a noisy or a
real log it is refused (one line, exit 2), so a log's noise is never doubled.

Writes ``segments.parquet``, ``report.json`` (RMSE / MAE per method and component against
both truths, the mean-wind oracle's error (not a bound), detection precision and recall; ``flight_wind``: the
flight's wind by each method, the mean of its pieces with their spread, and the airspeed
scale where a method estimates one, `flight_wind`), ``report.md``, ``wind.png`` (truth and
estimates against time for one flight, segments shaded) and ``pieces.png`` (wind per piece
against time, coloured by the pieces' kind when they have one).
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
from wind_factory.cliargs import Parser, command, positive_float
from wind_factory.errors import InputError
from wind_factory.estimation import OrbitFitError, orbit_fit, wind_triangle_frame
from wind_factory.fileio import atomic_path
from wind_factory.flight.ekf import PRESETS, run_wind_ekf
from wind_factory.flight.log import flights
from wind_factory.flight.logs import requirements as req
from wind_factory.flight.logs.sources import SIMULATED, LoadedLog, load_any, with_requested_noise
from wind_factory.flight.scale_ekf import run_scale_ekf
from wind_factory.flight.segments import (
    DetectorConfig,
    Segment,
    detect_flight,
    detect_kinds,
    score,
    split_orbits,
    split_segments,
)

from .flight_report import write_report
from .flight_wind import flight_winds, pieces_figure
from .flight_wind import markdown as flight_wind_markdown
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


def ekf_columns(frames: list[pl.DataFrame], methods=tuple(EKF_METHODS)) -> list[dict[str, np.ndarray]]:
    """Per-sample EKF winds [T, 3] per EKF method, for each flight: all flights in one batch
    (padded with NaN to the longest, which the filter skips)."""
    if not methods:
        return [{} for _ in frames]
    T = max(f.height for f in frames)

    def pad(f, cols):
        a = np.full((T, len(cols)), np.nan)
        a[:f.height] = f.select(cols).to_numpy()
        return a
    t = np.stack([pad(f, ["time_s"])[:, 0] for f in frames])
    for row, f in zip(t, frames, strict=True):      # a clock that goes on over the padding (skipped samples)
        dt = np.median(np.diff(row[:f.height])) if f.height > 1 else 1.0
        row[f.height:] = row[f.height - 1] + dt * np.arange(1, T - f.height + 1)
    v = np.stack([pad(f, ["v_n_mps", "v_e_mps", "v_d_mps"]) for f in frames])
    other = [np.stack([pad(f, [c])[:, 0] for f in frames])
             for c in ("airspeed_mps", "phi_rad", "theta_rad", "psi_rad")]
    res = {m: run_wind_ekf(t, v, *other, PRESETS[p]) for m, p in EKF_METHODS.items() if m in methods}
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


def method_needs(models: list[Model]) -> dict[str, tuple[str, ...]]:
    """Every method this run could compute -> the log columns it needs."""
    from cnn.windowed import WINDOW_COLUMNS
    needs = {"wind_triangle": req.TRIANGLE_NEEDS, **{m: req.EKF_NEEDS for m in EKF_METHODS},
             "ekf_px4_scale": req.EKF_NEEDS, "orbit_fit": req.ORBIT_FIT_NEEDS}
    for m in models:
        cols = ("time_s",) + tuple(WINDOW_COLUMNS) if m.kind == "windowed" else tuple(m.meta["input_columns"])
        needs[m.method] = cols
    return needs


def log_methods(f: pl.DataFrame) -> list[str]:
    """Methods whose estimates the log itself carries (``wind_{n,e,d}_mps_M`` columns)."""
    return [c[len("wind_n_mps_"):] for c in f.columns
            if c.startswith("wind_n_mps_") and all(f"wind_{k}_mps_{c[11:]}" in f.columns for k in "ed")]


def _column_means(w: np.ndarray) -> np.ndarray:
    """Per column, the mean of the finite values (NaN for a column with none: a method with
    no vertical estimate): np.nanmean's arithmetic, without its empty-slice warning."""
    count = np.isfinite(w).sum(axis=0)
    return np.where(count > 0, np.nansum(w, axis=0) / np.maximum(count, 1), np.nan)


def _orbit_fit_row(piece: Segment, vel: np.ndarray, pitot: np.ndarray | None) -> dict:
    """The orbit fit's columns for one piece (NaN on a piece that is not a whole orbit)."""
    nan = dict(wind_n_mps_orbit_fit=np.nan, wind_e_mps_orbit_fit=np.nan, wind_d_mps_orbit_fit=np.nan,
               airspeed_scale_orbit_fit=np.nan)
    if piece.kind != "orbit":
        return nan
    try:
        v_d = vel[:, 2] if np.isfinite(vel[:, 2]).all() else None
        fit = orbit_fit(vel[:, 0], vel[:, 1], airspeed=pitot, v_d=v_d)
    except OrbitFitError:      # not a circle after all: no estimate
        return nan
    scale = fit.airspeed_scale if fit.airspeed_scale is not None else np.nan
    return dict(wind_n_mps_orbit_fit=fit.wind_n_mps, wind_e_mps_orbit_fit=fit.wind_e_mps,
                wind_d_mps_orbit_fit=np.nan, airspeed_scale_orbit_fit=scale)


def estimate_flight(f: pl.DataFrame, pieces: list[Segment], models: list[Model],
                    ekf: dict[str, np.ndarray], run: tuple[str, ...] | None = None) -> list[dict]:
    """One row per piece: flight, times, per-method means, truth means (``run``: the methods
    the log can feed; default all)."""
    per_sample: dict[str, np.ndarray] = {}
    if run is None or "wind_triangle" in run:
        per_sample["wind_triangle"] = wind_triangle_frame(f)
    per_sample.update(ekf)
    for lm in log_methods(f):
        per_sample[lm] = f.select([f"wind_{c}_mps_{lm}" for c in COMPONENT_LETTERS]).to_numpy()
    models = [m for m in models if run is None or m.method in run]
    for m in models:
        if m.kind != "windowed":
            per_sample[m.method] = trim_estimates(m, f)
    truth = {k: f.select([f"{k}_{c}_mps" for c in COMPONENT_LETTERS]).to_numpy()
             for k in ("true_wind", "true_wind_steady") if f"{k}_n_mps" in f.columns}
    win = {m.method: windowed_estimates(m, f, pieces) for m in models if m.kind == "windowed"}
    vel = np.column_stack([f[c].to_numpy() if c in f.columns else np.full(f.height, np.nan)
                           for c in ("v_n_mps", "v_e_mps", "v_d_mps")])
    pitot = f["airspeed_mps"].to_numpy() if "airspeed_mps" in f.columns else None
    sc = None
    if run is None or "ekf_px4_scale" in run:
        sc = run_scale_ekf(f["time_s"].to_numpy(), vel, pitot,
                           *(f[c].to_numpy() for c in ("phi_rad", "theta_rad", "psi_rad")))
        per_sample["ekf_px4_scale"] = sc.wind_ned_mps
    fit_orbits = run is None or "orbit_fit" in run
    rows = []
    for j, s in enumerate(pieces):
        sl = slice(s.i_start, s.i_end)
        row = {"flight_id": s.flight_id, "t_start_s": s.t_start_s, "t_end_s": s.t_end_s, "kind": s.kind}
        if sc is not None:
            scale = sc.airspeed_scale[sl]
            row["airspeed_scale_ekf_px4_scale"] = (float(np.nanmean(scale)) if np.isfinite(scale).any()
                                                   else np.nan)
        if fit_orbits:
            row.update(_orbit_fit_row(s, vel[sl], None if pitot is None else pitot[sl]))
        if "true_airspeed_mps" in f.columns and pitot is not None:
            true_v = f["true_airspeed_mps"].to_numpy()[sl]
            row["true_airspeed_scale"] = float(pitot[sl].mean() / true_v.mean())
        for method, w in per_sample.items():
            mean = _column_means(w[sl])
            for c, v in zip(COMPONENT_LETTERS, mean, strict=False):
                row[f"wind_{c}_mps_{method}"] = float(v)
        for method, w in win.items():
            for c, v in zip(COMPONENT_LETTERS, w[j], strict=False):
                row[f"wind_{c}_mps_{method}"] = float(v)
        for k, w in truth.items():
            for c, v in zip(COMPONENT_LETTERS, w[sl].mean(0), strict=True):
                row[f"{k}_{c}_mps"] = float(v)
        rows.append(row)
    return rows


def load_logs(path: Path, mapping: str | None, rate_hz: float | None = None,
              min_duration_s: float = 0.0) -> LoadedLog:
    """The log as `wind_factory.flight.logs.sources.load_any` reads it."""
    return load_any(path, mapping=mapping, rate_hz=rate_hz, min_duration_s=min_duration_s)


def build_parser() -> Parser:
    p = Parser(prog="estimate_wind", description="Steady segments of flight logs and the wind per segment by "
               "every method (wind triangle, EKFs, CNNs), against the truth.")
    p.add_argument("--log", required=True, help="a flight log (.parquet), a folder of them, a PX4 .ulg, an "
                   "ArduPilot .bin, or any .csv/.parquet table (schema names, or --mapping)")
    p.add_argument("--model", action="append", default=[], help="an exported CNN (.onnx); repeatable")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--noise", default=None, help="noise profile to add to a noise-free simulated log "
                   "(default: none; every log is used as it is)")
    p.add_argument("--noise-seed", type=int, default=0, help="noise seed (default 0)")
    p.add_argument("--segment-s", type=positive_float, default=30.0, help="piece length [s] (default 30)")
    p.add_argument("--mapping", default=None, help="mapping file: of a .csv/.parquet table (flight/README.md,"
                   " 'Generic logs'), or of a ULog (default: the bundled fixed-wing one)")
    p.add_argument("--rate-hz", type=positive_float, default=None,
                   help="resampling rate of a .csv/.parquet/.bin/.ulg log (default: the log's median rate)")
    p.add_argument("--figure-flight", type=int, default=None,
                   help="flight shown in the figure (default: the first)")
    return p


@command("estimate_wind")
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    out = Path(args.out)
    t0 = time.perf_counter()
    try:
        models = [load_model(m) for m in args.model]
        loaded = with_requested_noise(load_logs(Path(args.log), args.mapping, args.rate_hz, args.segment_s),
                                      args.noise, args.noise_seed)
        df = loaded.df
        present = req.present_columns(df)
        run, unavailable = req.split(method_needs(models), present)
        if not run and not log_methods(df):
            raise InputError(f"{args.log} feeds no method: " + "; ".join(
                f"{u.method} lacks {', '.join(u.missing)}" for u in unavailable))
        lack = [c for c in req.DETECTOR_NEEDS if c not in present]
        if lack:
            raise InputError(f"{args.log}: the segment detector needs column(s) {', '.join(lack)}")
        rows, detected, settled, n_segments, dt = [], [], [], 0, None
        figure_data = None
        all_flights = list(flights(df))
        if max(f["time_s"][-1] - f["time_s"][0] for _, f in all_flights) < args.segment_s - 1e-9:
            raise InputError(f"{args.log}: every flight is shorter than one piece ({args.segment_s:g} s)")
        ekfs = ekf_columns([f for _, f in all_flights], [m for m in run if m in EKF_METHODS])
        for (fid, f), ekf in zip(all_flights, ekfs, strict=True):
            rate = log_rate_hz(f)
            dt = 1.0 / rate
            segs, mask = detect_flight(f, DetectorConfig())
            n_segments += len(segs)
            if "mission_settled" in f.columns:
                detected.append(mask)
                settled.append(f["mission_settled"].to_numpy())
            pieces = split_segments(segs, args.segment_s, rate)
            pieces = sorted(pieces + split_orbits(f, detect_kinds(f)[0]), key=lambda s: s.i_start)
            flight_rows = estimate_flight(f, pieces, models, ekf, tuple(run))
            rows += flight_rows
            if figure_data is None and (args.figure_flight is None or args.figure_flight == fid):
                figure_data = (fid, f, segs, flight_rows)
    except (InputError, ValueError) as exc:
        sys.stderr.write(f"estimate_wind: error: {' '.join(str(exc).split())}\n")
        return 2
    if not rows:
        sys.stderr.write(f"estimate_wind: error: no steady segment of {args.segment_s:g} s found in "
                         f"{args.log}\n")
        return 2
    seg = pl.DataFrame(rows)
    detection = (score(np.concatenate(detected), np.concatenate(settled), dt, n_segments).to_dict()
                 if detected else None)
    out.mkdir(parents=True, exist_ok=True)
    with atomic_path(out / "segments.parquet") as tmp:
        seg.write_parquet(tmp)
    added = loaded.info.get("noise_added")
    info = {"log": str(args.log), "reader": loaded.kind + "/" + loaded.reader,
            "models": [str(m) for m in args.model],
            "noise": added["profile"] if added else _own_noise(loaded),
            "noise_seed": added["seed"] if added else None,
            "log_noise": [{"file": f, "profile": p, "seed": s} for f, p, s in loaded.noise],
            "segment_s": args.segment_s,
            "detector": DetectorConfig().to_dict(), "detection": detection,
            "wall_s": time.perf_counter() - t0,
            "flights": int(df["flight_id"].n_unique())}
    winds = flight_winds(seg)
    extra = {"flight_wind": [w.to_dict() for w in winds], "unavailable": [u.to_dict() for u in unavailable]}
    md = "".join(f"- {u.method}: not run, the log lacks {', '.join(u.missing)}\n" for u in unavailable)
    report = write_report(out, seg, info, figure_data, extra=extra, extra_md=flight_wind_markdown(winds)
                          + (f"## Methods this log cannot feed\n\n{md}\n" if md else ""))
    pieces_figure(out / "pieces.png", seg, figure_data[0] if figure_data else int(seg["flight_id"][0]))
    print(report["summary"])
    return 0


def _own_noise(loaded: LoadedLog) -> str:
    """The noise the log carries: its recorded profile(s), or 'its own' for a real log."""
    profiles = sorted({p for _, p, _ in loaded.noise if p is not None})
    return ", ".join(profiles) if profiles and loaded.kind == SIMULATED else "the log's own (real log)"


if __name__ == "__main__":
    raise SystemExit(main())
