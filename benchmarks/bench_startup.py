"""Start-up and small builds end to end, as a user runs them (issue 23), in one run:

* ``scripts/build_dataset.py --samples 10 --workers 1``: wall time and CPU time (this
  command and its children), `--repeats` times with the JSBSim load-check cache warm
  (the median is printed), and once cold (a fresh cache folder: the check runs in its
  subprocess);
* ``scripts/build_dataset.py --samples 1500 --workers 1`` end to end (start-up included):
  trims/s = 1500 / wall;
* a plain ``simulation/do_simple_trim = 1`` loop (`bench_trim.plain_trim_loop`) on the
  same build's first `--n-loop` specs (the default sampling: sideslip), in the same run,
  once before and once after the build (their mean): the ratio of the build's end-to-end
  rate to it.

    python benchmarks/bench_startup.py [--repeats 5] [--samples 1500] [--n-loop 300] [--json out.json]

Targets: the small build <= 1.0 s wall; the 1,500-trim build >= 4x the plain mode-1 loop.
Wall times on a shared machine depend on its load: the load average is printed with them;
the CPU time (user + sys, children included) is the figure that load disturbs least.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_trim import plain_trim_loop  # noqa: E402

from wind_factory.factory.sampling import SamplingConfig, sample_specs  # noqa: E402


def timed_build(samples: int, workers: int, out: Path, cache_dir: Path) -> tuple[float, float]:
    """(wall s, CPU s of the command and its children) of one build_dataset.py run."""
    env = {**os.environ, "XDG_CACHE_HOME": str(cache_dir),
           "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, str(ROOT / "scripts" / "build_dataset.py"), "--samples", str(samples),
                    "--workers", str(workers), "--out", str(out), "--overwrite", "--no-progress"],
                   check=True, env=env, stdout=subprocess.DEVNULL, cwd=out.parent)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeats", type=int, default=5, help="warm start-up runs (default 5)")
    p.add_argument("--samples", type=int, default=1500, help="the end-to-end build's trims (default 1500)")
    p.add_argument("--n-loop", type=int, default=300, help="specs of the plain mode-1 loop (default 300)")
    p.add_argument("--json", type=Path, default=None, help="write the results here as JSON")
    a = p.parse_args(argv)
    res: dict = {"cpus": os.cpu_count(), "load_before": os.getloadavg()}
    with tempfile.TemporaryDirectory(prefix="bench_startup_") as tmp:
        tmp = Path(tmp)
        cache = tmp / "cache"
        cold = timed_build(10, 1, tmp / "small.parquet", cache)
        warm = [timed_build(10, 1, tmp / "small.parquet", cache) for _ in range(a.repeats)]
        res["small_cold"] = {"wall_s": cold[0], "cpu_s": cold[1]}
        res["small_warm"] = {"wall_s": [w for w, _ in warm], "cpu_s": [c for _, c in warm],
                             "median_wall_s": statistics.median(w for w, _ in warm),
                             "median_cpu_s": statistics.median(c for _, c in warm)}
        print(f"--samples 10 --workers 1: cold cache {cold[0]:.2f} s wall ({cold[1]:.2f} s CPU); warm, "
              f"median of {a.repeats}: {res['small_warm']['median_wall_s']:.2f} s wall "
              f"({res['small_warm']['median_cpu_s']:.2f} s CPU)   target <= 1.0 s wall", flush=True)

        specs = sample_specs(SamplingConfig(), 0, range(a.n_loop))  # the default build's first specs
        dt0, ok = plain_trim_loop(specs, "maraal", 1)      # before and after the build: the
        big = timed_build(a.samples, 1, tmp / "big.parquet", cache)   # load may change meanwhile
        dt1, _ = plain_trim_loop(specs, "maraal", 1)
        loop = 2 * a.n_loop / (dt0 + dt1)
        rate = a.samples / big[0]
        res["plain_mode1_loop"] = {"specs": a.n_loop, "trims_per_s": loop, "done_fraction": ok / a.n_loop,
                                   "before_after_trims_per_s": [a.n_loop / dt0, a.n_loop / dt1]}
        res["build_end_to_end"] = {"samples": a.samples, "wall_s": big[0], "cpu_s": big[1],
                                   "trims_per_s": rate, "ratio_to_plain_mode1": rate / loop}
        print(f"plain mode-1 loop: {loop:.1f} trims/s ({a.n_loop} specs)   --samples {a.samples} --workers 1 "
              f"end to end: {big[0]:.2f} s wall, {rate:.1f} trims/s = {rate / loop:.2f}x the loop   "
              f"target >= 4x")
    res["load_after"] = os.getloadavg()
    print(f"load average before {res['load_before'][0]:.1f}, after {res['load_after'][0]:.1f} "
          f"(on {os.cpu_count()} CPUs)")
    if a.json:
        a.json.write_text(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
