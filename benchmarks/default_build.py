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

#: below this magnitude a value is compared absolutely: near-zero angles (an alpha of 4e-6
#: rad) move by ~1e-13 rad when the root-finder's path changes, which is 1e-8 of themselves
SMALL = 1e-3


def compare(new: Path, old: Path) -> dict:
    """Equal rows and values in every column of the old file but solve_time_s (the old one
    read raw, so a column a newer schema adds is listed, not filled in): the count of values
    that differ at all, and, over the float columns, on the rows converged in both: the
    largest relative difference of the state and control columns where the old value is at
    least SMALL in magnitude, the largest absolute difference where it is smaller, the
    largest absolute difference of the residual columns; the rows whose converged flag or
    failure reason differ. The values of a failed trim are where its Newton stopped, so they
    are not compared."""
    import polars as pl
    a, b = ds.read_dataset(new), pl.read_parquet(old)
    cols = [c for c in b.columns if c != "solve_time_s"]
    added = [c for c in a.columns if c not in b.columns]
    if a.height != b.height or any(c not in a.columns for c in cols):
        return {"same_shape": False, "rows": [a.height, b.height]}
    both = a["converged"].to_numpy() & b["converged"].to_numpy()
    differ, rel, small, resid = 0, 0.0, 0.0, 0.0
    for c in cols:
        x, y = a[c], b[c]
        if x.dtype.is_float():
            xv, yv = x.to_numpy(), y.to_numpy()
            d = (xv != yv) & ~(np.isnan(xv) & np.isnan(yv))
            differ += int(d.sum())
            d &= both
            if not d.any():
                continue
            err, ref = np.abs(xv[d] - yv[d]), np.abs(yv[d])
            if c.startswith("residual"):
                resid = max(resid, float(np.nanmax(err)))
                continue
            big = ref >= SMALL
            if big.any():
                rel = max(rel, float(np.nanmax(err[big] / ref[big])))
            if (~big).any():
                small = max(small, float(np.nanmax(err[~big])))
        else:
            differ += int((x != y).sum())
    flags = int((a["converged"] != b["converged"]).sum())
    reasons = int((a["fail_reason"].fill_null("") != b["fail_reason"].fill_null("")).sum())
    return {"same_shape": True, "columns_compared": len(cols), "columns_added": added,
            "values_differing": differ, "rows_converged_in_both": int(both.sum()),
            "converged_rows_max_relative_difference": rel,
            f"converged_rows_max_absolute_difference_below_{SMALL:g}": small,
            "converged_rows_residuals_max_absolute_difference": resid,
            "rows_converged_flag_differs": flags, "rows_fail_reason_differs": reasons}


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
