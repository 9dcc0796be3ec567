"""Benchmark of the dataset factory, in one run:

* trims/s of `build_dataset(BuildConfig(...))` with --workers 1 and 2 (and their ratio) for every backend
  that can be built now (JSBSim full and paper, in-house paper) plus a null solver that
  measures the factory's own overhead; a backend that cannot be built is reported as such;
* the same solver's single-process throughput without the factory (solve_many in-line)
  and, for JSBSim, a bare loop of JSBSim's own do_simple_trim on the same specs in the same
  run (`bench_trim.bare_jsbsim_loop`): the ratios of in-line and 1-worker factory rates to it;
* peak memory (resource.getrusage: this process and its largest child);
* optionally (--full-build) the wall time of the default build (25,000 trims, JSBSim, full).

    python benchmarks/bench_factory.py [--samples 600] [--json out.json] [--full-build]

Timings depend on the machine; the numbers printed say how many CPUs it had.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from wind_factory.factory import BuildConfig, SamplingConfig, build_dataset, sample_specs  # noqa: E402
from wind_factory.trim.spec import TrimResult  # noqa: E402


class NullSolver:
    """Returns a converged, all-NaN trim at once: the factory's overhead alone."""
    backend = "null"
    method = "null"

    def solve(self, spec):
        return TrimResult(spec=spec, method="null", converged=True, fail_reason=None,
                          residuals=(0.0,) * 6)

    def solve_many(self, specs):
        return [self.solve(s) for s in specs]


def make_null_solver(**_):
    return NullSolver()


CASES = [  # (label, backend, fidelity, solver factory or None for make_solver)
    ("null", "null", "full", make_null_solver),
    ("jsbsim/full", "jsbsim", "full", None),
    ("jsbsim/paper", "jsbsim", "paper", None),
    ("inhouse/paper", "inhouse", "paper", None),
]


def _maxrss_mib(who) -> float:
    return resource.getrusage(who).ru_maxrss / 1024.0  # KiB on Linux


def bench_inline(backend, fidelity, n) -> dict:
    from wind_factory.trim import make_solver
    t0 = time.perf_counter()
    solver = make_solver(backend=backend, fidelity=fidelity)
    t_build = time.perf_counter() - t0
    specs = sample_specs(SamplingConfig(), 0, range(n))
    t0 = time.perf_counter()
    res = solver.solve_many(specs)
    dt = time.perf_counter() - t0
    out = {"build_s": t_build, "trims_per_s": n / dt, "converged_fraction": sum(r.converged for r in res) / n}
    if backend == "jsbsim":
        from bench_trim import bare_jsbsim_loop
        dt_bare, _ = bare_jsbsim_loop(specs, solver.model)
        out["bare_trims_per_s"] = n / dt_bare
    return out


def bench_case(label, backend, fidelity, factory, n, workers_list, tmp, scope) -> dict:
    out: dict = {"backend": backend, "fidelity": fidelity, "samples": n}
    if factory is None:
        try:
            out["inline"] = bench_inline(backend, fidelity, min(n, 200))
        except Exception as e:  # the solver does not exist (yet) or cannot be built
            return {**out, "available": False, "why": f"{type(e).__name__}: {e}"}
    out["available"] = True
    for w in workers_list:
        path = Path(tmp) / f"{label.replace('/', '_')}_w{w}.parquet"
        t0 = time.perf_counter()
        config = BuildConfig(samples=n, workers=w, backend=backend, fidelity=fidelity,
                             solver_factory=factory, chunk_size=max(10, n // (8 * w)),
                             solver_scope=scope)
        rep = build_dataset(config, path, progress=False, overwrite=True)
        out[f"workers{w}"] = {"trims_per_s": rep.trims_per_s, "wall_s": time.perf_counter() - t0,
                              "solve_wall_s": rep.solve_wall_s,
                              "converged_fraction": rep.converged_fraction}
    if len(workers_list) == 2:
        a, b = workers_list
        out["speedup"] = out[f"workers{b}"]["trims_per_s"] / out[f"workers{a}"]["trims_per_s"]
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--samples", type=int, default=600, help="trims per case (default 600)")
    p.add_argument("--workers", type=int, nargs=2, default=[1, 2], metavar=("A", "B"),
                   help="the two worker counts to compare (default 1 2)")
    p.add_argument("--solver-scope", choices=("worker", "chunk"), default="worker")
    p.add_argument("--only", nargs="*", default=None, help="case labels to run (default all)")
    p.add_argument("--full-build", action="store_true",
                   help="also time the default build (25,000 JSBSim full trims, 2 workers)")
    p.add_argument("--json", type=Path, default=None, help="write the results here as JSON")
    a = p.parse_args(argv)

    result: dict = {"machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                                "platform": platform.platform()},
                    "solver_scope": a.solver_scope, "cases": {}}
    with tempfile.TemporaryDirectory(prefix="bench_factory_") as tmp:
        for label, backend, fidelity, factory in CASES:
            if a.only and label not in a.only:
                continue
            r = bench_case(label, backend, fidelity, factory, a.samples, a.workers, tmp,
                           a.solver_scope)
            result["cases"][label] = r
            if not r["available"]:
                print(f"{label:14s} not available: {r['why']}")
                continue
            w1, w2 = (r[f"workers{w}"] for w in a.workers)
            inline = f"  inline {r['inline']['trims_per_s']:8.1f}/s" if "inline" in r else ""
            if "bare_trims_per_s" in r.get("inline", {}):
                bare = r["inline"]["bare_trims_per_s"]
                inline += (f"  bare do_simple_trim {bare:6.1f}/s "
                           f"(inline {r['inline']['trims_per_s'] / bare:.2f}x, "
                           f"workers {a.workers[0]} {w1['trims_per_s'] / bare:.2f}x)")
            print(f"{label:14s} workers {a.workers[0]}: {w1['trims_per_s']:8.1f} trims/s   "
                  f"workers {a.workers[1]}: {w2['trims_per_s']:8.1f} trims/s   "
                  f"ratio {r['speedup']:.2f}{inline}   converged {100 * w2['converged_fraction']:.1f} %",
                  flush=True)
        if a.full_build:
            t0 = time.perf_counter()
            rep = build_dataset(BuildConfig(workers=2, solver_scope=a.solver_scope),
                                Path(tmp) / "full.parquet", progress=True)
            result["full_build"] = {"samples": rep.samples, "wall_s": time.perf_counter() - t0,
                                    "trims_per_s": rep.trims_per_s,
                                    "converged_fraction": rep.converged_fraction}
            print(f"default build: {rep.samples} trims in {result['full_build']['wall_s']:.1f} s "
                  f"({rep.trims_per_s:.1f} trims/s), converged {100 * rep.converged_fraction:.2f} %")
    result["peak_rss_mib"] = {"self": _maxrss_mib(resource.RUSAGE_SELF),
                              "largest_child": _maxrss_mib(resource.RUSAGE_CHILDREN)}
    print(f"peak RSS: this process {result['peak_rss_mib']['self']:.0f} MiB, largest child "
          f"{result['peak_rss_mib']['largest_child']:.0f} MiB (on {os.cpu_count()} CPUs)")
    if a.json:
        a.json.write_text(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
