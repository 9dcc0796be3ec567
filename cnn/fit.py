"""The training loop of the paper's 1-D CNN (Section 4.2): Adam on the MSE of the
standardised outputs, mini-batches drawn by indexing a seeded permutation of preloaded
float32 tensors (no DataLoader: at batch 50 its per-step cost would be as large as the step
itself), the best validation epoch kept per network; `deterministic` fixes the threads and
algorithms while it runs. `cnn.train` runs it on a trim table (`wf-train-cnn`).
"""
from __future__ import annotations

import contextlib
import math
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch

from cnn.columns import COMPONENTS, OUTPUT_COLUMNS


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
            for (w, b), wt, bt in zip(self.layers, self.params[0::2], self.params[1::2], strict=True):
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
            "train_mse_mps2": {c: float(v) for c, v in zip(COMPONENTS, train_mse * out_var, strict=True)},
            "val_mse_mps2": {c: float(v) for c, v in zip(COMPONENTS, val_mse * out_var, strict=True)},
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
