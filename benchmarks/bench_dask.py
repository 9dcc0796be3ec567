"""The Dask runner against the multiprocessing pool, in one run, and what it predicts past
one machine.

1. Throughput: the same BuildConfig (default: JSBSim at full fidelity, the README's main
   job, 10,000 specs in chunks of 250) built with ``runner='multiprocessing'`` and with
   ``runner='dask'`` (a LocalCluster) on the same number of workers (2), side by side, in
   rounds of alternating order; the ratio dask / multiprocessing of the trims/s of the
   whole build, each runner starting its own processes (target >= 0.9), and of the solve
   phase alone. Whether the two datasets are identical is printed too (they must be, at
   either solver scope: every JSBSim trim starts from the canonical initial condition).
2. Overhead: a null solver (no work) on a real ``dask scheduler`` + ``dask worker
   --nworkers 2 --nthreads 1`` pair on localhost, chunks of 1 and of 200 rows:
   o_w  the per-chunk latency a worker slot pays (W * wall / chunks - null solve time),
   s    the scheduler's CPU seconds per chunk (its process's CPU time / chunks),
   c(S) = a + b S  the client's CPU seconds per chunk of S rows while the chunks are solved
        (gathering the result, writing the part), from the two chunk sizes;
   e    the client's CPU seconds per row after the last chunk (assembling the parts and
        writing the dataset): a tail of N e seconds for N trims, not a rate limit.
   The pool's per-chunk latency from the same null run is printed beside o_w.
3. The model, on paper (tail effects ignored: many more chunks than workers). W workers,
   chunks of S trims, t worker-seconds per trim (measured in-process, no factory):
       workers:   X_w = W S / (S t + o_w)        (they work in parallel)
       scheduler: X_s = S / s                    (one process handles every chunk)
       client:    X_c = S / (a + b S)            (one process writes every part)
       X(W, S) = min(X_w, X_s, X_c)   [trims/s];  a build of N trims takes N / X + N e
   The chunk size to use at W workers is the smallest S with worker efficiency
   S t / (S t + o_w) >= 95 % and the scheduler and the client each busy <= 80 % at the
   rate the workers would deliver (X_w s / S <= 0.8, X_w c(S) / S <= 0.8: a serial stage
   near 100 % makes results queue up). When W b / t > 0.8 no chunk size does it: the
   client's per-row cost caps the build near 1 / b trims/s (split the sample range over
   several builds, each its own client, to go past that). The prediction holds for datasets
   of at least 10 W S trims (tail <= 10 %). Not in the model: the scheduler's per-worker
   heartbeats (it stretches their interval as a cluster grows) and the network (results
   are ~100 bytes per trim). On a 2-core machine o_w also holds the CPU the scheduler and
   the client take from the workers, so it is an upper bound.

    python benchmarks/bench_dask.py [--samples 10000] [--chunk-size 250] [--workers 2] [--rounds 2]
                                    [--backend jsbsim] [--solver-scope worker] [--json F]

Timings depend on the machine (its CPU count is printed); compare ratios, not numbers.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import signal
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench_factory import NullSolver, make_null_solver  # noqa: E402  (this folder)

from wind_factory import dataset as ds  # noqa: E402
from wind_factory.factory import BuildConfig, SamplingConfig, build_dataset, sample_specs  # noqa: E402
from wind_factory.runner.dask_runner import DaskRunner  # noqa: E402

DASK = Path(sys.executable).with_name("dask")
TARGET_RATIO = 0.9
PREDICT_AT = (100, 1000)


# --------------------------------------------------------------------------- measurements

def per_trim_s(backend: str, fidelity: str | None, n: int = 200) -> float:
    """Seconds per trim of the solver itself, in this process (worker-seconds per trim)."""
    from wind_factory.trim import default_fidelity, make_solver
    solver = make_solver(backend=backend, fidelity=fidelity or default_fidelity(backend),
                         **({"method": "batched"} if backend == "inhouse" else {}))
    specs = sample_specs(SamplingConfig(), 0, range(n))
    solver.solve_many(specs[:10])  # warm
    t0 = time.perf_counter()
    solver.solve_many(specs)
    return (time.perf_counter() - t0) / n


def _one_build(cfg: BuildConfig, runner: str, path: Path) -> dict:
    c = replace(cfg, runner=runner)
    t0 = time.perf_counter()
    eng = DaskRunner(workers=c.workers) if runner == "dask" else None
    startup = 0.0
    try:
        if eng is not None:
            eng.open()
            startup = time.perf_counter() - t0
        rep = build_dataset(c, path, progress=False, overwrite=True, runner=eng)
    finally:
        if eng is not None:
            eng.close()
    wall = time.perf_counter() - t0
    return {"wall_s": wall, "trims_per_s_whole": cfg.samples / wall, "startup_s": startup,
            "solve_wall_s": rep.solve_wall_s, "trims_per_s_solve": rep.trims_per_s,
            "converged_fraction": rep.converged_fraction}


def throughput(cfg: BuildConfig, tmp: Path, rounds: int) -> dict:
    """`rounds` rounds, the order of the runners alternating (drift on a shared machine
    cancels); ratio = dask / multiprocessing trims/s of the whole build (each runner's
    process start-up included) and of the solve phase alone."""
    out: dict = {"rounds": []}
    for k in range(rounds):
        order = ("multiprocessing", "dask") if k % 2 == 0 else ("dask", "multiprocessing")
        r = {e: _one_build(cfg, e, tmp / f"{e}.parquet") for e in order}
        r["ratio_whole"] = r["dask"]["trims_per_s_whole"] / r["multiprocessing"]["trims_per_s_whole"]
        r["ratio_solve"] = r["dask"]["trims_per_s_solve"] / r["multiprocessing"]["trims_per_s_solve"]
        out["rounds"].append(r)
    a = ds.comparable(ds.read_dataset(tmp / "multiprocessing.parquet"))
    b = ds.comparable(ds.read_dataset(tmp / "dask.parquet"))
    out["identical"] = a.equals(b)
    if not out["identical"]:
        out["differing_values"] = sum(int((~(a[c] == b[c]) & ~(a[c].is_nan() & b[c].is_nan())
                                           if a[c].dtype.is_float() else ~(a[c] == b[c])).sum())
                                      for c in a.columns)
    for key in ("ratio_whole", "ratio_solve"):
        out[key] = sum(r[key] for r in out["rounds"]) / rounds
    return out


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _cpu_s(pid: int) -> float:
    import psutil
    t = psutil.Process(pid).cpu_times()
    return t.user + t.system


def overhead(workers: int, tmp: Path, sizes=((1, 400), (200, 20))) -> dict:
    """Null-solver builds on a real scheduler + worker pair: per-chunk costs."""
    from distributed import Client
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(Path(__file__).resolve().parent), str(Path(__file__).resolve().parents[1]),
         os.environ.get("PYTHONPATH", "")])}
    procs = []
    try:
        for args in ([DASK, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                      "--no-dashboard", "--dashboard-address", "127.0.0.1:0"],
                     [DASK, "worker", addr, "--nworkers", str(workers), "--nthreads", "1",
                      "--no-dashboard", "--host", "127.0.0.1"]):
            procs.append(subprocess.Popen([str(a) for a in args], env=env, cwd=tmp,
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                          start_new_session=True))
        with Client(addr, timeout=60, set_as_default=False) as c:
            c.wait_for_workers(workers, timeout=60)
        sched = procs[0].pid
        runs = []
        for size, chunks in sizes:
            n = size * chunks
            cfg = BuildConfig(samples=n, chunk_size=size, batch_size=size, backend="null",
                              fidelity="full", solver_factory=make_null_solver, workers=workers)
            null_t = _null_row_s(cfg)
            plan = cfg.resolve()  # resolved outside the timing: its cost is per build, not per chunk
            row: dict = {"chunk_size": size, "chunks": chunks, "null_solve_s_per_row": null_t}
            for runner in ("dask", "multiprocessing"):
                eng = _Timed(DaskRunner(address=addr) if runner == "dask" else
                             replace(cfg, runner=runner).make_runner())
                eng.open()
                s0, c0 = _cpu_s(sched), time.process_time()
                rep = build_dataset(plan, tmp / f"null_{runner}_{size}.parquet",
                                    progress=False, overwrite=True, runner=eng)
                wall, cpu, s_cpu = (rep.solve_wall_s, time.process_time() - c0,
                                    _cpu_s(sched) - s0)
                eng.close()
                row[runner] = {"solve_wall_s": wall, "client_cpu_s_per_chunk": eng.cpu_s / chunks,
                               "client_tail_cpu_s_per_row": (cpu - eng.cpu_s) / n,
                               "worker_latency_s_per_chunk": workers * wall / chunks - size * null_t,
                               **({"scheduler_cpu_s_per_chunk": s_cpu / chunks}
                                  if runner == "dask" else {})}
            runs.append(row)
    finally:
        for p in procs:
            try:
                os.killpg(p.pid, signal.SIGTERM)
                p.wait(timeout=15)
            except (ProcessLookupError, subprocess.TimeoutExpired):
                try:
                    os.killpg(p.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
    (s1, d1), (s2, d2) = [(r["chunk_size"], r["dask"]) for r in runs]
    b = (d2["client_cpu_s_per_chunk"] - d1["client_cpu_s_per_chunk"]) / (s2 - s1)
    a = d1["client_cpu_s_per_chunk"] - b * s1
    return {"runs": runs, "o_w_s": d1["worker_latency_s_per_chunk"],
            "tail_s_per_row": d2["client_tail_cpu_s_per_row"],
            "s_sched_s": d1["scheduler_cpu_s_per_chunk"], "client_a_s": a, "client_b_s": max(b, 0.0),
            "pool_o_w_s": runs[0]["multiprocessing"]["worker_latency_s_per_chunk"]}


class _Timed:
    """A runner whose `run` records this process's CPU time (the client's, in the solve
    phase: gathering results, writing parts, progress), the rest delegated."""

    def __init__(self, runner):
        self.runner, self.cpu_s = runner, 0.0

    def __getattr__(self, name):
        return getattr(self.runner, name)

    def run(self, *args, **kwargs):
        c0 = time.process_time()
        try:
            return self.runner.run(*args, **kwargs)
        finally:
            self.cpu_s = time.process_time() - c0


def _null_row_s(cfg: BuildConfig) -> float:
    """The null solver's own cost per row through solve_rows, in this process."""
    from wind_factory.factory.work import solve_rows
    job = cfg.resolve().job()
    ids = list(range(min(cfg.samples, 2000)))
    t0 = time.perf_counter()
    solve_rows(NullSolver(), job, ids)
    return (time.perf_counter() - t0) / len(ids)


