"""Train the paper's 1-D CNN on a trim table, evaluate it in m/s, export it.

``wf-train-cnn --data PATH [--out runs/NAME] [--epochs 100] [--batch-size 50] [--seed 0]
[--outputs joint|per-component] [--lr 1e-3]``

What it does (Section 4.2 of the paper, docs/paper-departures.md §8-10):

1. reads the converged trims (:func:`cnn.data.load_trim_table`);
2. splits the distinct ``sample_id`` values with the seed: 15 % test, then 15 % of the
   rest validation (``split.json``);
3. standardises inputs and outputs with training-split statistics (stored in the model);
4. trains with Adam on the MSE of the standardised outputs, batch 50, 100 epochs, and
   keeps the parameters with the best validation loss (per network when there is one
   network per component); ``ckpt.pt`` holds them with config and standardisation;
5. reports RMSE and MAE in m/s on the test split per component and pooled
   (``metrics.json``), next to two baselines fitted on the same training split (the
   training mean, ordinary least squares on the same 8 inputs) and the paper's Table 3;
6. writes figures (training/validation MSE per epoch as Fig. 4, estimated vs actual wind
   as Fig. 5, predicted vs true scatter) when matplotlib is importable;
7. exports ``model.onnx`` and ``model.pt`` (TorchScript): raw SI ``float32 [N, 8]`` in,
   wind ``float32 [N, 3]`` m/s out.

Determinism: the split, the initialisation (``torch.manual_seed``) and the batch order (a
seeded ``torch.Generator``) follow ``--seed``; deterministic algorithms and a fixed
thread count (``--threads``, default 1) are set during training and restored after, so
the same seed and data give the same metrics on the same machine (denormal floats are
flushed to zero meanwhile: see :func:`deterministic`).

The training loop keeps the standardised data as preloaded float32 tensors and draws
mini-batches by indexing a permutation (no DataLoader: at batch 50 its per-step cost
would be as large as the step itself).
"""
from __future__ import annotations

import json
import math
import sys
import warnings
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from cnn.baselines import CLASSICAL_METHODS, MeanBaseline, OLSBaseline, classical_predictions, floor_metrics
from cnn.checkpoint import save_checkpoint
from cnn.columns import COMPONENTS, ID_COLUMN, OUTPUT_COLUMNS
from cnn.data import content_sha256, draws_sha256, load_trim_frame, split_by_sample_id, write_split
from cnn.fit import FitResult, deterministic, fit, predict_mps
from cnn.framing import build_estimator, features_np, from_frame_np, to_frame_np
from cnn.inputs import feature_names, get_input_set, resolve_frame
from cnn.metrics import PAPER_TABLE3, error_metrics
from cnn.model import build_model
from cnn.noisy import EXTRA_COLUMNS, NoisySplit, unperturbed_inputs
from cnn.train_config import DEFAULTS, PROG, TrainConfig, TrainConfigError, build_parser, parse_args
from wind_factory.cliargs import command
from wind_factory.errors import InputError
from wind_factory.sensors import load_profile

__all__ = ["TrainConfig", "TrainConfigError", "DEFAULTS", "build_parser", "parse_args", "FitResult", "fit",
           "predict_mps", "run", "main", "deterministic"]



def _metrics_table(rows: dict[str, dict]) -> str:
    lines = [f"{'':22s}" + "".join(f"{c:>9s}" for c in ("all", *COMPONENTS))]
    for label, m in rows.items():
        for key in ("rmse_mps", "mae_mps"):
            lines.append(f"{label + ' ' + key.split('_')[0].upper():22s}"
                         + "".join(f"{m[key][c]:9.3f}" for c in ("all", *COMPONENTS)))
    return "\n".join(lines)


def _write_json(path: Path, obj: Any) -> None:
    path.write_text(json.dumps(obj, indent=2, sort_keys=False) + "\n")


def _build_network(cfg: TrainConfig, n_features: int) -> torch.nn.Module:
    kernel = {"conv1_kernel": n_features} if cfg.arch == "cnn" else {}  # Table 2's layer 1 spans the input
    return build_model(cfg.arch, outputs=cfg.outputs, n_inputs=n_features, n_outputs=len(OUTPUT_COLUMNS),
                       **kernel)


