"""Train the windowed 1-D CNN (`cnn.windowed`) on windows of simulated flights.

    python scripts/train_flight_cnn.py --flights data/flights_train --noise typical --out runs/windowed

Flights, not windows, are split: a seeded permutation of the flight ids puts
``--val-fraction`` of them in the validation split (early stopping: the epoch with the
lowest validation loss is kept); the test flights are other files altogether
(``estimate_wind.py`` on flights simulated with another seed). Sensor noise is drawn fresh
for the training logs at every epoch (seed noise_seed + epoch: augmentation; the
per-flight biases would otherwise be learnt), and once, with its own seed, for
validation. Windows
come from the segments the detector finds in each noisy copy, as at estimation time;
``--pieces all`` takes them from every piece it labels (straight, turn, orbit:
`flight_windows.PIECES`), for flights that turn (loiter, survey).

Writes ``RUN/model.onnx`` (input ``inputs_si`` float32 [N, 12, n], output ``wind_ned_mps``
[N, 3]; metadata key ``wind_factory``: kind 'windowed', input_columns, output_columns,
window, rate_hz, config), ``RUN/checkpoint.pt`` and ``RUN/metrics.json``.
"""
from __future__ import annotations

import json
import math
import sys
import time
import warnings
from pathlib import Path
from typing import Callable

import numpy as np
import polars as pl
import torch

from cnn.columns import OUTPUT_COLUMNS
from cnn.windowed import WINDOW_COLUMNS, WindowedCNN, WindowedCNNConfig
from wind_factory.cliargs import Parser, command, open_fraction, positive_float, positive_int
from wind_factory.errors import InputError
from wind_factory.fileio import atomic_path, atomic_write_text
from wind_factory.flight.log import read_log
from wind_factory.flight.noise import apply_noise, check_profile

from .flight_windows import PIECES, dataset

ONNX_INPUT, ONNX_OUTPUT, METADATA_KEY = "inputs_si", "wind_ned_mps", "wind_factory"


def split_flights(ids: np.ndarray, val_fraction: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    ids = np.unique(ids)
    perm = np.random.default_rng(seed).permutation(ids)
    n_val = max(1, int(round(val_fraction * len(ids))))
    if n_val >= len(ids):
        raise ValueError(f"{len(ids)} flight(s) cannot be split into training and validation flights")
    return np.sort(perm[n_val:]), np.sort(perm[:n_val])


def heading_targets(model: WindowedCNN, X: torch.Tensor,
                    y: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(features, target correction in the heading frame) of windows X with NED targets y."""
    feats, prior, c, s = model.frame(X)
    c, s = c[:, 0], s[:, 0]
    y_h = torch.stack([c * y[:, 0] + s * y[:, 1], -s * y[:, 0] + c * y[:, 1], y[:, 2]], 1)
    return feats, y_h - prior


def fit(train_set: Callable[[int], tuple[np.ndarray, np.ndarray]], val: tuple[np.ndarray, np.ndarray], *,
        config: WindowedCNNConfig, epochs: int, batch_size: int, lr: float, weight_decay: float, seed: int,
        log=print) -> tuple[WindowedCNN, dict]:
    """``train_set(epoch)``: that epoch's training windows (X, y) (a fresh noise draw)."""
    torch.manual_seed(seed)
    model = WindowedCNN(config)
    first = train_set(0)
    with torch.no_grad():
        feats, corr = heading_targets(model, torch.from_numpy(first[0]), torch.from_numpy(first[1]))
        model.feature_mean.copy_(feats.mean((0, 2)))
        model.feature_std.copy_(feats.std((0, 2)).clamp_min(1e-6))
        model.output_std.copy_(corr.std(0).clamp_min(1e-3))
        vf, vc = heading_targets(model, torch.from_numpy(val[0]), torch.from_numpy(val[1]))
    opt = torch.optim.AdamW(model.parameters(), lr=lr, weight_decay=weight_decay)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=epochs)
    gen = torch.Generator().manual_seed(seed)
    best, best_state, history = math.inf, None, []
    for epoch in range(epochs):
        if epoch:
            with torch.no_grad():
                X, y = train_set(epoch)
                feats, corr = heading_targets(model, torch.from_numpy(X), torch.from_numpy(y))
        model.train()
        perm = torch.randperm(len(feats), generator=gen)
        total = 0.0
        for i in range(0, len(perm), batch_size):
            b = perm[i:i + batch_size]
            loss = torch.mean((model.correction(feats[b]) - corr[b] / model.output_std) ** 2)
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss.detach()) * len(b)
        sched.step()
        model.eval()
        with torch.no_grad():
            vloss = float(torch.mean((model.correction(vf) - vc / model.output_std) ** 2))
        history.append({"epoch": epoch, "train_loss": total / len(perm), "val_loss": vloss})
        log(f"epoch {epoch:3d}  train {total / len(perm):.4f}  val {vloss:.4f}")
        if vloss < best:
            best, best_state = vloss, {k: v.clone() for k, v in model.state_dict().items()}
    model.load_state_dict(best_state)
    model.eval()
    return model, {"best_val_loss": best, "history": history}


def rmse_ned(model: WindowedCNN, X: np.ndarray, y: np.ndarray) -> dict[str, float]:
    with torch.no_grad():
        p = model(torch.from_numpy(X)).numpy()
    e = np.sqrt(np.mean((p - y) ** 2, axis=0))
    return {"north": float(e[0]), "east": float(e[1]), "down": float(e[2])}