# --------------------------------------------------------------------------- the model

def predict(w: int, s: int, t: float, m: dict) -> dict:
    c = m["client_a_s"] + m["client_b_s"] * s
    xw = w * s / (s * t + m["o_w_s"])
    xs = s / m["s_sched_s"] if m["s_sched_s"] > 0 else float("inf")
    xc = s / c if c > 0 else float("inf")
    x = min(xw, xs, xc)
    return {"trims_per_s": x, "bound": ("workers" if x == xw else "scheduler" if x == xs else "client"),
            "worker_efficiency": s * t / (s * t + m["o_w_s"]),
            "scheduler_busy": xw * m["s_sched_s"] / s, "client_busy": xw * c / s}


def chunk_size_for(w: int, t: float, m: dict, s_max: int = 1_000_000) -> dict:
    s = 1
    while s <= s_max:
        p = predict(w, s, t, m)
        if p["worker_efficiency"] >= 0.95 and p["scheduler_busy"] <= 0.8 and p["client_busy"] <= 0.8:
            return {"chunk_size": s, **p, "min_dataset": 10 * w * s}
        s = s + 1 if s < 20 else int(s * 1.05) + 1
    return {"chunk_size": None, "client_cap_trims_per_s": 1 / m["client_b_s"] if m["client_b_s"] else None,
            **predict(w, s_max, t, m)}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--samples", type=int, default=10000)
    p.add_argument("--chunk-size", type=int, default=250)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--backend", choices=("jsbsim", "inhouse"), default="jsbsim")
    p.add_argument("--solver-scope", choices=("worker", "chunk"), default="worker")
    p.add_argument("--rounds", type=int, default=2,
                   help="throughput rounds, the runners' order alternating (default 2)")
    p.add_argument("--json", type=Path, default=None)
    a = p.parse_args(argv)
    cfg = BuildConfig(samples=a.samples, chunk_size=a.chunk_size, workers=a.workers,
                      backend=a.backend, solver_scope=a.solver_scope)
    res: dict = {"machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                             "platform": platform.platform()},
                 "config": {"samples": a.samples, "chunk_size": a.chunk_size, "workers": a.workers,
                            "backend": a.backend, "solver_scope": a.solver_scope}}
    with tempfile.TemporaryDirectory(prefix="bench_dask_") as tmp:
        tmp = Path(tmp)
        r = res["throughput"] = throughput(cfg, tmp, a.rounds)
        print(f"{a.backend} {a.samples} trims, chunks of {a.chunk_size}, {a.workers} workers, "
              f"solver scope {a.solver_scope} (on {os.cpu_count()} CPUs)")
        for k, rd in enumerate(r["rounds"]):
            mp, dk = rd["multiprocessing"], rd["dask"]
            print(f"  round {k + 1}: whole build  multiprocessing {mp['trims_per_s_whole']:7.1f} trims/s"
                  f" ({mp['wall_s']:.1f} s)   dask LocalCluster {dk['trims_per_s_whole']:7.1f} trims/s "
                  f"({dk['wall_s']:.1f} s, {dk['startup_s']:.1f} s of it starting the cluster)   "
                  f"ratio {rd['ratio_whole']:.2f};  solve phase ratio {rd['ratio_solve']:.2f}")
        verdict = "PASS" if r["ratio_whole"] >= TARGET_RATIO else "BELOW TARGET"
        print(f"  dask / multiprocessing, whole build (start-up included): {r['ratio_whole']:.2f} "
              f"(target >= {TARGET_RATIO}: {verdict}); solve phase: {r['ratio_solve']:.2f} (the "
              f"pool's includes starting its processes, the running cluster's does not)")
        print(f"  datasets identical: {r['identical']}"
              + ("" if r["identical"] else f" ({r['differing_values']} values differ: a reused "
                 f"solver's history; --solver-scope chunk makes them identical)"))
        m = res["overhead"] = overhead(a.workers, tmp)
        print(f"per-chunk costs (null solver, scheduler + {a.workers} workers on localhost):")
        print(f"  worker latency o_w {1e3 * m['o_w_s']:.2f} ms/chunk (pool: "
              f"{1e3 * m['pool_o_w_s']:.2f} ms)   scheduler s {1e3 * m['s_sched_s']:.2f} ms CPU/chunk"
              f"   client c(S) = {1e3 * m['client_a_s']:.2f} ms + {1e6 * m['client_b_s']:.2f} us x S"
              f"   tail e {1e6 * m['tail_s_per_row']:.2f} us/row")
    t = res["per_trim_s"] = per_trim_s(a.backend, None)
    print(f"model: t = {1e3 * t:.2f} ms per {a.backend} trim (in-process); X(W, S) = "
          f"min(W S / (S t + o_w), S / s, S / (a + b S))")
    res["predictions"] = {}
    for w in PREDICT_AT:
        at_default = predict(w, 250, t, m)
        pick = chunk_size_for(w, t, m)
        res["predictions"][w] = {"chunk_250": at_default, "recommended": pick}
        line = (f"  W = {w:5d}: chunks of 250 -> {at_default['trims_per_s']:9.0f} trims/s "
                f"({at_default['bound']}-bound, "
                f"workers {100 * at_default['worker_efficiency']:.0f} % busy); ")
        if pick["chunk_size"] is None:
            line += (f"no chunk size keeps the client <= 80 % busy: it caps the build near "
                     f"{pick['client_cap_trims_per_s']:.0f} trims/s")
        else:
            line += (f"use chunks of >= {pick['chunk_size']} -> {pick['trims_per_s']:.0f} trims/s "
                     f"(datasets of >= {pick['min_dataset']:,} trims)")
        print(line)
    if a.json:
        a.json.write_text(json.dumps(res, indent=1, default=str))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