@dataclass(frozen=True)
class _Data:
    """What `run` trains and tests on: the input set and frame, the noise profile, the rows
    read (with their notes), the split by sample_id and its noisy parts."""
    iset: Any
    frame: str
    profile: Any
    df: Any
    info: dict[str, Any]
    notes: list[str]
    sample_id: np.ndarray
    split: Any
    m_tr: np.ndarray
    m_va: np.ndarray
    m_te: np.ndarray
    parts: NoisySplit
    y_tr: np.ndarray
    y_va: np.ndarray
    y_te: np.ndarray
    x_va: np.ndarray
    x_te: np.ndarray
    content_sha256: str          # the rows trained on (`cnn.data.content_sha256`)
    draws_sha256: str | None     # how they were sampled (`cnn.data.draws_sha256`)
    filters: dict[str, Any]      # the row filters that were set


@dataclass(frozen=True)
class _Trained:
    """The trained estimator, its fit, the training features/targets (for the baselines) and
    its predictions on the test and validation splits [m/s]."""
    model: torch.nn.Module
    result: FitResult
    f_tr: np.ndarray
    t_tr: np.ndarray
    p_te: np.ndarray
    p_va: np.ndarray

    @property
    def names(self) -> list[str]:
        return list(COMPONENTS) if self.model.groups > 1 else ["joint"]


def _load_data(cfg: TrainConfig) -> _Data:
    """Steps 1-2: the converged rows, the split by sample_id, the noisy parts (notes on stderr)."""
    iset = get_input_set(cfg.inputs)
    frame = resolve_frame(iset.columns, cfg.frame or iset.frame)
    profile = load_profile(cfg.noise)
    noise_seed = cfg.seed if cfg.noise_seed is None else cfg.noise_seed
    filters = {"aircraft": cfg.aircraft, "backend": cfg.backend, "fidelity": cfg.fidelity,
               "lateral_mode": cfg.lateral_mode}
    df, info = load_trim_frame(cfg.data, input_columns=iset.columns, filters=filters, optional=EXTRA_COLUMNS)
    data_sha256, data_draws = content_sha256(df, iset.columns), draws_sha256(cfg.data)
    used_filters = {k: v for k, v in filters.items() if v is not None}
    notes = list(info["notes"])
    untouched = unperturbed_inputs(df, profile, iset.columns)
    if untouched:
        notes.append(f"noise profile {profile.name!r} leaves input(s) {', '.join(untouched)} noise-free "
                     f"(the data lacks the columns they are measured from)")
    for note in notes:
        print(f"{PROG}: note: {note}", file=sys.stderr)
    sample_id = df.get_column(ID_COLUMN).to_numpy()
    split = split_by_sample_id(sample_id, seed=cfg.seed, test_fraction=cfg.test_fraction,
                               val_fraction=cfg.val_fraction)
    m_tr, m_va, m_te = split.masks(sample_id)
    parts = NoisySplit.from_frame(df, {"train": m_tr, "val": m_va, "test": m_te}, profile, noise_seed)
    y_tr, y_va, y_te = (parts.parts[k].select(OUTPUT_COLUMNS).to_numpy() for k in ("train", "val", "test"))
    x_va, x_te = (parts.frame(k).select(iset.columns).to_numpy() for k in ("val", "test"))
    return _Data(iset, frame, profile, df, info, notes, sample_id, split, m_tr, m_va, m_te, parts,
                 y_tr, y_va, y_te, x_va, x_te, data_sha256, data_draws, used_filters)


def _train(cfg: TrainConfig, d: _Data) -> _Trained:
    """Steps 3-4, deterministic: standardise on the training split, fit, predict."""
    iset, frame, parts = d.iset, d.frame, d.parts
    with deterministic(cfg.threads):
        torch.manual_seed(cfg.seed)
        network = _build_network(cfg, len(feature_names(iset.columns, frame)))
        model = build_estimator(iset.columns, frame, network)

        def train_draw(epoch: int) -> tuple[np.ndarray, np.ndarray]:
            x = parts.frame("train", "train", epoch).select(iset.columns).to_numpy()
            return features_np(model, x), to_frame_np(model, x, d.y_tr)

        f_tr, t_tr = train_draw(1)
        network.set_standardization(f_tr.mean(0), f_tr.std(0), t_tr.mean(0), t_tr.std(0))
        fresh = not d.profile.is_zero()  # noise augmentation: a new draw each epoch
        result = fit(network, train_draw if fresh else f_tr, None if fresh else t_tr,
                     features_np(model, d.x_va), to_frame_np(model, d.x_va, d.y_va),
                     epochs=cfg.epochs, batch_size=cfg.batch_size, lr=cfg.lr, seed=cfg.seed,
                     progress=cfg.progress)
        p_te = predict_mps(model, d.x_te)
        p_va = predict_mps(model, d.x_va)
    return _Trained(model, result, f_tr, t_tr, p_te, p_va)


