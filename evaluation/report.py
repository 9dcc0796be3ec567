"""``wf-evaluate-estimators``: the CNN beside the estimators a user already has, on the same
test rows and the same noisy inputs, at several noise scales, with the error-propagation
floor.

    python scripts/evaluate_estimators.py --data D --model RUN/model.onnx --noise typical \\
        --noise-scale 0 0.5 1 2 --out DIR [--noise-seed S] [--split RUN/split.json]

- test rows (`choose_rows`): on the run's own training data (the model's recorded content
  sha256 of the rows it trained on equals the data's, `cnn.data.content_sha256`) the
  ``test`` ids of the run's ``split.json`` (default: beside the model); on any other
  dataset, or with ``--all-rows``, every row is held out and scored, less, when the data
  draws its samples like the training data (`cnn.data.draws_sha256`: same seed, ranges and
  airframe, so a shared ``sample_id`` is the same sample), the run's training and
  validation samples. A run without a recorded hash gets the split's test ids. The report
  (``data.rows_scored``) says which rows and why. The training mean and OLS are fitted on
  the split's ``train`` ids where the data holds the training samples (OLS on the noisy
  training rows of the same scale, on the model's own features and frame when the model
  has one), else they are unavailable;
- noise: the profile at each scale, one fixed draw per scale (seed ``--noise-seed``, label
  ``"test"``: the draw `wf-train-cnn` evaluates with, at scale 1); the classical estimators
  get the same noisy rows; the inversion weights with the scaled profile;
- methods: ``cnn`` (the exported model, by its ``input_columns``), ``wind_triangle``,
  ``wind_triangle_ideal``, ``model_inversion``, ``ols``, ``train_mean``;
- writes ``report.json`` (``noise``, ``results``, ``floor``, and the sections below),
  ``report.md`` and the figures ``rmse_vs_noise_scale.png`` and ``error_vs_heading.png``.

Bad input (missing file or columns, unknown profile, no split) is one line, exit code 2.
"""
from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from cnn.baselines import MeanBaseline, OLSBaseline, classical_predictions, floor_metrics
from cnn.columns import COMPONENTS, ID_COLUMN, OUTPUT_COLUMNS
from cnn.data import DataError, load_trim_frame, read_split
from cnn.metrics import error_metrics, horizontal_rmse, sector_rmse
from cnn.noisy import EXTRA_COLUMNS
from wind_factory.cliargs import Parser, command
from wind_factory.errors import InputError
from wind_factory.sensors import apply_noise, derive_seed, load_profile

__all__ = ["MethodResult", "FloorResult", "SectorResult", "Report", "evaluate", "main", "METHODS"]

PROG = "wf-evaluate-estimators"
METHODS: tuple[str, ...] = ("cnn", "wind_triangle", "wind_triangle_ideal", "model_inversion", "ols",
                            "train_mean")


@dataclass
class MethodResult:
    method: str
    noise_scale: float
    rmse_mps: dict[str, float]
    mae_mps: dict[str, float]
    bias_mps: dict[str, float]
    n: int


@dataclass
class FloorResult:
    noise_scale: float
    rmse_mps: dict[str, float] | None
    measurements: list[str] = field(default_factory=list)
    note: str | None = None


@dataclass
class SectorResult:
    method: str
    noise_scale: float
    sectors: list[dict]
    max_ratio_to_all: dict[str, float]


@dataclass
class Report:
    noise: str
    results: list[MethodResult]
    floor: list[FloorResult]
    heading_sectors: list[SectorResult]
    unavailable: dict[str, str]
    uses: dict[str, list[str]]
    data: dict[str, Any]
    model: dict[str, Any]
    noise_profile: dict[str, Any]
    timing: dict[str, Any]
    notes: list[str]

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def result(self, method: str, scale: float) -> MethodResult | None:
        return next((r for r in self.results if r.method == method and r.noise_scale == scale), None)


