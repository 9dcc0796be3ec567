"""What the shift costs the wind CNN: the paper's CNN (`cnn.train.fit`, `TrainConfig`
defaults) trained on A and on B with the same split by ``sample_id`` (paired mode: of the
specs both converged), each evaluated on the test split of both: the 2 x 2 RMSE table per
component in m/s, the ratios cross-domain / in-domain, a bootstrap test of the A-trained
model's ratio, and (paired) the per-input attribution of `shift.attribution`. ``--model
RUN`` uses an existing run (``model.onnx`` or ``model.pt``, and its ``split.json``) as the
A-trained model."""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .attribution import COMPS, Attribution, Predict, attribution, rmse_table
from .sources import FEATURES, TARGETS, ShiftInputError, Source, one_line

__all__ = ["CostConfig", "ModelInfo", "RatioTest", "Cost", "shift_cost", "ratio_test",
           "DEFAULT_RESAMPLES"]

#: Bootstrap resamples of the RMSE ratio's confidence interval.
DEFAULT_RESAMPLES = 2000


@dataclass
class CostConfig:
    epochs: int
    batch_size: int
    lr: float
    seed: int
    outputs: str
    arch: str
    split: str
    split_from: str


@dataclass
class ModelInfo:
    origin: str
    epochs: int | None = None
    best_epoch: int | None = None
    train_s: float | None = None
    n_train: int | None = None
    n_val: int | None = None
    onnx: str | None = None
    onnx_error: str | None = None
    path: str | None = None


@dataclass
class RatioTest:
    """Is the A-trained model worse on B than on A? ``ratio`` = RMSE(A-model on B) /
    RMSE(A-model on A) over the test rows; ``pvalue``: one-sided rank test that the
    per-row squared errors on B are larger (``test``: Mann-Whitney U for unpaired test rows,
    Wilcoxon signed-rank on the per-spec differences for paired ones). Rank tests, because
    the squared errors are heavy-tailed (a few specs at the envelope's edge carry much of
    the RMSE) and a bootstrap of their mean then understates its spread; exact under the
    null of one error distribution. ``ci95``: percentile bootstrap interval of the ratio
    (rows resampled with replacement; paired: the specs together)."""

    ratio: float
    pvalue: float
    test: str
    ci95: list[float]
    resamples: int


@dataclass
class Cost:
    config: CostConfig
    models: dict[str, ModelInfo]
    n_test: dict[str, int]
    rmse_mps: dict[str, dict[str, float]]  # "M->D": model trained on M, tested on D
    ratio: dict[str, dict[str, float]]
    gate_ratio: float  # RMSE(A-model on B) / RMSE(A-model on A), all components
    gate_ratio_test: RatioTest
    gap_mps: dict[str, float]
    notes: list[str] = field(default_factory=list)
    attribution: Attribution | None = None


@dataclass
class _Part:
    x_train: np.ndarray
    y_train: np.ndarray
    x_val: np.ndarray
    y_val: np.ndarray
    x_test: np.ndarray
    y_test: np.ndarray
    test_ids: np.ndarray


def _part(src: Source, rows: np.ndarray, split: Any) -> _Part:
    ids = src.ids[rows]
    x, y = src.x(rows), src.y(rows)
    tr, va, te = split.masks(ids)
    order = np.argsort(ids[te], kind="stable")
    return _Part(x[tr], y[tr], x[va], y[va], x[te][order], y[te][order], ids[te][order])


@dataclass
class _Model:
    predict: Predict
    info: ModelInfo


def _train(part: _Part, cfg: Any, label: str, out_dir: Path | None, progress: bool) -> _Model:
    import torch

    from cnn.model import build_model
    from cnn.train import deterministic, fit, predict_mps

    if len(part.x_train) < 2 or len(part.x_val) < 1:
        raise ShiftInputError(f"too few rows to train on {label} (train {len(part.x_train)}, "
                              f"val {len(part.x_val)})")
    with deterministic(cfg.threads):
        torch.manual_seed(cfg.seed)
        model = build_model(cfg.arch, outputs=cfg.outputs, n_inputs=len(FEATURES),
                            n_outputs=len(TARGETS))
        model.set_standardization(part.x_train.mean(0), part.x_train.std(0),
                                  part.y_train.mean(0), part.y_train.std(0))
        res = fit(model, part.x_train, part.y_train, part.x_val, part.y_val, epochs=cfg.epochs,
                  batch_size=cfg.batch_size, lr=cfg.lr, seed=cfg.seed, progress=progress)
    info = ModelInfo(origin=f"trained here on {label}", epochs=cfg.epochs, best_epoch=res.best_epoch,
                     train_s=res.train_time_s, n_train=len(part.x_train), n_val=len(part.x_val))
    if out_dir is not None:
        try:
            from cnn.export import export_onnx, model_metadata

            out_dir.mkdir(parents=True, exist_ok=True)
            path = out_dir / f"model_{label.lower()}.onnx"
            export_onnx(model, path, metadata=model_metadata(model, {"trained_on": label,
                                                                     "seed": cfg.seed}))
            info.onnx = path.name
        except Exception as e:  # keep the report; say what failed
            info.onnx_error = one_line(e)

    def predict(x: np.ndarray) -> np.ndarray:
        with deterministic(cfg.threads):
            return predict_mps(model, x)

    return _Model(predict, info)


