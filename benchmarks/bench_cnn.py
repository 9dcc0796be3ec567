#!/usr/bin/env python
"""Speed of the paper's 1-D CNN: training time, and inference in eager torch, TorchScript
and onnxruntime side by side.

    python benchmarks/bench_cnn.py [--epochs 5] [--rows 25000] [--outputs per-component joint]
                                   [--inputs paper autopilot]

Training: a synthetic table of ``--rows`` converged trims (the paper's 25,000), split
15 % / 15 % as ``wf-train-cnn`` does, batch 50, Adam; ``--epochs`` epochs are timed and
extrapolated linearly to 100 epochs (the per-epoch cost is constant: same number of
steps, same shapes). Inference: the trained model at batch 1 (mean latency per call over
``--calls`` calls after a warm-up) and at batch 10,000 (throughput over ``--repeats``
calls), each runtime given its native input (a torch tensor, a numpy array), one thread
(torch ``--threads``, onnxruntime ``intra_op_num_threads=1``).
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout

import numpy as np  # noqa: E402
import torch  # noqa: E402

from cnn.columns import OUTPUT_COLUMNS  # noqa: E402
from cnn.data import split_by_sample_id  # noqa: E402
from cnn.export import export_onnx, export_torchscript, onnx_session  # noqa: E402
from cnn.framing import build_estimator, features_np, to_frame_np  # noqa: E402
from cnn.inputs import INPUT_SETS, feature_names, get_input_set  # noqa: E402
from cnn.model import build_model  # noqa: E402
from cnn.synthetic import make_synthetic_trims  # noqa: E402
from cnn.train import deterministic, fit  # noqa: E402


def _time_calls(fn, calls: int, warmup: int) -> float:
    """Mean seconds per call: the median over 5 blocks of ``calls / 5`` calls."""
    for _ in range(warmup):
        fn()
    block = max(1, calls // 5)
    means = []
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(block):
            fn()
        means.append((time.perf_counter() - t0) / block)
    return statistics.median(means)


def bench(outputs: str, *, rows: int, epochs: int, threads: int, calls: int, repeats: int,
          batch_size: int, big_batch: int, inputs: str = "paper") -> dict:
    df = make_synthetic_trims(rows, seed=0, failed_fraction=0.0)
    iset = get_input_set(inputs)
    ids = df["sample_id"].to_numpy()
    x = df.select(iset.columns).to_numpy()
    y = df.select(OUTPUT_COLUMNS).to_numpy()
    m_tr, m_va, _ = split_by_sample_id(ids, seed=0).masks(ids)
    with deterministic(threads):
        torch.manual_seed(0)
        n_feat = len(feature_names(iset.columns, iset.frame))
        network = build_model("cnn", outputs=outputs, n_inputs=n_feat, conv1_kernel=n_feat)
        model = build_estimator(iset.columns, iset.frame, network)  # the paper's set: the network itself
        f, t = features_np(model, x), to_frame_np(model, x, y)
        network.set_standardization(f[m_tr].mean(0), f[m_tr].std(0), t[m_tr].mean(0), t[m_tr].std(0))
        res = fit(network, f[m_tr], t[m_tr], f[m_va], t[m_va], epochs=epochs, batch_size=batch_size,
                  progress=False)
    n_train = int(m_tr.sum())
    steps = -(-n_train // batch_size)
    out = {
        "outputs": outputs,
        "inputs": f"{iset.name} ({len(iset.columns)} columns, {iset.frame} frame)",
        "n_parameters": sum(p.numel() for p in model.parameters()),
        "train": {"rows": rows, "n_train": n_train, "batch_size": batch_size, "steps_per_epoch": steps,
                  "epochs_timed": epochs, "s_per_epoch": res.train_time_s / epochs,
                  "ms_per_step": res.train_time_s / (epochs * steps) * 1e3,
                  "s_per_100_epochs_extrapolated": res.train_time_s / epochs * 100},
    }

    torch.set_num_threads(threads)
    model.eval()
    with tempfile.TemporaryDirectory() as tmp:
        onnx_path = export_onnx(model, Path(tmp) / "model.onnx")
        pt_path = export_torchscript(model, Path(tmp) / "model.pt")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            scripted = torch.jit.load(str(pt_path))
        sess = onnx_session(onnx_path, threads=1)
    in_name = sess.get_inputs()[0].name
    out_name = sess.get_outputs()[0].name
    xb = np.ascontiguousarray(np.resize(x, (big_batch, x.shape[1])), dtype=np.float32)
    x1 = xb[:1].copy()
    t1, tb = torch.from_numpy(x1), torch.from_numpy(xb)

    with torch.inference_mode():
        # sanity: all three agree
        ref = model(tb).numpy()
        d_ts = float(np.abs(scripted(tb).numpy() - ref).max())
        d_ort = float(np.abs(sess.run([out_name], {in_name: xb})[0] - ref).max())
        runtimes = {
            "eager": (lambda: model(t1), lambda: model(tb)),
            "torchscript": (lambda: scripted(t1), lambda: scripted(tb)),
            "onnxruntime": (lambda: sess.run([out_name], {in_name: x1}),
                            lambda: sess.run([out_name], {in_name: xb})),
        }
        inference = {}
        for name, (one, big) in runtimes.items():
            lat = _time_calls(one, calls, warmup=max(200, calls // 10))
            per_big = _time_calls(big, repeats, warmup=3)
            inference[name] = {"batch1_us": lat * 1e6, f"batch{big_batch}_ms": per_big * 1e3,
                               "throughput_rows_per_s": big_batch / per_big}
    out["inference"] = inference
    out["max_abs_diff_mps"] = {"torchscript": d_ts, "onnxruntime": d_ort}
    out["_onnx_batch1"] = lambda: sess.run([out_name], {in_name: x1})  # for the interleaved comparison
    return out


def interleaved_onnx_batch1(results: list[dict], calls: int, rounds: int = 8) -> list[float]:
    """Batch-1 onnxruntime latency [us] of every model, measured in ``rounds`` interleaved
    blocks of ``calls / rounds`` calls (model A, B, ..., A, B, ...): load from other jobs on a
    shared machine then hits every model alike; the median block per model."""
    fns = [r.pop("_onnx_batch1") for r in results]
    blocks: list[list[float]] = [[] for _ in fns]
    n = max(1, calls // rounds)
    for fn in fns:
        for _ in range(200):
            fn()
    for _ in range(rounds):
        for k, fn in enumerate(fns):
            t0 = time.perf_counter()
            for _ in range(n):
                fn()
            blocks[k].append((time.perf_counter() - t0) / n * 1e6)
    return [statistics.median(b) for b in blocks]


def report(r: dict, big_batch: int) -> str:
    t = r["train"]
    lines = [
        f"== outputs={r['outputs']}, inputs {r['inputs']} ({r['n_parameters']} parameters)",
        f"training: {t['n_train']} rows, batch {t['batch_size']} -> {t['steps_per_epoch']} steps/epoch; "
        f"{t['epochs_timed']} epochs timed: {t['s_per_epoch']:.3f} s/epoch ({t['ms_per_step']:.3f} ms/step) "
        f"-> {t['s_per_100_epochs_extrapolated']:.1f} s for 100 epochs (extrapolated)",
        f"{'runtime':14s}{'batch-1 (us)':>14s}{'vs eager':>10s}{f'batch-{big_batch} (ms)':>20s}"
        f"{'rows/s':>12s}{'vs eager':>10s}",
    ]
    e = r["inference"]["eager"]
    for name, v in r["inference"].items():
        lines.append(f"{name:14s}{v['batch1_us']:14.1f}{e['batch1_us'] / v['batch1_us']:9.2f}x"
                     f"{v[f'batch{big_batch}_ms']:20.2f}{v['throughput_rows_per_s']:12.0f}"
                     f"{v['throughput_rows_per_s'] / e['throughput_rows_per_s']:9.2f}x")
    lines.append(f"max |diff| vs eager (m/s): torchscript {r['max_abs_diff_mps']['torchscript']:.2e}, "
                 f"onnxruntime {r['max_abs_diff_mps']['onnxruntime']:.2e}")
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--epochs", type=int, default=5, help="epochs to time (extrapolated to 100)")
    p.add_argument("--rows", type=int, default=25_000)
    p.add_argument("--outputs", nargs="+", default=["per-component", "joint"],
                   choices=["per-component", "joint"])
    p.add_argument("--inputs", nargs="+", default=["paper", "autopilot"], choices=sorted(INPUT_SETS),
                   help="input sets (cnn.inputs); the autopilot set's model holds its heading frame")
    p.add_argument("--threads", type=int, default=1, help="torch threads for training and torch inference")
    p.add_argument("--batch-size", type=int, default=50)
    p.add_argument("--calls", type=int, default=5000, help="batch-1 calls per runtime")
    p.add_argument("--repeats", type=int, default=20, help="large-batch calls per runtime")
    p.add_argument("--big-batch", type=int, default=10_000)
    p.add_argument("--json", type=Path, default=None, help="also write the results here")
    a = p.parse_args(argv)
    import onnxruntime

    print(f"torch {torch.__version__}, onnxruntime {onnxruntime.__version__}, "
          f"{torch.get_num_threads()} torch threads available, using {a.threads}")
    results = []
    for inputs in a.inputs:
        for outputs in a.outputs:
            r = bench(outputs, rows=a.rows, epochs=a.epochs, threads=a.threads, calls=a.calls,
                      repeats=a.repeats, batch_size=a.batch_size, big_batch=a.big_batch, inputs=inputs)
            print(report(r, a.big_batch), flush=True)
            results.append(r)
    lat = interleaved_onnx_batch1(results, a.calls)
    print("== onnxruntime batch-1, interleaved blocks (median):")
    for r, us in zip(results, lat, strict=True):
        r["onnxruntime_batch1_interleaved_us"] = us
        print(f"{r['inputs']:40s} {r['outputs']:14s} {us:8.1f} us  ({us / lat[0]:.2f}x the first)")
    if a.json:
        a.json.write_text(json.dumps(results, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
