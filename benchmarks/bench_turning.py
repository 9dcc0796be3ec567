"""Turning trims against straight ones, side by side: time per trim of the same solver on
n straight specs (the factory's sampling, lateral 'sideslip', uniform track) and n turn
specs (the same draws, lateral 'coordinated', turn rate ~ U[-25, 25] deg/s), in
alternating blocks of 50 so that a change of load on the machine hits both alike; CPU
time of the process (`time.process_time`), as wall time on a shared machine measures the
other jobs.

    python benchmarks/bench_turning.py [--n 500] [--seed 0] [--repeat 1]

Prints, per solver (in-house root, JSBSim root at the full and the paper level), timed one
spec at a time (``solve``) and a block at a time (``solve_many``, as the factory solves a
batch: the JSBSim fast path's warm starts, straight and turning, and the in-house turn
trims are batched; ``solve`` of one spec, and a batch of a few, runs the same numbers on
Python floats, `trim.one_spec` and `trim.one_turn`, as numpy's fixed cost a call would be
most of its time): converged fractions, median and mean CPU time per trim, the ratio turn /
straight of the means, and for JSBSim the evaluations a trim (run_ic and frozen passes:
one for a straight trim, `turning_jsbsim.PASSES` for a turn). ``--repeat R``: each block
timed R times, its best kept (a shared machine's load only adds time).
"""

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from wind_factory.factory.sampling import SamplingConfig, sample_specs  # noqa: E402
from wind_factory.trim import make_solver  # noqa: E402

BLOCK = 50


def _time(solver, specs):
    out, times = [], []
    for s in specs:
        t0 = time.process_time()
        out.append(solver.solve(s))
        times.append(time.process_time() - t0)
    return out, times


def _time_block(solver, specs):
    """The block in one ``solve_many`` (as the factory solves a batch): each trim timed as
    the block's mean."""
    t0 = time.process_time()
    out = solver.solve_many(specs)
    return out, [(time.process_time() - t0) / len(specs)] * len(specs)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=500)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeat", type=int, default=1, help="times each block is timed (its best kept)")
    a = ap.parse_args(argv)
    base = SamplingConfig(track_mode="uniform", wind_h_max_mps=8.0)
    straight = sample_specs(base, a.seed, range(a.n))
    turns = sample_specs(SamplingConfig(track_mode="uniform", wind_h_max_mps=8.0, lateral="coordinated",
                                        turn_rate_range_degps=(-25.0, 25.0)), a.seed, range(a.n))
    for backend, fidelity in (("inhouse", "paper"), ("jsbsim", "full"), ("jsbsim", "paper")):
        solver = make_solver(backend=backend, fidelity=fidelity)
        solver.solve(straight[0])
        solver.solve(turns[0])                      # warm-up (imports, caches)
        counts = getattr(getattr(solver, "fast_path", None), "counts", None)
        for how, timer in (("one by one (solve)", _time), (f"in solve_many blocks of {BLOCK}", _time_block)):
            res = {"straight": ([], []), "turn": ([], [])}
            evals = {"straight": [0, 0], "turn": [0, 0]}
            for b0 in range(0, a.n, BLOCK):
                for name, specs in (("straight", straight), ("turn", turns)):
                    before = dict(counts) if counts else None
                    r, t = timer(solver, specs[b0:b0 + BLOCK])
                    if counts:
                        evals[name][0] += counts["evaluations"] - before["evaluations"]
                        evals[name][1] += counts["trims"] - before["trims"]
                    for _ in range(a.repeat - 1):
                        t = np.minimum(t, timer(solver, specs[b0:b0 + BLOCK])[1]).tolist()
                    res[name][0].extend(r)
                    res[name][1].extend(t)
            line = []
            for name, (r, t) in res.items():
                t = np.array(t) * 1e3
                conv = sum(x.converged for x in r) / len(r)
                ev = f", {evals[name][0] / evals[name][1]:.2f} evaluations a trim" if evals[name][1] else ""
                line.append(f"{name}: converged {conv:.1%}, median {np.median(t):.3f} ms, "
                            f"mean {t.mean():.3f} ms{ev}")
            ratio = np.mean(res["turn"][1]) / np.mean(res["straight"][1])
            print(f"{backend}/{fidelity} root, n={a.n} each, {how}: " + "; ".join(line)
                  + f"; turn/straight (means) {ratio:.2f}")


if __name__ == "__main__":
    main()
