"""Which sensor error keeps the wind triangle's down wind above issue 19's 0.3 m/s on loiter
orbits? The orbits of ``benchmarks/loiter_goals.sh`` (its test flights and segments table), the
`field` noise as estimate_wind applies it (same seed), with one measured column at a time put
back to its truth; per variant the triangle's per-orbit down-wind RMSE against the orbit's mean
total wind. A diagnostic, not a goal.

    python benchmarks/loiter_vertical_floor.py [runs/loiter_goals] [--flights 30] [--noise-seed 2]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import polars as pl

from wind_factory.estimation import wind_triangle_frame
from wind_factory.flight.log import read_log
from wind_factory.flight.noise import apply_noise

TRUTH = {"theta": ("theta_rad", "true_theta_rad"), "v_d": ("v_d_mps", "true_v_d_mps"),
         "airspeed": ("airspeed_mps", "true_airspeed_mps"), "phi": ("phi_rad", "true_phi_rad")}
VARIANTS = (("field", ()), ("theta true", ("theta",)), ("v_d true", ("v_d",)),
            ("airspeed true", ("airspeed",)), ("phi true", ("phi",)), ("theta + v_d true", ("theta", "v_d")))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("run", nargs="?", default="runs/loiter_goals")
    p.add_argument("--flights", type=int, default=30)
    p.add_argument("--noise-seed", type=int, default=2)
    a = p.parse_args(argv)
    run = Path(a.run)
    seg = pl.read_parquet(run / "report_test" / "segments.parquet").filter(pl.col("kind") == "orbit")
    err: dict[str, list[float]] = {name: [] for name, _ in VARIANTS + (("noise-free", ()),)}
    for path in sorted((run / "test").glob("flight_*.parquet"))[:a.flights]:
        df = read_log(path, require_truth=False)
        noisy = apply_noise(df, "field", seed=a.noise_seed)
        frames = {name: noisy.with_columns([pl.col(TRUTH[k][1]).alias(TRUTH[k][0]) for k in keys])
                  for name, keys in VARIANTS}
        frames["noise-free"] = df
        down = {name: wind_triangle_frame(f)[:, 2] for name, f in frames.items()}
        t = df["time_s"].to_numpy()
        for row in seg.filter(pl.col("flight_id") == int(df["flight_id"][0])).iter_rows(named=True):
            sl = (t >= row["t_start_s"]) & (t < row["t_end_s"])
            for name, d in down.items():
                err[name].append(float(d[sl].mean()) - row["true_wind_d_mps"])
    for name, e in err.items():
        print(f"{name:18s} {len(e)} orbits: down RMSE {np.sqrt(np.mean(np.square(e))):.3f} m/s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