def _save_run_state(cfg: TrainConfig, out: Path, d: _Data, tr: _Trained) -> None:
    """ckpt.pt (best parameters, config, standardisation, optimiser) and history.json."""
    result = tr.result
    save_checkpoint(out / "ckpt.pt", model=tr.model, arch=cfg.arch, train_config=asdict(cfg),
                    epoch=max(result.best_epoch), best_val_loss=float(np.mean(result.best_val_mse)),
                    optimizer=result.optimizer,
                    extra={"optimizer_layout":
                           "Adam state of the packed training layout (cnn.train._PackedDense)",
                           "best_epoch": dict(zip(tr.names, result.best_epoch, strict=True)),
                           "history": result.history,
                           "split_counts": {"n_train": int(d.m_tr.sum()), "n_val": int(d.m_va.sum()),
                                            "n_test": int(d.m_te.sum())}})
    _write_json(out / "history.json", result.history)


def _baselines(d: _Data, tr: _Trained) -> tuple[dict[str, Any], dict[str, Any]]:
    """Step 5's references on the same splits: the training mean, OLS, the classical
    estimators, and the noise floor."""
    model, iset, profile, parts = tr.model, d.iset, d.profile, d.parts
    baselines: dict[str, Any] = {"train_mean": {}, "ols": {}}
    mean = MeanBaseline().fit(tr.f_tr, d.y_tr)
    ols = OLSBaseline().fit(tr.f_tr, tr.t_tr)  # on the network's features, in its frame
    for part, x, y in (("test", d.x_te, d.y_te), ("val", d.x_va, d.y_va)):
        baselines["train_mean"][part] = error_metrics(y, mean.predict(x))
        baselines["ols"][part] = error_metrics(y, from_frame_np(model, x, ols.predict(features_np(model, x))))
    classical = {part: classical_predictions(parts.frame(part), profile, input_columns=iset.columns)
                 for part in ("test", "val")}
    for method in CLASSICAL_METHODS:
        baselines[method] = {part: (error_metrics(y, classical[part][method])
                                    if isinstance(classical[part][method], np.ndarray)
                                    else {"unavailable": classical[part][method]})
                             for part, y in (("test", d.y_te), ("val", d.y_va))}
        baselines[method]["uses"] = classical["test"]["uses"][method]
        if classical["test"].get(f"{method}_note"):
            baselines[method]["note"] = classical["test"][f"{method}_note"]
    floor = floor_metrics(parts.parts["test"], profile, input_columns=iset.columns)
    return baselines, floor


def _metrics(cfg: TrainConfig, d: _Data, tr: _Trained, baselines: dict[str, Any],
             floor: dict[str, Any]) -> dict[str, Any]:
    """metrics.json's contents (all but its list of files)."""
    model, result, info, split = tr.model, tr.result, d.info, d.split
    n_params = sum(p.numel() for p in model.parameters())
    return {
        "test": error_metrics(d.y_te, tr.p_te),
        "val": error_metrics(d.y_va, tr.p_va),
        "n_train": int(d.m_tr.sum()),
        "n_val": int(d.m_va.sum()),
        "n_test": int(d.m_te.sum()),
        "inputs": {**d.iset.to_dict(), "frame": d.frame,
                   "feature_columns": feature_names(d.iset.columns, d.frame)},
        "noise": d.parts.describe(),
        "baselines": baselines,
        "floor": floor,
        "paper_table3": PAPER_TABLE3,
        "best_epoch": dict(zip(tr.names, result.best_epoch, strict=True)),
        "best_val_mse_standardized": dict(zip(tr.names, result.best_val_mse, strict=True)),
        "model": {"arch": cfg.arch, "class": type(model).__name__, "model_args": model.config.to_dict(),
                  "n_parameters": int(n_params)},
        "train": {k: v for k, v in asdict(cfg).items() if k not in ("data", "out", "progress")},
        "data": {"path": str(cfg.data), "content_sha256": d.content_sha256, "draws_sha256": d.draws_sha256,
                 "filters": d.filters, "rows_read": info["n_rows_read"],
                 "rows_not_converged": info["n_not_converged"], "rows_filtered_out": info["n_filtered_out"],
                 "rows_non_finite": info["n_non_finite"], "rows_used": int(d.df.height), "notes": d.notes},
        "split": {"by": "sample_id", "seed": cfg.seed, "samples_train": int(split.train_ids.size),
                  "samples_val": int(split.val_ids.size), "samples_test": int(split.test_ids.size),
                  "file": "split.json"},
        "timing": {"train_s": result.train_time_s,
                   "s_per_epoch": result.train_time_s / max(cfg.epochs, 1),
                   "threads": cfg.threads},
        "versions": {"torch": torch.__version__, "numpy": np.__version__},
        "units": "m/s; RMSE/MAE over test samples, 'all' pools the three components",
    }


