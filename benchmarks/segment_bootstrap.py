"""Is one estimator's per-piece RMSE really lower than another's? A paired bootstrap over
flights on ``segments.parquet`` of ``estimate_wind.py``.

    python benchmarks/segment_bootstrap.py reports/flight_light_typical/segments.parquet \\
        --methods trim_cnn windowed_cnn wind_triangle [--truth steady|total] [--reps 4000]

The pieces of one flight share its wind, sensor biases and turbulence, so they are not
independent: flights (all pieces of a flight together) are resampled with replacement, the
same draw for every method, and the RMSE of each method and the differences between them
recomputed per draw. Prints per component the RMSE of each method and, per pair, the
difference with its 95 % percentile interval: an interval that holds 0 is no evidence of a
difference on these flights.

Also, per method, its **turbulence gain**: the slope of (estimate - steady wind) on the
piece's mean turbulence (total - steady wind), least squares over the pieces. 1: the method
follows what the aircraft flew through (an unbiased estimate of the total wind); 0: it
ignores the turbulence (as an estimate of the steady wind should); between: it passes only
part of the turbulence's mean, which lowers its error against the steady wind without
knowing more about the total.

``--pool-flight`` adds, per method, ``<method>+flight``: the mean of its estimates over the
pieces of the flight up to and including this one (causal). It assumes what these simulated
flights have and real air does not quite: one steady wind for the whole flight (the EKFs
assume a slow random walk). Per-flight sensor biases do not average out that way.
"""
from __future__ import annotations

import argparse
import itertools
import json
from pathlib import Path

import numpy as np
import polars as pl

COMPONENTS = (("n", "north"), ("e", "east"), ("d", "down"))


def rmse_by_draw(err: np.ndarray, flight: np.ndarray, draws: np.ndarray) -> np.ndarray:
    """RMSE of `err` [P] per bootstrap draw of flights ``draws`` [R, F] (indices into the
    unique flights): [R]."""
    ids, inv = np.unique(flight, return_inverse=True)
    sq = np.bincount(inv, weights=err ** 2, minlength=len(ids))
    n = np.bincount(inv, minlength=len(ids)).astype(float)
    return np.sqrt(sq[draws].sum(1) / n[draws].sum(1))


def with_flight_means(seg: pl.DataFrame, methods: list[str]) -> pl.DataFrame:
    """`seg` (sorted by flight and time) plus ``wind_<c>_mps_<m>+flight``: the running mean of
    method m's estimates over the pieces of the flight so far."""
    n = pl.int_range(1, pl.len() + 1).over("flight_id")
    return seg.with_columns([(pl.col(f"wind_{c}_mps_{m}").cum_sum().over("flight_id") / n)
                             .alias(f"wind_{c}_mps_{m}+flight") for m in methods for c, _ in COMPONENTS])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("segments", help="segments.parquet of estimate_wind.py")
    p.add_argument("--methods", nargs="+", required=True)
    p.add_argument("--truth", choices=("steady", "total"), default="steady")
    p.add_argument("--reps", type=int, default=4000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--pool-flight", action="store_true",
                   help="also each method's causal running mean over the pieces of its flight")
    p.add_argument("--json", type=Path, default=None, help="also write the figures printed here to this file")
    a = p.parse_args(argv)
    seg = pl.read_parquet(a.segments).sort(["flight_id", "t_start_s"])
    if a.pool_flight:
        seg = with_flight_means(seg, a.methods)
        a.methods = a.methods + [f"{m}+flight" for m in a.methods]
    truth = "true_wind_steady" if a.truth == "steady" else "true_wind"
    flight = seg["flight_id"].to_numpy()
    n_flights = len(np.unique(flight))
    draws = np.random.default_rng(a.seed).integers(0, n_flights, size=(a.reps, n_flights))
    print(f"{a.segments}: {seg.height} pieces, {n_flights} flights, against the {a.truth} wind, "
          f"{a.reps} bootstrap draws of flights")
    doc = {"segments": str(a.segments), "pieces": seg.height, "flights": n_flights, "truth": a.truth,
           "reps": a.reps, "seed": a.seed, "methods": a.methods, "components": {}}
    for c, name in COMPONENTS:
        t = seg[f"{truth}_{c}_mps"].to_numpy()
        err = {m: seg[f"wind_{c}_mps_{m}"].to_numpy() - t for m in a.methods}
        full = {m: float(np.sqrt(np.mean(e ** 2))) for m, e in err.items()}
        boot = {m: rmse_by_draw(e, flight, draws) for m, e in err.items()}
        turb = seg[f"true_wind_{c}_mps"].to_numpy() - seg[f"true_wind_steady_{c}_mps"].to_numpy()
        steady = seg[f"true_wind_steady_{c}_mps"].to_numpy()
        gain = {m: float(np.dot(seg[f"wind_{c}_mps_{m}"].to_numpy() - steady, turb) / np.dot(turb, turb))
                for m in a.methods}
        print(f"  {name}: RMSE " + ", ".join(f"{m} {v:.3f}" for m, v in full.items())
              + "; turbulence gain " + ", ".join(f"{m} {g:.2f}" for m, g in gain.items()))
        doc["components"][name] = {"rmse_mps": full, "turbulence_gain": gain, "differences": []}
        for x, y in itertools.combinations(a.methods, 2):
            d = boot[x] - boot[y]
            lo, hi = np.percentile(d, [2.5, 97.5])
            print(f"    {x} - {y}: {full[x] - full[y]:+.3f} m/s, 95 % interval [{lo:+.3f}, {hi:+.3f}]")
            doc["components"][name]["differences"].append(
                {"a": x, "b": y, "difference_mps": full[x] - full[y],
                 "interval_95_mps": [float(lo), float(hi)]})
    if a.json:
        a.json.write_text(json.dumps(doc, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
