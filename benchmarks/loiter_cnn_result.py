"""The CNNs against the classical methods on loiter test flights: per-orbit RMSE and a paired
bootstrap of each CNN against the best classical method, written as one small JSON.

    python benchmarks/loiter_cnn_result.py REPORT_DIR --run RUN.json --out results/loiter_cnn.json

REPORT_DIR is an ``estimate_wind.py`` output (its ``segments.parquet`` and ``report.json``)
run with ``--model`` for both CNNs; RUN.json says how the run was made (sizes, seeds,
commands: `benchmarks/loiter_cnn.sh` writes it). Per orbit piece (``kind == 'orbit'``) and
method, the RMSE of N, E, D against the orbit's mean total wind (``true_wind_*``). The best
classical method is the one with the lowest mean of its N and E RMSE among `CLASSICAL`
(picked on these test flights: a choice that can only favour the classical side); each CNN
is then compared with it by `segment_bootstrap` (flights resampled, same draws for every
method) on N and E; on D with the classical method of lowest D RMSE (the orbit fit has no D).
Verdict per CNN and component: 'wins' when the 95 % interval of (CNN - best) lies
below 0, 'loses' when above, else 'no evidence of a difference'.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import polars as pl

sys.path.insert(0, str(Path(__file__).resolve().parent))
import segment_bootstrap  # noqa: E402  (a sibling benchmark script)

CLASSICAL = ("orbit_fit", "wind_triangle", "ekf_px4", "ekf_ardupilot", "ekf_px4_3d", "ekf_px4_scale")
CNNS = ("trim_cnn", "windowed_cnn")
COMPONENTS = (("n", "north"), ("e", "east"), ("d", "down"))


def orbit_rmse(seg: pl.DataFrame, methods) -> dict[str, dict[str, float | None]]:
    """RMSE per method and component over the orbit pieces, against the total wind (None
    where the method gives no estimate of that component, e.g. the orbit fit's down)."""
    out = {}
    for m in methods:
        row = {}
        for c, name in COMPONENTS:
            e = seg[f"wind_{c}_mps_{m}"].to_numpy() - seg[f"true_wind_{c}_mps"].to_numpy()
            row[name] = float(np.sqrt(np.mean(e ** 2))) if np.isfinite(e).all() else None
        out[m] = row
    return out


def best_horizontal(rmse: dict, classical) -> str:
    """The classical method with the lowest mean of its N and E RMSE."""
    return min(classical, key=lambda m: (rmse[m]["north"] + rmse[m]["east"]) / 2)


def verdict(lo: float, hi: float) -> str:
    return "wins" if hi < 0 else "loses" if lo > 0 else "no evidence of a difference"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("report", type=Path)
    p.add_argument("--run", type=Path, required=True)
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--reps", type=int, default=4000)
    a = p.parse_args(argv)
    seg = pl.read_parquet(a.report / "segments.parquet").filter(pl.col("kind") == "orbit")
    present = [m for m in CLASSICAL + CNNS if f"wind_n_mps_{m}" in seg.columns]
    cnns = [m for m in CNNS if m in present]
    classical = [m for m in CLASSICAL if m in present]
    rmse = orbit_rmse(seg, present)
    best = best_horizontal(rmse, classical)
    best_down = min((m for m in classical if rmse[m]["down"] is not None), key=lambda m: rmse[m]["down"])
    orbits = a.report / "orbits.parquet"
    seg.write_parquet(orbits)
    boot_json = a.report / "bootstrap_cnn_vs_best.json"
    refs = list(dict.fromkeys((best, best_down)))
    segment_bootstrap.main([str(orbits), "--methods", *cnns, *refs, "--truth", "total", "--reps", str(a.reps),
                            "--json", str(boot_json)])
    boot = json.loads(boot_json.read_text())
    comparisons = {}
    for m in cnns:
        comparisons[m] = {}
        for name, ref in (("north", best), ("east", best), ("down", best_down)):
            d = next(x for x in boot["components"][name]["differences"] if x["a"] == m and x["b"] == ref)
            lo, hi = d["interval_95_mps"]
            comparisons[m][name] = {"against": ref, "minus_best_mps": d["difference_mps"],
                                    "interval_95_mps": [lo, hi], "verdict": verdict(lo, hi)}
    doc = {"run": json.loads(a.run.read_text()), "orbits": seg.height,
           "flights": int(seg["flight_id"].n_unique()), "truth": "the orbit's mean total wind (true_wind_*)",
           "rmse_per_orbit_mps": rmse, "best_classical": best, "best_classical_down": best_down,
           "best_classical_rule": "lowest mean of N and E per-orbit RMSE among " + ", ".join(classical)
                                  + " (chosen on these test flights); down: lowest D RMSE",
           "bootstrap": {"reps": boot["reps"], "seed": boot["seed"], "resampled": "flights",
                         "cnn_vs_best": comparisons}}
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(doc, indent=1) + "\n")
    print(f"best classical: {best}; " + "; ".join(
        f"{m} {n}: {c['minus_best_mps']:+.3f} m/s {c['interval_95_mps']} {c['verdict']}"
        for m, comp in comparisons.items() for n, c in comp.items()) + f" -> {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
