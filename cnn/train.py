"""Train the paper's 1-D CNN on a trim table, evaluate it in m/s, export it.

``wf-train-cnn --data PATH [--out runs/NAME] [--epochs 100] [--batch-size 50] [--seed 0]
[--outputs joint|per-component] [--lr 1e-3]``

What it does (Section 4.2 of the paper, errata items 8-10):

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

import contextlib
import json
import math
import sys
import time
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from cnn.baselines import CLASSICAL_METHODS, MeanBaseline, OLSBaseline, classical_predictions, floor_metrics
from cnn.checkpoint import save_checkpoint
from cnn.columns import COMPONENTS, ID_COLUMN, OUTPUT_COLUMNS
from cnn.data import load_trim_frame, split_by_sample_id, write_split
from cnn.framing import build_estimator, features_np, from_frame_np, to_frame_np
from cnn.inputs import (
    DEFAULT_INPUT_SET,
    FRAMES,
    INPUT_SETS,
    feature_names,
    get_input_set,
    resolve_frame,
)
from cnn.metrics import PAPER_TABLE3, error_metrics
from cnn.model import ARCHITECTURES, OUTPUT_MODES, build_model
from cnn.noisy import EXTRA_COLUMNS, NoisySplit, unperturbed_inputs
from wind_factory.cliargs import Parser, command, open_fraction, positive_float, positive_int
from wind_factory.errors import InputError
from wind_factory.sensors import load_profile

__all__ = ["TrainConfig", "FitResult", "fit", "predict_mps", "run", "main", "deterministic"]

PROG = "wf-train-cnn"


@dataclass
class TrainConfig:
    data: str
    out: str = "runs/cnn"
    epochs: int = 100
    batch_size: int = 50
    lr: float = 1e-3
    seed: int = 0
    outputs: str = "joint"
    arch: str = "cnn"
    inputs: str = DEFAULT_INPUT_SET
    frame: str | None = None  # None: the input set's default
    noise: str = "none"
    noise_seed: int | None = None  # None: --seed
    test_fraction: float = 0.15
    val_fraction: float = 0.15
    threads: int = 1
    aircraft: str | None = None
    backend: str | None = None
    fidelity: str | None = None
    lateral_mode: str | None = None
    figures: bool = True
    export: bool = True
    progress: bool = True


@dataclass
class FitResult:
    history: list[dict[str, Any]]
    best_epoch: list[int]  # per network (one entry for a joint network)
    best_val_mse: list[float]  # standardised units, per network
    train_time_s: float
    optimizer: torch.optim.Optimizer | None = field(default=None, repr=False)


@contextlib.contextmanager
def deterministic(threads: int = 1, *, flush_denormal: bool = True) -> Iterator[None]:
    """Deterministic algorithms and a fixed intra-op thread count, restored on exit.

    ``flush_denormal`` also sets flush-to-zero for denormal floats (below 1.2e-38 in
    float32) while training: they appear in the optimiser state late in training and
    slow every step by about a third on x86; zeroing them changes nothing measurable and
    stays deterministic. torch has no getter for this flag: it is reset to torch's
    default (off) on exit.
    """
    prev_threads = torch.get_num_threads()
    prev_det = torch.are_deterministic_algorithms_enabled()
    prev_warn = torch.is_deterministic_algorithms_warn_only_enabled()
    torch.set_num_threads(int(threads))
    torch.use_deterministic_algorithms(True)
    flushed = bool(flush_denormal) and torch.set_flush_denormal(True)
    try:
        yield
    finally:
        if flushed:
            torch.set_flush_denormal(False)
        torch.use_deterministic_algorithms(prev_det, warn_only=prev_warn)
        torch.set_num_threads(prev_threads)


class _PackedDense:
    """The model's dense layers (:meth:`dense_layers`) copied into the layout that is
    cheapest to train: weights ``[G, in, out]`` (``[in, out]`` for one network) and biases
    ``[G, 1, out]``, so a step is one ``baddbmm`` (``addmm``) per layer with no reshapes or
    transposes in the autograd graph. The same function as ``model.forward_standardized``
    (Adam is elementwise, so the layout does not change training); :meth:`write_back`
    copies the parameters into the model."""

    def __init__(self, model: torch.nn.Module) -> None:
        self.model = model
        self.groups = int(model.groups)
        self.layers = model.dense_layers()
        self.params: list[torch.Tensor] = []
        for w, b in self.layers:
            wt = w.detach().transpose(1, 2).contiguous()
            bt = b.detach().unsqueeze(1).contiguous()
            if self.groups == 1:
                wt, bt = wt[0].contiguous(), bt[0, 0].contiguous()
            self.params += [wt.requires_grad_(True), bt.requires_grad_(True)]

    def __call__(self, z: torch.Tensor) -> torch.Tensor:
        g = self.groups
        p = self.params
        n_layers = len(p) // 2
        h = z if g == 1 else z.unsqueeze(0).expand(g, z.shape[0], z.shape[1])
        for i in range(n_layers):
            w, b = p[2 * i], p[2 * i + 1]
            h = torch.addmm(b, h, w) if g == 1 else torch.baddbmm(b, h, w)
            if i < n_layers - 1:
                h = torch.relu(h)
        return h if g == 1 else h.transpose(0, 1).flatten(1)

    def write_back(self) -> None:
        with torch.no_grad():
            for (w, b), wt, bt in zip(self.layers, self.params[0::2], self.params[1::2]):
                w.copy_(wt.reshape(self.groups, *wt.shape[-2:]).transpose(1, 2))
                b.copy_(bt.reshape(self.groups, -1))


def _standardize(model: torch.nn.Module, x: np.ndarray, y: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
    im = model.input_mean.double().numpy()
    isd = model.input_std.double().numpy()
    om = model.output_mean.double().numpy()
    osd = model.output_std.double().numpy()
    z = torch.from_numpy(((x - im) / isd).astype(np.float32))
    t = torch.from_numpy(((y - om) / osd).astype(np.float32))
    return z, t


def fit(model: torch.nn.Module, x_train: np.ndarray, y_train: np.ndarray, x_val: np.ndarray,
        y_val: np.ndarray, *, epochs: int = 100, batch_size: int = 50, lr: float = 1e-3,
        seed: int = 0, progress: bool = True) -> FitResult:
    """Train ``model`` (its standardisation already set) with Adam on the MSE of the
    standardised outputs; leave it holding the best-validation parameters (chosen per
    network when ``model.groups > 1``). Inputs are raw float64 arrays; ``x_train`` may
    instead be a function of the epoch (1, 2, ...) returning that epoch's ``(inputs,
    targets)`` (noise augmentation: a fresh draw each epoch; ``y_train`` is then unused)."""
    from tqdm.auto import tqdm

    g = int(model.groups)
    k = int(model.outputs_per_network)
    fresh = callable(x_train)  # a fresh draw of the (noisy) training inputs each epoch
    z_tr, t_tr = _standardize(model, *(x_train(1) if fresh else (x_train, y_train)))
    z_va, t_va = _standardize(model, x_val, y_val)
    out_var = (model.output_std.double() ** 2).numpy()
    n = z_tr.shape[0]
    packed = _PackedDense(model) if getattr(model, "dense_layers", lambda: None)() is not None else None
    if packed is not None:
        forward, params = packed, packed.params
    else:  # a configuration whose convolutions do not collapse: train the module itself
        forward, params = model.forward_standardized, [p for p in model.parameters() if p.requires_grad]
    try:  # one fused kernel for all parameters: a large share of a batch-50 step
        opt = torch.optim.Adam(params, lr=lr, fused=True)
    except (RuntimeError, TypeError, ValueError):  # torch without fused CPU Adam
        opt = torch.optim.Adam(params, lr=lr)
    gen = torch.Generator().manual_seed(int(seed))
    best_val = [math.inf] * g
    best_epoch = [0] * g
    best_state = [None] * g
    history: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    bar = tqdm(range(1, epochs + 1), desc="train", unit="epoch", disable=not progress,
               file=sys.stderr, dynamic_ncols=True)
    n_in = z_tr.shape[1]
    zt_tr = torch.cat([z_tr, t_tr], dim=1)  # one gather per step instead of two
    for epoch in bar:
        model.train()
        if fresh and epoch > 1:
            zt_tr = torch.cat(_standardize(model, *x_train(epoch)), dim=1)
        perm = torch.randperm(n, generator=gen)
        step_sums = []
        for start in range(0, n, batch_size):
            batch = zt_tr[perm[start:start + batch_size]]
            err = forward(batch[:, :n_in]) - batch[:, n_in:]
            per_output = (err * err).sum(0)  # / batch size below
            # one network per component: each minimises its own MSE; joint: the mean
            loss = (per_output.sum() if g > 1 else per_output.mean()) / batch.shape[0]
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            step_sums.append(per_output.detach())
        sq_sum = torch.stack(step_sums).double().sum(0)
        train_mse = (sq_sum / n).numpy()
        model.eval()
        with torch.no_grad():
            err = forward(z_va) - t_va
            val_mse = (err * err).double().mean(0).numpy()
        per_net = val_mse.reshape(g, k).mean(1)
        for j in range(g):
            if per_net[j] < best_val[j]:
                best_val[j] = float(per_net[j])
                best_epoch[j] = epoch
                best_state[j] = [p.detach().clone() for p in params]
        history.append({
            "epoch": epoch,
            "train_mse": float(train_mse.mean()),
            "val_mse": float(val_mse.mean()),
            "train_mse_mps2": {c: float(v) for c, v in zip(COMPONENTS, train_mse * out_var)},
            "val_mse_mps2": {c: float(v) for c, v in zip(COMPONENTS, val_mse * out_var)},
        })
        bar.set_postfix(train=f"{train_mse.mean():.4g}", val=f"{val_mse.mean():.4g}", refresh=False)
    bar.close()
    train_time = time.perf_counter() - t0
    # assemble the best parameters: network j's slice (dimension 0) from its best epoch
    with torch.no_grad():
        for i, p in enumerate(params):
            view = p.view(g, -1)
            for j in range(g):
                if best_state[j] is not None:
                    view[j].copy_(best_state[j][i].view(g, -1)[j])
    if packed is not None:
        packed.write_back()
    model.eval()
    return FitResult(history, best_epoch, best_val, train_time, opt)


def predict_mps(model: torch.nn.Module, x: np.ndarray, *, batch_size: int = 65536) -> np.ndarray:
    """Raw SI inputs (float64 or float32) -> wind in m/s, float64, through ``model.forward``
    in float32 (as the exported models compute it)."""
    model.eval()
    xs = torch.from_numpy(np.ascontiguousarray(x, dtype=np.float32))
    out = []
    with torch.inference_mode():
        for s in range(0, xs.shape[0], batch_size):
            out.append(model(xs[s:s + batch_size]).double().numpy())
    return np.concatenate(out) if out else np.zeros((0, len(OUTPUT_COLUMNS)))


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
    return build_model(cfg.arch, outputs=cfg.outputs, n_inputs=n_features, n_outputs=len(OUTPUT_COLUMNS), **kernel)


def run(cfg: TrainConfig) -> dict[str, Any]:
    """The whole pipeline; returns the metrics dictionary written to ``metrics.json``."""
    out = Path(cfg.out)
    iset = get_input_set(cfg.inputs)
    frame = resolve_frame(iset.columns, cfg.frame or iset.frame)
    profile = load_profile(cfg.noise)
    noise_seed = cfg.seed if cfg.noise_seed is None else cfg.noise_seed
    filters = {"aircraft": cfg.aircraft, "backend": cfg.backend, "fidelity": cfg.fidelity,
               "lateral_mode": cfg.lateral_mode}
    df, info = load_trim_frame(cfg.data, input_columns=iset.columns, filters=filters, optional=EXTRA_COLUMNS)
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
    out.mkdir(parents=True, exist_ok=True)
    write_split(split, out / "split.json")

    with deterministic(cfg.threads):
        torch.manual_seed(cfg.seed)
        network = _build_network(cfg, len(feature_names(iset.columns, frame)))
        model = build_estimator(iset.columns, frame, network)

        def train_draw(epoch: int) -> tuple[np.ndarray, np.ndarray]:
            x = parts.frame("train", "train", epoch).select(iset.columns).to_numpy()
            return features_np(model, x), to_frame_np(model, x, y_tr)

        f_tr, t_tr = train_draw(1)
        network.set_standardization(f_tr.mean(0), f_tr.std(0), t_tr.mean(0), t_tr.std(0))
        fresh = not profile.is_zero()  # noise augmentation: a new draw each epoch
        result = fit(network, train_draw if fresh else f_tr, None if fresh else t_tr, features_np(model, x_va),
                     to_frame_np(model, x_va, y_va),
                     epochs=cfg.epochs, batch_size=cfg.batch_size, lr=cfg.lr, seed=cfg.seed, progress=cfg.progress)
        p_te = predict_mps(model, x_te)
        p_va = predict_mps(model, x_va)

    n_params = sum(p.numel() for p in model.parameters())
    names = list(COMPONENTS) if model.groups > 1 else ["joint"]
    save_checkpoint(out / "ckpt.pt", model=model, arch=cfg.arch, train_config=asdict(cfg),
                    epoch=max(result.best_epoch), best_val_loss=float(np.mean(result.best_val_mse)),
                    optimizer=result.optimizer,
                    extra={"optimizer_layout": "Adam state of the packed training layout (cnn.train._PackedDense)",
                           "best_epoch": dict(zip(names, result.best_epoch)),
                           "history": result.history,
                           "split_counts": {"n_train": int(m_tr.sum()), "n_val": int(m_va.sum()),
                                            "n_test": int(m_te.sum())}})
    _write_json(out / "history.json", result.history)

    baselines: dict[str, Any] = {"train_mean": {}, "ols": {}}
    mean = MeanBaseline().fit(f_tr, y_tr)
    ols = OLSBaseline().fit(f_tr, t_tr)  # on the network's features, in its frame
    for part, x, y in (("test", x_te, y_te), ("val", x_va, y_va)):
        baselines["train_mean"][part] = error_metrics(y, mean.predict(x))
        baselines["ols"][part] = error_metrics(y, from_frame_np(model, x, ols.predict(features_np(model, x))))
    classical = {part: classical_predictions(parts.frame(part), profile, input_columns=iset.columns)
                 for part in ("test", "val")}
    for method in CLASSICAL_METHODS:
        baselines[method] = {part: (error_metrics(y, classical[part][method])
                                    if isinstance(classical[part][method], np.ndarray)
                                    else {"unavailable": classical[part][method]})
                             for part, y in (("test", y_te), ("val", y_va))}
        baselines[method]["uses"] = classical["test"]["uses"][method]
        if classical["test"].get(f"{method}_note"):
            baselines[method]["note"] = classical["test"][f"{method}_note"]
    floor = floor_metrics(parts.parts["test"], profile, input_columns=iset.columns)

    metrics: dict[str, Any] = {
        "test": error_metrics(y_te, p_te),
        "val": error_metrics(y_va, p_va),
        "n_train": int(m_tr.sum()),
        "n_val": int(m_va.sum()),
        "n_test": int(m_te.sum()),
        "inputs": {**iset.to_dict(), "frame": frame, "feature_columns": feature_names(iset.columns, frame)},
        "noise": parts.describe(),
        "baselines": baselines,
        "floor": floor,
        "paper_table3": PAPER_TABLE3,
        "best_epoch": dict(zip(names, result.best_epoch)),
        "best_val_mse_standardized": dict(zip(names, result.best_val_mse)),
        "model": {"arch": cfg.arch, "class": type(model).__name__, "model_args": model.config.to_dict(),
                  "n_parameters": int(n_params)},
        "train": {k: v for k, v in asdict(cfg).items() if k not in ("data", "out", "progress")},
        "data": {"path": str(cfg.data), "rows_read": info["n_rows_read"],
                 "rows_not_converged": info["n_not_converged"], "rows_filtered_out": info["n_filtered_out"],
                 "rows_non_finite": info["n_non_finite"], "rows_used": int(df.height), "notes": notes},
        "split": {"by": "sample_id", "seed": cfg.seed, "samples_train": int(split.train_ids.size),
                  "samples_val": int(split.val_ids.size), "samples_test": int(split.test_ids.size),
                  "file": "split.json"},
        "timing": {"train_s": result.train_time_s,
                   "s_per_epoch": result.train_time_s / max(cfg.epochs, 1),
                   "threads": cfg.threads},
        "versions": {"torch": torch.__version__, "numpy": np.__version__},
        "units": "m/s; RMSE/MAE over test samples, 'all' pools the three components",
    }

    files = ["split.json", "ckpt.pt", "history.json"]
    if cfg.export:
        from cnn.export import export_onnx, export_torchscript, model_metadata

        meta = model_metadata(model, {"trained_on": str(cfg.data), "seed": cfg.seed, "inputs": iset.name,
                                      "noise": profile.name})
        for fname, fn in (("model.onnx", export_onnx), ("model.pt", export_torchscript)):
            try:
                fn(model, out / fname, metadata=meta)
                files.append(fname)
            except Exception as exc:  # keep the run; say what failed
                warnings.warn(f"export to {fname} failed: {exc}", stacklevel=1)
                print(f"{PROG}: warning: export to {fname} failed: {str(exc).splitlines()[0]}", file=sys.stderr)
    if cfg.figures:
        from cnn.figures import save_figures

        order = np.argsort(sample_id[m_te], kind="stable")
        files += [p.name for p in save_figures(out, result.history, y_te[order], p_te[order])]
    metrics["files"] = files + ["metrics.json"]
    _write_json(out / "metrics.json", metrics)

    print(f"{PROG}: {df.height} converged rows ({iset.name} inputs, {frame} frame, noise {profile.name}) -> train {metrics['n_train']}, val {metrics['n_val']}, "
          f"test {metrics['n_test']}; {cfg.epochs} epochs in {result.train_time_s:.1f} s; "
          f"best epoch {metrics['best_epoch']}")
    rows = {"cnn": metrics["test"], "mean": baselines["train_mean"]["test"], "ols": baselines["ols"]["test"]}
    rows.update({m: baselines[m]["test"] for m in CLASSICAL_METHODS if "rmse_mps" in baselines[m]["test"]})
    if "rmse_mps" in floor:
        rows["floor"] = {"rmse_mps": floor["rmse_mps"], "mae_mps": {k: math.nan for k in floor["rmse_mps"]}}
    rows["paper (as printed)"] = PAPER_TABLE3
    print(_metrics_table(rows))
    print(f"{PROG}: wrote {out}/ ({', '.join(metrics['files'])})")
    return metrics


def parse_args(argv: Sequence[str] | None = None) -> TrainConfig:
    p = Parser(prog=PROG, description="Train the paper's 1-D CNN (Table 2) on converged trims, "
                                "evaluate RMSE/MAE in m/s, export ONNX and TorchScript.")
    p.add_argument("--data", required=True, help="trim table (.parquet or .csv) from the dataset factory")
    p.add_argument("--out", default="runs/cnn", help="run folder (default: runs/cnn)")
    p.add_argument("--epochs", type=positive_int, default=100)
    p.add_argument("--batch-size", type=positive_int, default=50)
    p.add_argument("--lr", type=positive_float, default=1e-3, help="Adam learning rate (default 1e-3)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--outputs", choices=OUTPUT_MODES, default="joint",
                   help="joint (default): one Table 2 network with three outputs; per-component: "
                        "three single-output networks, the paper's single output neuron (3x the "
                        "arithmetic: batch-1 onnxruntime ~25 us instead of ~11 us)")
    p.add_argument("--arch", choices=sorted(ARCHITECTURES), default="cnn",
                   help="cnn: Table 2 (default, the reference); mlp: an alternative")
    p.add_argument("--inputs", choices=sorted(INPUT_SETS), default=DEFAULT_INPUT_SET,
                   help="named input set (cnn.inputs): paper (default, the paper's 8), autopilot (what an "
                        "autopilot logs: TAS, GNSS velocity NED, attitude, heading, altitude, controls), "
                        "autopilot_no_airspeed, autopilot_no_heading, autopilot_turning (autopilot "
                        "plus the gyro rates p, q, r)")
    p.add_argument("--frame", choices=FRAMES, default=None,
                   help="axes the network estimates the wind in (default: the input set's: ned for paper, "
                        "heading for autopilot, track without a heading); the model rotates back to NED")
    p.add_argument("--noise", default="none", metavar="NAME|FILE",
                   help="sensor noise profile (wind_factory.sensors: none, typical, conservative, or a TOML "
                        "file): a fresh draw each epoch in training, fixed seeded draws for validation/test")
    p.add_argument("--noise-seed", type=int, default=None, metavar="S", help="noise seed (default: --seed)")
    p.add_argument("--test-fraction", type=open_fraction, default=0.15)
    p.add_argument("--val-fraction", type=open_fraction, default=0.15, help="fraction of the non-test samples")
    p.add_argument("--threads", type=positive_int, default=1, help="torch intra-op threads (default 1)")
    for col in ("aircraft", "backend", "fidelity", "lateral-mode"):
        p.add_argument(f"--{col}", default=None, help=f"keep only rows with this {col.replace('-', '_')}")
    p.add_argument("--no-figures", dest="figures", action="store_false", help="skip the PNG figures")
    p.add_argument("--no-export", dest="export", action="store_false", help="skip model.onnx / model.pt")
    p.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")
    a = p.parse_args(argv)
    return TrainConfig(data=a.data, out=a.out, epochs=a.epochs, batch_size=a.batch_size, lr=a.lr, seed=a.seed,
                       outputs=a.outputs, arch=a.arch, inputs=a.inputs, frame=a.frame, noise=a.noise,
                       noise_seed=a.noise_seed, test_fraction=a.test_fraction, val_fraction=a.val_fraction,
                       threads=a.threads, aircraft=a.aircraft, backend=a.backend, fidelity=a.fidelity,
                       lateral_mode=a.lateral_mode, figures=a.figures, export=a.export, progress=a.progress)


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