def _frame_tools(model_path: Path):
    """(exported model, features fn, to-frame fn, from-frame fn) for OLS in the model's frame:
    rebuilt from the checkpoint beside the model when there is one, else identity."""
    from cnn.export import load_exported

    em = load_exported(model_path)
    ident = (lambda x: x, lambda x, y: y, lambda x, y: y)
    ckpt_path = model_path.parent / "ckpt.pt"
    if not ckpt_path.is_file():
        return em, ident
    from cnn.checkpoint import load_checkpoint
    from cnn.framing import features_np, from_frame_np, to_frame_np

    model, _ = load_checkpoint(ckpt_path)
    return em, (lambda x: features_np(model, x), lambda x, y: to_frame_np(model, x, y),
                lambda x, y: from_frame_np(model, x, y))


def _max_ratio(sectors: list[dict], overall: dict[str, float]) -> dict[str, float]:
    """max over sectors of |sector RMSE / all-heading RMSE - 1| per component, 'all' and
    'horizontal' (north and east pooled: the rotation-invariant measure)."""
    out = {}
    for c in (*COMPONENTS, "all", "horizontal"):
        vals = [s["rmse_mps"][c] for s in sectors if "rmse_mps" in s]
        out[c] = float(max(abs(v / overall[c] - 1.0) for v in vals)) if vals and overall[c] > 0 else math.nan
    return out


@dataclass
class RowChoice:
    """Which rows are scored (``test``) and which fit the baselines (``train``; none on a
    held-out dataset without the training samples), and why."""
    held_out: bool
    which: str
    reason: str
    test: np.ndarray
    train: np.ndarray

    def describe(self) -> dict[str, Any]:
        return {"held_out": self.held_out, "which": self.which, "reason": self.reason,
                "n": int(self.test.sum())}


def choose_rows(df: pl.DataFrame, split, meta: dict, data: str | Path, columns: Sequence[str], *,
                all_rows: bool = False) -> RowChoice:
    """The rows to score (module docstring): the split's test ids on the run's own training
    data, every row of a held-out dataset."""
    from cnn.data import content_sha256, draws_sha256

    m_tr, m_va, m_te = split.masks(df.get_column(ID_COLUMN).to_numpy())
    split_ids = "the split's test ids"
    recorded = meta.get("trained_on_sha256")
    if not all_rows and recorded is None:
        return RowChoice(False, split_ids, "the run records no content hash of its training data "
                         "(trained before it was recorded): the split's test ids", m_te, m_tr)
    if not all_rows:
        trained = df
        for k, v in (meta.get("trained_on_filters") or {}).items():
            if k in trained.columns:
                trained = trained.filter(pl.col(k).cast(pl.String) == v)
        sha = content_sha256(trained, columns)
        if sha == recorded:
            return RowChoice(False, split_ids, f"the data is the run's training data (content sha256 "
                             f"{sha[:12]}): its split's test rows, never trained on", m_te, m_tr)
        reason = (f"the data is not the run's training data (content sha256 {sha[:12]}, the run's "
                  f"{recorded[:12]}): every row is held out")
    else:
        reason = "--all-rows: every row is held out"
    everything = np.ones(df.height, dtype=bool)
    draws = meta.get("trained_on_draws_sha256")
    if draws is None or draws_sha256(data) != draws:
        return RowChoice(True, "all rows", reason, everything, np.zeros(df.height, dtype=bool))
    seen = m_tr | m_va
    if all_rows:
        return RowChoice(True, "all rows", f"{reason} (as asked: {int(seen.sum())} of them are samples the "
                         f"run trained or validated on, the data drawing its samples like the training data)",
                         everything, m_tr)
    return RowChoice(True, "all rows less the run's training and validation samples",
                     f"{reason}; the data draws its samples like the training data (same seed, ranges and "
                     f"airframe), so the {int(seen.sum())} rows with the run's training or validation "
                     f"sample_ids are those samples and are left out", ~seen, m_tr)