def _model_file(run: Path) -> Path:
    if run.is_dir():
        for name in ("model.onnx", "model.pt"):
            if (run / name).is_file():
                return run / name
        raise ShiftInputError(f"--model: {run}: no model.onnx or model.pt in the folder")
    if run.is_file():
        return run
    raise ShiftInputError(f"--model: {run}: no such folder or file")


def _load_run_model(run: Path) -> tuple[_Model, Any | None, dict[str, Any]]:
    """An existing run folder (or model file): the model, its split (or None), its training
    config from metrics.json (or {})."""
    from cnn.data import read_split
    from cnn.export import load_exported

    mpath = _model_file(run)
    folder = mpath.parent
    try:
        m = load_exported(mpath)
    except Exception as e:
        raise ShiftInputError(f"--model: {mpath}: cannot load model ({one_line(e)})") from None
    if list(m.input_columns) != list(FEATURES) or list(m.output_columns) != list(TARGETS):
        raise ShiftInputError(f"--model: {mpath}: inputs/outputs {m.input_columns} -> "
                              f"{m.output_columns} are not the CNN's")
    split = None
    if (folder / "split.json").is_file():
        try:
            split = read_split(folder / "split.json")
        except Exception as e:
            raise ShiftInputError(f"--model: {folder / 'split.json'}: unreadable ({one_line(e)})") from None
    train_cfg: dict[str, Any] = {}
    if (folder / "metrics.json").is_file():
        try:
            train_cfg = dict(json.loads((folder / "metrics.json").read_text()).get("train", {}))
        except Exception:
            train_cfg = {}

    def predict(x: np.ndarray) -> np.ndarray:
        return np.asarray(m.predict(x), dtype=np.float64)

    return _Model(predict, ModelInfo(origin=f"loaded from {mpath}", path=str(mpath))), split, train_cfg


def _rank_pvalue(se_a: np.ndarray, se_b: np.ndarray, paired: bool) -> tuple[float, str]:
    from scipy.stats import mannwhitneyu, wilcoxon

    if paired:
        d = se_b - se_a
        if not np.any(d != 0):
            return 1.0, "Wilcoxon signed-rank, one-sided"
        return float(wilcoxon(d, alternative="greater").pvalue), "Wilcoxon signed-rank, one-sided"
    return float(mannwhitneyu(se_b, se_a, alternative="greater").pvalue), "Mann-Whitney U, one-sided"


def ratio_test(se_a: np.ndarray, se_b: np.ndarray, *, paired: bool, seed: int,
               resamples: int = DEFAULT_RESAMPLES) -> RatioTest:
    """`se_a`, `se_b`: the A-trained model's squared error per test row (mean over the
    components) on A's and on B's test rows; paired: the same specs, in the same order."""
    if paired and se_a.size != se_b.size:
        raise ValueError("paired ratio test: the two sides differ in length")
    rng = np.random.default_rng(seed)
    r = np.empty(resamples)
    chunk = 250
    with np.errstate(divide="ignore", invalid="ignore"):
        for s in range(0, resamples, chunk):
            k = min(chunk, resamples - s)
            ia = rng.integers(0, se_a.size, (k, se_a.size))
            ib = ia if paired else rng.integers(0, se_b.size, (k, se_b.size))
            r[s:s + k] = np.sqrt(se_b[ib].mean(1) / se_a[ia].mean(1))
        ratio = float(np.sqrt(se_b.mean() / se_a.mean()))
    p, test = _rank_pvalue(se_a, se_b, paired)
    lo, hi = np.percentile(r, [2.5, 97.5])
    return RatioTest(ratio=ratio, pvalue=p, test=test, ci95=[float(lo), float(hi)], resamples=int(resamples))


def _config(model_run: Path | None, run_cfg: dict[str, Any], *, seed: int, epochs: int | None,
            outputs: str | None, progress: bool, threads: int, notes: list[str]) -> Any:
    from cnn.train import TrainConfig

    over = {k: run_cfg[k] for k in ("batch_size", "lr", "seed", "outputs", "arch", "epochs") if k in run_cfg}
    values = dict(over)
    if "seed" not in over:  # a --model run keeps its own seed (its split and init)
        values["seed"] = seed
    if epochs is not None:
        values["epochs"] = epochs
    if outputs is not None:
        if model_run is not None and over.get("outputs", outputs) != outputs:
            notes.append(f"--outputs {outputs}: B's model differs in outputs from the --model run's "
                         f"({over['outputs']})")
        values["outputs"] = outputs
    return TrainConfig(data="", progress=progress, threads=threads, figures=False, export=False, **values)


