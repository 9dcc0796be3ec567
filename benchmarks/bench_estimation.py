#!/usr/bin/env python
"""Speed of the classical wind estimators on one core, batched, side by side.

    python benchmarks/bench_estimation.py [--rows 20000] [--repeats 3] [--noise typical]

Builds ``--rows`` in-house trims (headings uniform, half sideslip, half crab) with the
batched in-house solver, applies the noise profile once, then times `model_inversion` and
`wind_triangle` on the same rows (best of ``--repeats``); BLAS / OpenMP pools are limited
to one thread before numpy loads. Prints estimates per second and their ratio, plus the
iterations and convergence of the inversion.
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout

import numpy as np  # noqa: E402
import polars as pl  # noqa: E402

from wind_factory import dataset as ds  # noqa: E402
from wind_factory.estimation import model_inversion, wind_triangle_frame  # noqa: E402
from wind_factory.factory.sampling import SamplingConfig, sample_specs  # noqa: E402
from wind_factory.sensors import apply_noise, load_profile  # noqa: E402
from wind_factory.trim import make_solver  # noqa: E402


def trims(n: int) -> pl.DataFrame:
    rows = []
    for k, lateral in enumerate(("sideslip", "crab")):
        specs = sample_specs(SamplingConfig(track_mode="uniform", lateral=lateral), 0,
                             range(k * n, (k + 1) * n))
        for i, r in enumerate(make_solver(backend="inhouse", method="batched").solve_many(specs)):
            row = r.as_row()
            row.update(sample_id=k * n + i, aircraft="maraal", backend="inhouse", fidelity="paper")
            rows.append(row)
    return ds.frame_from_rows(rows).filter(pl.col("converged"))


def best(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rows", type=int, default=20_000,
                   help="trims per lateral mode (before dropping failures)")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--noise", default="typical")
    p.add_argument("--json", type=Path, default=None)
    a = p.parse_args(argv)
    frame = trims(a.rows // 2)
    prof = load_profile(a.noise)
    noisy = apply_noise(frame, prof, seed=1)
    n = noisy.height
    result = model_inversion(noisy, prof)
    t_inv = best(lambda: model_inversion(noisy, prof), a.repeats)
    t_tri = best(lambda: wind_triangle_frame(noisy), a.repeats)
    truth = noisy.select("wind_n_mps", "wind_e_mps", "wind_d_mps").to_numpy()
    out = {"rows": n, "noise": prof.name, "threads": 1,
           "model_inversion_per_s": n / t_inv, "wind_triangle_per_s": n / t_tri,
           "ratio_triangle_over_inversion": t_inv / t_tri,
           "inversion_iterations": result.iterations, "inversion_converged": float(result.converged.mean()),
           "inversion_rmse_mps": np.sqrt(np.mean((result.wind - truth) ** 2, axis=0)).round(4).tolist()}
    print(f"{n} noisy trims ({prof.name}), one thread, best of {a.repeats}:")
    print(f"  model_inversion  {out['model_inversion_per_s']:12,.0f} estimates/s  "
          f"({result.iterations} iterations, {100 * out['inversion_converged']:.2f} % converged)")
    print(f"  wind_triangle    {out['wind_triangle_per_s']:12,.0f} estimates/s  "
          f"(the inversion costs {out['ratio_triangle_over_inversion']:.0f}x the triangle)")
    if a.json:
        a.json.write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