def evaluate(data: str | Path, model_path: str | Path, *, noise: str = "typical",
             scales: Sequence[float] = (0.0, 0.5, 1.0, 2.0), noise_seed: int = 0,
             split_path: str | Path | None = None, sector_deg: float = 60.0,
             all_rows: bool = False) -> tuple[Report, dict]:
    """Run every method at every scale; returns the report and the arrays the figures need."""
    model_path = Path(model_path)
    if not model_path.is_file():
        raise DataError(f"{model_path}: no such model file")
    profile = load_profile(noise)
    split_path = Path(split_path) if split_path else model_path.parent / "split.json"
    if not split_path.is_file():
        raise DataError(f"{split_path}: no split file (the run's split.json keeps train and test apart; "
                        f"pass --split)")
    split = read_split(split_path)
    try:
        em, (feats, to_frame, from_frame) = _frame_tools(model_path)
    except Exception as exc:
        raise DataError(f"{model_path}: cannot load model ({' '.join(str(exc).split())[:200]})") from None
    columns = em.input_columns
    df, info = load_trim_frame(data, input_columns=columns, optional=EXTRA_COLUMNS)
    rows = choose_rows(df, split, em.metadata, data, columns, all_rows=all_rows)
    m_tr, m_te = rows.train, rows.test
    if not m_te.any():
        raise DataError(f"{data}: no row to score ({rows.reason})")
    train, test = df.filter(pl.Series(m_tr)), df.filter(pl.Series(m_te))
    y_tr, y_te = train.select(OUTPUT_COLUMNS).to_numpy(), test.select(OUTPUT_COLUMNS).to_numpy()
    notes = list(info["notes"])
    results: list[MethodResult] = []
    floors: list[FloorResult] = []
    sectors: list[SectorResult] = []
    unavailable: dict[str, str] = {}
    uses: dict[str, list[str]] = {"cnn": list(columns), "ols": list(columns), "train_mean": []}
    timing: dict[str, Any] = {}
    heading = test.get_column("psi_rad").to_numpy() if "psi_rad" in test.columns else None
    errors_by_scale: dict[float, dict[str, np.ndarray]] = {}
    fit_baselines = train.height > 0
    if fit_baselines:
        mean = MeanBaseline().fit(np.zeros((train.height, 1)), y_tr)
    else:
        for m in ("ols", "train_mean"):
            unavailable[m] = "fitted on the run's training rows, which this held-out data does not hold"
    for s in scales:
        s = float(s)
        noisy = apply_noise(test, profile, derive_seed(noise_seed, "test"), scale=s) if s else test
        noisy_tr = apply_noise(train, profile, derive_seed(noise_seed, "train", 1), scale=s) if s else train
        x_te = noisy.select(columns).to_numpy()
        x_tr = noisy_tr.select(columns).to_numpy()
        preds: dict[str, np.ndarray] = {"cnn": em.predict(x_te.astype(np.float32)).astype(np.float64)}
        t0 = time.perf_counter()
        classical = classical_predictions(noisy, profile.scaled(s), input_columns=columns)
        timing.setdefault("classical_s", {})[str(s)] = time.perf_counter() - t0
        for m in ("wind_triangle", "wind_triangle_ideal", "model_inversion"):
            if isinstance(classical[m], np.ndarray):
                preds[m] = classical[m]
            else:
                unavailable[m] = classical[m]
            uses[m] = classical["uses"][m]
        if classical.get("model_inversion_note") and classical["model_inversion_note"] not in notes:
            notes.append(f"model_inversion: {classical['model_inversion_note']}")
        if fit_baselines:
            ols = OLSBaseline().fit(feats(x_tr), to_frame(x_tr, y_tr))
            preds["ols"] = from_frame(x_te, ols.predict(feats(x_te)))
            preds["train_mean"] = mean.predict(x_te)
        errors_by_scale[s] = {}
        for m in METHODS:
            if m not in preds:
                continue
            em_ = error_metrics(y_te, preds[m])
            results.append(MethodResult(m, s, em_["rmse_mps"], em_["mae_mps"], em_["bias_mps"],
                                        em_["n_samples"]))
            errors_by_scale[s][m] = preds[m] - y_te
            if heading is not None:
                sec = sector_rmse(heading, preds[m] - y_te, width_deg=sector_deg)
                overall = {**em_["rmse_mps"], "horizontal": horizontal_rmse(preds[m] - y_te)}
                sectors.append(SectorResult(m, s, sec, _max_ratio(sec, overall)))
        fl = floor_metrics(test, profile, input_columns=columns, scale=s)
        floors.append(FloorResult(s, fl.get("rmse_mps"), fl.get("measurements", []),
                                  fl.get("note") or fl.get("unavailable")))
    meta = em.metadata
    report = Report(
        noise=profile.name, results=results, floor=floors, heading_sectors=sectors, unavailable=unavailable,
        uses=uses,
        data={"path": str(data), "rows_used": int(df.height), "n_test": int(test.height),
              "n_train": int(train.height), "split": str(split_path), "rows_scored": rows.describe(),
              "lateral_mode": (sorted(set(test.get_column("lateral_mode").to_list()))
                               if "lateral_mode" in test.columns else None),
              "backend": (sorted(set(test.get_column("backend").to_list()))
                          if "backend" in test.columns else None)},
        model={"path": str(model_path), "input_columns": columns, "frame": meta.get("frame", "ned"),
               "inputs": meta.get("inputs"), "trained_noise": meta.get("noise"),
               "trained_on": meta.get("trained_on")},
        noise_profile={**profile.to_dict(), "seed": int(noise_seed), "scales": [float(s) for s in scales]},
        timing=timing, notes=notes)
    return report, {"errors": errors_by_scale, "heading": heading}