def _write_artifacts(cfg: TrainConfig, out: Path, d: _Data, tr: _Trained) -> list[str]:
    """Steps 6-7: model.onnx / model.pt and the figures (as asked); the run's files so far."""
    files = ["split.json", "ckpt.pt", "history.json"]
    if cfg.export:
        from cnn.export import export_onnx, export_torchscript, model_metadata

        meta = model_metadata(tr.model, {"trained_on": str(cfg.data), "trained_on_sha256": d.content_sha256,
                                         "trained_on_draws_sha256": d.draws_sha256,
                                         "trained_on_filters": d.filters, "seed": cfg.seed,
                                         "inputs": d.iset.name, "noise": d.profile.name})
        for fname, fn in (("model.onnx", export_onnx), ("model.pt", export_torchscript)):
            try:
                fn(tr.model, out / fname, metadata=meta)
                files.append(fname)
            except Exception as exc:  # keep the run; say what failed
                warnings.warn(f"export to {fname} failed: {exc}", stacklevel=1)
                print(f"{PROG}: warning: export to {fname} failed: {str(exc).splitlines()[0]}",
                      file=sys.stderr)
    if cfg.figures:
        from cnn.figures import save_figures

        order = np.argsort(d.sample_id[d.m_te], kind="stable")
        files += [p.name for p in save_figures(out, tr.result.history, d.y_te[order], tr.p_te[order])]
    return files


def _print_summary(cfg: TrainConfig, out: Path, d: _Data, tr: _Trained, metrics: dict[str, Any]) -> None:
    baselines, floor = metrics["baselines"], metrics["floor"]
    print(f"{PROG}: {d.df.height} converged rows ({d.iset.name} inputs, {d.frame} frame, noise "
          f"{d.profile.name}) -> train {metrics['n_train']}, val {metrics['n_val']}, "
          f"test {metrics['n_test']}; {cfg.epochs} epochs in {tr.result.train_time_s:.1f} s; "
          f"best epoch {metrics['best_epoch']}")
    rows = {"cnn": metrics["test"], "mean": baselines["train_mean"]["test"], "ols": baselines["ols"]["test"]}
    rows.update({m: baselines[m]["test"] for m in CLASSICAL_METHODS if "rmse_mps" in baselines[m]["test"]})
    if "rmse_mps" in floor:
        rows["floor"] = {"rmse_mps": floor["rmse_mps"], "mae_mps": {k: math.nan for k in floor["rmse_mps"]}}
    rows["paper (as printed)"] = PAPER_TABLE3
    print(_metrics_table(rows))
    print(f"{PROG}: wrote {out}/ ({', '.join(metrics['files'])})")


def run(cfg: TrainConfig) -> dict[str, Any]:
    """The whole pipeline (steps 1-7 of the module docstring); returns the metrics
    dictionary written to ``metrics.json``."""
    out = Path(cfg.out)
    d = _load_data(cfg)
    out.mkdir(parents=True, exist_ok=True)
    write_split(d.split, out / "split.json")
    tr = _train(cfg, d)
    _save_run_state(cfg, out, d, tr)
    baselines, floor = _baselines(d, tr)
    metrics = _metrics(cfg, d, tr, baselines, floor)
    metrics["files"] = _write_artifacts(cfg, out, d, tr) + ["metrics.json"]
    _write_json(out / "metrics.json", metrics)
    _print_summary(cfg, out, d, tr, metrics)
    return metrics


@command(PROG)
def main(argv: Sequence[str] | None = None) -> int:
    cfg = parse_args(argv)
    try:
        run(cfg)
    except InputError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # e.g. the run folder cannot be written
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