def export_onnx(model: WindowedCNN, path: Path, metadata: dict) -> Path:
    import onnx
    cfg = model.config
    dummy = torch.zeros(2, cfg.n_channels, cfg.window, dtype=torch.float32)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(model, (dummy,), str(path), dynamo=False, opset_version=17,
                          input_names=[ONNX_INPUT], output_names=[ONNX_OUTPUT],
                          dynamic_axes={ONNX_INPUT: {0: "batch"}, ONNX_OUTPUT: {0: "batch"}})
    proto = onnx.load(str(path))
    entry = proto.metadata_props.add()
    entry.key = METADATA_KEY
    entry.value = json.dumps(metadata)
    proto.doc_string = "wind-factory windowed CNN: raw SI windows [N, 12, n] -> steady wind NED [N, 3] m/s"
    onnx.checker.check_model(proto)
    onnx.save(proto, str(path))
    return path


def model_metadata(model: WindowedCNN, **extra) -> dict:
    cfg = model.config
    return {"kind": "windowed", "input_columns": list(WINDOW_COLUMNS), "output_columns": list(OUTPUT_COLUMNS),
            "window": cfg.window, "rate_hz": cfg.rate_hz, "config": cfg.to_dict(),
            "input": f"float32 [N, {cfg.n_channels}, {cfg.window}], raw SI at {cfg.rate_hz:g} Hz",
            "output": "float32 [N, 3], steady wind north, east, down [m/s]", **extra}


def build_parser() -> Parser:
    p = Parser(prog="train_flight_cnn", description="Train the windowed 1-D CNN on simulated flight logs.")
    p.add_argument("--flights", required=True, help="training flight logs (a folder of .parquet or one file)")
    p.add_argument("--out", required=True, help="run folder")
    p.add_argument("--noise", default="typical",
                   help="noise profile for the training windows (default typical)")
    p.add_argument("--noise-seed", type=int, default=1000, help="first noise seed (default 1000)")
    p.add_argument("--val-fraction", type=open_fraction, default=0.2, help="validation flights (default 0.2)")
    p.add_argument("--window-s", type=positive_float, default=10.0, help="window length [s] (default 10)")
    p.add_argument("--rate-hz", type=positive_float, default=10.0, help="model rate [Hz] (default 10)")
    p.add_argument("--stride-s", type=positive_float, default=2.0, help="stride between training windows [s]")
    p.add_argument("--target", choices=("total", "steady"), default="total",
                   help="window target: mean total wind flown through (default) or the steady wind")
    p.add_argument("--pieces", choices=PIECES, default="straight",
                   help="windows from the straight segments (default) or from every detected piece "
                        "(straight, turn, orbit)")
    p.add_argument("--epochs", type=positive_int, default=30)
    p.add_argument("--batch-size", type=positive_int, default=128)
    p.add_argument("--lr", type=positive_float, default=1e-3)
    p.add_argument("--weight-decay", type=float, default=1e-4)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=positive_int, default=1,
                   help="torch threads (default 1: a shared machine)")
    return p


@command("train_flight_cnn")
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    torch.set_num_threads(args.threads)
    out = Path(args.out)
    try:
        check_profile(args.noise)
        df = read_log(args.flights)
        cfg = WindowedCNNConfig(window=int(round(args.window_s * args.rate_hz)), rate_hz=args.rate_hz)
        train_ids, val_ids = split_flights(df["flight_id"].to_numpy(), args.val_fraction, args.seed)
    except (InputError, ValueError) as exc:
        sys.stderr.write(f"train_flight_cnn: error: {' '.join(str(exc).split())}\n")
        return 2
    t0 = time.perf_counter()
    n, stride = cfg.window, max(1, int(round(args.stride_s * args.rate_hz)))
    tr = df.filter(pl.col("flight_id").is_in(train_ids.tolist()))
    va = df.filter(pl.col("flight_id").is_in(val_ids.tolist()))
    def train_set(epoch: int):
        X, y, _ = dataset(apply_noise(tr, args.noise, seed=args.noise_seed + epoch), cfg.rate_hz, n, stride,
                          target=args.target, pieces=args.pieces)
        return X, y
    Xv, yv, _ = dataset(apply_noise(va, args.noise, seed=args.noise_seed + 100_000), cfg.rate_hz, n, stride,
                        target=args.target, pieces=args.pieces)
    print(f"{len(train_ids)} training flights, {len(val_ids)} validation flights ({len(Xv)} windows); "
          f"a fresh '{args.noise}' noise draw every epoch")
    model, hist = fit(train_set, (Xv, yv), config=cfg, epochs=args.epochs, batch_size=args.batch_size,
                      lr=args.lr, weight_decay=args.weight_decay, seed=args.seed)
    out.mkdir(parents=True, exist_ok=True)
    meta = model_metadata(model, noise=args.noise, target=args.target, pieces=args.pieces,
                          train_flights=train_ids.tolist(),
                          val_flights=val_ids.tolist())
    with atomic_path(out / "model.onnx") as tmp:
        export_onnx(model, tmp, meta)
    with atomic_path(out / "checkpoint.pt") as tmp:
        torch.save({"config": cfg.to_dict(), "model": model.state_dict(), "metadata": meta}, tmp)
    metrics = {"val_rmse_mps": rmse_ned(model, Xv, yv), "best_val_loss": hist["best_val_loss"],
               "history": hist["history"], "val_windows": int(len(Xv)),
               "wall_s": time.perf_counter() - t0, "args": vars(args), **meta}
    atomic_write_text(out / "metrics.json", json.dumps(metrics, indent=2))
    print(f"validation RMSE per window N/E/D: {metrics['val_rmse_mps']} -> {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