def _fmt(v: float | None) -> str:
    return "-" if v is None or not np.isfinite(v) else f"{v:.3f}"


def markdown(report: Report) -> str:
    """A readable summary: RMSE per method, component and scale; the floor; the CNN's ratio
    to the floor and to the wind triangle; the heading-sector spread."""
    scales = report.noise_profile["scales"]
    lines = [f"# Wind estimators on {report.data['path']}", "",
             f"Model `{report.model['path']}` ({report.model['inputs'] or '?'} inputs, "
             f"{report.model['frame']} frame, trained with noise `{report.model['trained_noise']}`); "
             f"test rows {report.data['n_test']} "
             f"(split {report.data['split']}; {report.data['rows_scored']['which']}: "
             f"{report.data['rows_scored']['reason']}); lateral mode {report.data['lateral_mode']}, backend "
             f"{report.data['backend']}.", "",
             f"Noise profile `{report.noise}` (seed {report.noise_profile['seed']}), scales {scales}. "
             f"RMSE in m/s per component (north / east / down / all).", "",
             "| method | " + " | ".join(f"scale {s:g}" for s in scales) + " |",
             "|---|" + "---|" * len(scales)]
    rows = list(METHODS) + ["floor"]
    for m in rows:
        cells = []
        for s in scales:
            if m == "floor":
                f = next((x for x in report.floor if x.noise_scale == s), None)
                r = f.rmse_mps if f else None
            else:
                res = report.result(m, s)
                r = res.rmse_mps if res else None
            cells.append("-" if not r else " / ".join(_fmt(r[c]) for c in (*COMPONENTS, "all")))
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    lines += ["", "CNN / floor and CNN / wind_triangle (north / east / down):", ""]
    for s in scales:
        cnn, tri = report.result("cnn", s), report.result("wind_triangle", s)
        f = next((x for x in report.floor if x.noise_scale == s), None)
        parts = []
        if cnn and f and f.rmse_mps and all(f.rmse_mps[c] > 0 for c in COMPONENTS):
            parts.append("floor " + " / ".join(f"{cnn.rmse_mps[c] / f.rmse_mps[c]:.2f}" for c in COMPONENTS))
        if cnn and tri:
            parts.append("triangle "
                         + " / ".join(f"{cnn.rmse_mps[c] / tri.rmse_mps[c]:.2f}" for c in COMPONENTS))
        if parts:
            lines.append(f"- scale {s:g}: " + "; ".join(parts))
    lines += ["", "Heading sectors: largest |sector RMSE / all-heading RMSE - 1| (horizontal = north and "
              "east pooled, the rotation-invariant measure / down; north / east alone for reference: an "
              "error mostly along the nose is 'north' at heading 0 and 'east' at 90), sectors of the true "
              "heading; the heading-invariance test asks <= 0.25:", ""]
    for sec in report.heading_sectors:
        if sec.noise_scale in (0.0, 1.0) and not (sec.method == "model_inversion" and sec.noise_scale == 0.0):
            r = sec.max_ratio_to_all
            lines.append(f"- {sec.method}, scale {sec.noise_scale:g}: horizontal {_fmt(r['horizontal'])}, "
                         f"down {_fmt(r['down'])} (north {_fmt(r['north'])}, east {_fmt(r['east'])})")
    if report.unavailable:
        lines += ["", "Not run: " + "; ".join(f"{k}: {v}" for k, v in report.unavailable.items())]
    lines += ["", "What each method read: " + "; ".join(f"{k}: {', '.join(v) or '(the training mean)'}"
                                                       for k, v in report.uses.items())]
    for f in report.floor:
        if f.note:
            lines.append(f"\nFloor note: {f.note}")
            break
    if report.notes:
        lines += ["", "Notes: " + "; ".join(report.notes)]
    return "\n".join(lines) + "\n"