def _splits(a: Source, b: Source, rows_a: np.ndarray, rows_b: np.ndarray, *, paired: bool,
            run_split: Any | None, seed: int) -> tuple[Any, Any]:
    from cnn.data import Split, split_by_sample_id

    def make(src_ids: np.ndarray) -> Any:
        if run_split is not None:
            def keep(v: np.ndarray) -> np.ndarray:
                return np.intersect1d(v, src_ids)
            return Split(keep(run_split.train_ids), keep(run_split.val_ids), keep(run_split.test_ids),
                         seed=run_split.seed, test_fraction=run_split.test_fraction,
                         val_fraction=run_split.val_fraction)
        return split_by_sample_id(src_ids, seed=seed)

    try:
        if paired:
            s = make(a.ids[rows_a])
            return s, s
        return make(a.ids[rows_a]), make(b.ids[rows_b])
    except ValueError as e:
        raise ShiftInputError(f"cannot split the data for training: {one_line(e)}") from None


def shift_cost(a: Source, b: Source, *, paired: bool, seed: int, epochs: int | None,
               model_run: Path | None = None, out_dir: Path | None = None,
               progress: bool = False, threads: int = 1, outputs: str | None = None,
               outlier_ids: np.ndarray | None = None) -> Cost:
    """Train the CNN on A and on B (same config, same split by sample_id), evaluate each
    on both test splits; RMSE table, ratios, the ratio test, per-input attribution (paired)."""
    notes: list[str] = []
    model_a: _Model | None = None
    run_split, run_cfg = None, {}
    if model_run is not None:
        model_a, run_split, run_cfg = _load_run_model(model_run)
    cfg = _config(model_run, run_cfg, seed=seed, epochs=epochs, outputs=outputs, progress=progress,
                  threads=threads, notes=notes)
    rows_a, rows_b = (a.usable & b.usable,) * 2 if paired else (a.usable, b.usable)
    split_a, split_b = _splits(a, b, rows_a, rows_b, paired=paired, run_split=run_split, seed=cfg.seed)
    if model_run is not None and run_split is None:
        notes.append("--model has no split.json: A's test split is drawn here and may overlap "
                     "the model's training data")
    pa, pb = _part(a, rows_a, split_a), _part(b, rows_b, split_b)
    if len(pa.x_test) == 0 or len(pb.x_test) == 0:
        raise ShiftInputError("no test rows left for A or B after the split")
    if model_a is None:
        model_a = _train(pa, cfg, "A", out_dir, progress)
    model_b = _train(pb, cfg, "B", out_dir, progress)

    models = {"A": model_a, "B": model_b}
    parts = {"A": pa, "B": pb}
    pred = {(m, d): models[m].predict(parts[d].x_test) for m in "AB" for d in "AB"}
    rmse = {f"{m}->{d}": rmse_table(parts[d].y_test, pred[(m, d)]) for (m, d) in pred}
    ratio = {
        "A_model_B_over_A": {c: rmse["A->B"][c] / rmse["A->A"][c] for c in COMPS},
        "B_model_A_over_B": {c: rmse["B->A"][c] / rmse["B->B"][c] for c in COMPS},
        "A_model_on_B_over_B_model_on_B": {c: rmse["A->B"][c] / rmse["B->B"][c] for c in COMPS},
    }
    se = {d: np.mean((pred[("A", d)] - parts[d].y_test) ** 2, axis=1) for d in "AB"}
    out = Cost(
        config=CostConfig(epochs=cfg.epochs, batch_size=cfg.batch_size, lr=cfg.lr, seed=cfg.seed,
                          outputs=cfg.outputs, arch=cfg.arch,
                          split="by sample_id" + (" of specs usable in both" if paired else
                                                  ", each source its own usable ids"),
                          split_from="--model's split.json" if run_split is not None else "drawn here"),
        models={k: m.info for k, m in models.items()},
        n_test={"A": int(len(pa.x_test)), "B": int(len(pb.x_test))},
        rmse_mps=rmse, ratio=ratio, gate_ratio=ratio["A_model_B_over_A"]["all"],
        gate_ratio_test=ratio_test(se["A"], se["B"], paired=paired, seed=seed),
        gap_mps={c: rmse["A->B"][c] - rmse["A->A"][c] for c in COMPS}, notes=notes)
    if paired:
        if not np.array_equal(pa.test_ids, pb.test_ids):  # pragma: no cover - same split
            raise RuntimeError("paired test splits differ")
        out.attribution = attribution(model_a.predict, pa.x_test, pb.x_test, pa.y_test, pa.test_ids,
                                      outlier_ids)
    else:
        notes.append("unpaired: no per-input attribution (it needs each spec's value in both)")
    return out
