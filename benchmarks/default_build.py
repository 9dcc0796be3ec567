"""The README's main job, timed: ``scripts/build_dataset.py --workers 2`` (25,000 Maraal trims
on JSBSim at full fidelity), its wall time, CPU time (user + sys of the command and its
workers: the figure a shared machine's load disturbs least), converged count and the
machine's load before and after, written to ``results/default_build.json`` (the README's
opening figures come from it: tests/test_results_readme.py checks them).

    .venv/bin/python benchmarks/default_build.py [--out data/x.parquet] [--result results/default_build.json]

Optionally ``--compare OLD.parquet``: every column but ``solve_time_s`` of the new dataset
against an older build of the same command (equal rows, the largest relative difference).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from wind_factory import dataset as ds  # noqa: E402
from wind_factory.fileio import atomic_write_text  # noqa: E402


def compare(new: Path, old: Path) -> dict:
    """Equal rows and values in every column of the old file but solve_time_s (the old one
    read raw, so a column a newer schema adds is listed, not filled in): the count of values
    that differ at all and the largest relative difference over the float columns."""
    import polars as pl
    a, b = ds.read_dataset(new), pl.read_parquet(old)
    cols = [c for c in b.columns if c != "solve_time_s"]
    added = [c for c in a.columns if c not in b.columns]
    if a.height != b.height or any(c not in a.columns for c in cols):
        return {"same_shape": False, "rows": [a.height, b.height]}
    differ, worst = 0, 0.0
    for c in cols:
        x, y = a[c], b[c]
        if x.dtype.is_float():
            xv, yv = x.to_numpy(), y.to_numpy()
            both_nan = np.isnan(xv) & np.isnan(yv)
            d = (xv != yv) & ~both_nan
            differ += int(d.sum())
            if d.any():
                rel = np.abs(xv[d] - yv[d]) / np.maximum(np.abs(yv[d]), 1e-300)
                worst = max(worst, float(np.nanmax(rel)))
        else:
            differ += int((x != y).sum())
    return {"same_shape": True, "columns_compared": len(cols), "columns_added": added,
            "values_differing": differ, "max_relative_difference": worst}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default=str(ROOT / "data" / "default_build.parquet"))
    p.add_argument("--result", default=str(ROOT / "results" / "default_build.json"))
    p.add_argument("--compare", default=None, help="an older build of the same command")
    a = p.parse_args(argv)
    cmd = [sys.executable, str(ROOT / "scripts" / "build_dataset.py"), "--workers", "2", "--no-progress",
           "--out", a.out, "--overwrite"]
    load0 = os.getloadavg()[0]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, cwd=ROOT)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    df = ds.read_dataset(a.out)
    out = {"command": "scripts/build_dataset.py --workers 2", "wall_s": round(wall, 1),
           "cpu_s": round(cpu, 1), "samples": df.height, "converged": int(df["converged"].sum()),
           "cores": os.cpu_count(), "load_average_1min_before": round(load0, 2),
           "load_average_1min_after": round(os.getloadavg()[0], 2),
           "date": time.strftime("%Y-%m-%d", time.gmtime())}
    if a.compare:
        out["compare"] = {"against": Path(a.compare).name, **compare(Path(a.out), Path(a.compare))}
    atomic_write_text(Path(a.result), json.dumps(out, indent=1) + "\n")
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