def write(report: Report, arrays: dict, out: str | Path) -> list[Path]:
    from evaluation.figures import save_figures

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / ".report.json.tmp"
    tmp.write_text(json.dumps(report.to_dict(), indent=2) + "\n")
    tmp.replace(out / "report.json")
    (out / "report.md").write_text(markdown(report))
    return [out / "report.json", out / "report.md", *save_figures(out, report, arrays)]


@command(PROG)
def main(argv: Sequence[str] | None = None) -> int:
    p = Parser(prog=PROG, description="Every wind estimator on the same test rows and the same noisy inputs, "
                                      "at several noise scales, with the error-propagation floor.")
    p.add_argument("--data", required=True,
                   help="trim table (.parquet or .csv): the run's training data (its split's test rows are "
                        "scored) or a held-out dataset (every row)")
    p.add_argument("--model", required=True, help="exported model (RUN/model.onnx or RUN/model.pt)")
    p.add_argument("--noise", default="typical", metavar="NAME|FILE",
                   help="noise profile (none, typical, conservative, or a TOML file; default typical)")
    p.add_argument("--noise-scale", type=float, nargs="+", default=[0.0, 0.5, 1.0, 2.0], metavar="S",
                   help="noise scales (every sigma times S; default 0 0.5 1 2)")
    p.add_argument("--noise-seed", type=int, default=0, metavar="S",
                   help="noise seed (default 0; a run's test draw uses its --noise-seed, default its --seed)")
    p.add_argument("--split", default=None, help="split.json (default: beside the model)")
    p.add_argument("--all-rows", action="store_true",
                   help="score every row as held out (default: decided by the run's training-data hash)")
    p.add_argument("--sector-deg", type=float, default=60.0, help="heading sector width [deg] (default 60)")
    p.add_argument("--out", required=True, help="report folder")
    a = p.parse_args(argv)
    if any(not (s >= 0 and math.isfinite(s)) for s in a.noise_scale):
        print(f"{PROG}: error: --noise-scale: every scale must be a finite number >= 0", file=sys.stderr)
        return 2
    try:
        report, arrays = evaluate(a.data, a.model, noise=a.noise, scales=a.noise_scale,
                                  noise_seed=a.noise_seed,
                                  split_path=a.split, sector_deg=a.sector_deg, all_rows=a.all_rows)
        files = write(report, arrays, a.out)
    except (InputError, OSError) as exc:
        print(f"{PROG}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    print(markdown(report))
    print(f"{PROG}: wrote {', '.join(str(f) for f in files)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
