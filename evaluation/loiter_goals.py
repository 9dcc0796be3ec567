"""Issue 19's goals on loiter flights, for the classical methods: from ``segments.parquet`` of
``estimate_wind.py`` on tuning flights and on test flights (other flights altogether), the
goal table and ``results/loiter_goals.json``.

    python -m evaluation.loiter_goals --tune T/segments.parquet --test S/segments.parquet \\
        [--commands runs/loiter_goals/commands.txt] [--out results/loiter_goals.json] [--strict]

Only ``orbit`` pieces count (whole orbits of 360 deg of heading). Per goal:

- ``orbit_horizontal``: per orbit, RMSE of north and east (each) against the orbit's mean total
  wind (``true_wind_*``), <= 0.3 m/s;
- ``orbit_vertical``: the same for down, <= 0.3 m/s. A method whose down column is NaN (the
  orbit fit) or 0 everywhere (the 2-D EKFs assume no vertical wind) does not estimate it and
  is not a candidate;
- ``flight_horizontal``: per flight, the mean of the method's estimates over the flight's
  orbits against the steady wind (``true_wind_steady_*``), RMSE over flights of north and east
  (each), <= 0.3 m/s;
- ``airspeed_scale``: per flight, the mean of ``airspeed_scale_<method>`` over its orbits over
  the mean of ``true_airspeed_scale`` minus 1, RMS over flights, <= 0.02;
- ``beats_ekf2``: the best method of ``orbit_horizontal`` against ``ekf_px4`` (the PX4
  EKF2-style filter at its defaults), per orbit, north and east: the 95 % percentile interval
  of RMSE(best) - RMSE(ekf_px4) of a paired bootstrap over test flights
  (``benchmarks/segment_bootstrap.py``'s ``rmse_by_draw``) lies below 0 for both.

The best method of each goal is picked on the **tuning** flights (the lowest worst-component
figure) and scored on the **test** flights, so nothing is chosen on the flights it is scored
on; every method's test figures are in the JSON too. A method counts only if it estimates
every orbit (a method that declines some orbits is listed with its coverage, not picked).
``--strict``: exit 1 when a goal is missed.
"""
from __future__ import annotations

import importlib.util
import json
import re
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import polars as pl

from wind_factory.cliargs import Parser, command, positive_int
from wind_factory.errors import InputError
from wind_factory.fileio import atomic_path

BASELINE = "ekf_px4"
LIMIT_WIND_MPS = 0.3
LIMIT_SCALE = 0.02
HORIZONTAL, VERTICAL = ("n", "e"), ("d",)
#: per component: (errors, the flight of each)
Errors = dict[str, tuple[np.ndarray, np.ndarray]]
_BOOTSTRAP = Path(__file__).resolve().parents[1] / "benchmarks" / "segment_bootstrap.py"


def _rmse_by_draw():
    """``rmse_by_draw`` of benchmarks/segment_bootstrap.py (one definition of the bootstrap)."""
    spec = importlib.util.spec_from_file_location("segment_bootstrap", _BOOTSTRAP)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.rmse_by_draw


@dataclass
class Goal:
    name: str
    statement: str
    limit: float
    best_method: str | None
    value: dict[str, float]          # the best method's test figures per component
    met: bool
    methods: dict[str, dict[str, float]] = field(default_factory=dict)   # every candidate, test
    tuning: dict[str, dict[str, float]] = field(default_factory=dict)    # every candidate, tuning
    note: str = ""
    # the best method's figure per component: 95 % percentile interval of a bootstrap over the
    # test flights (how sure a verdict near its limit is; the verdict is on the figure itself)
    interval: dict[str, list[float]] = field(default_factory=dict)


def methods_of(seg: pl.DataFrame) -> list[str]:
    return sorted(c[len("wind_n_mps_"):] for c in seg.columns if c.startswith("wind_n_mps_"))


def orbits(seg: pl.DataFrame, what: str) -> pl.DataFrame:
    need = {"flight_id", "kind", "true_airspeed_scale"} | {f"true_wind{s}_{c}_mps" for s in ("", "_steady")
                                                          for c in "ned"}
    missing = sorted(need - set(seg.columns))
    if missing:
        raise InputError(f"{what}: segments table lacks column(s) {', '.join(missing)}")
    seg = seg.filter(pl.col("kind") == "orbit")
    if seg.height == 0:
        raise InputError(f"{what}: no orbit pieces")
    return seg.sort(["flight_id", "t_start_s"] if "t_start_s" in seg.columns else ["flight_id"])


def estimates(seg: pl.DataFrame, m: str, c: str) -> np.ndarray | None:
    """Method m's component c per orbit, or None where it does not estimate it (NaN or 0 on
    every orbit)."""
    col = f"wind_{c}_mps_{m}"
    if col not in seg.columns:
        return None
    x = seg[col].to_numpy().astype(float)
    if not np.isfinite(x).any() or np.all(x[np.isfinite(x)] == 0.0):
        return None
    return x


def per_orbit(seg: pl.DataFrame, m: str, comps: tuple[str, ...]) -> dict[str, float] | None:
    """RMSE per component against the orbit's mean total wind, and the coverage."""
    out = {}
    cover = 1.0
    for c in comps:
        x = estimates(seg, m, c)
        if x is None:
            return None
        ok = np.isfinite(x)
        cover = min(cover, float(ok.mean()))
        out[c] = float(np.sqrt(np.mean((x[ok] - seg[f"true_wind_{c}_mps"].to_numpy()[ok]) ** 2)))
    out["coverage"] = cover
    return out


def flight_means(seg: pl.DataFrame, cols: list[str]) -> pl.DataFrame:
    return seg.group_by("flight_id").agg([pl.col(c).mean() for c in cols]).sort("flight_id")


def per_flight(seg: pl.DataFrame, m: str) -> dict[str, float] | None:
    """Per flight, the mean estimate over its orbits against the steady wind: RMSE over flights."""
    if any(estimates(seg, m, c) is None for c in HORIZONTAL):
        return None
    cols = [f"wind_{c}_mps_{m}" for c in HORIZONTAL] + [f"true_wind_steady_{c}_mps" for c in HORIZONTAL]
    cover = float(np.mean([np.isfinite(seg[c].to_numpy()).mean() for c in cols[:2]]))
    fm = flight_means(seg.with_columns(pl.col(cols[:2]).fill_nan(None)), cols)
    out = {c: float(np.sqrt(np.mean((fm[f"wind_{c}_mps_{m}"].to_numpy()
                                     - fm[f"true_wind_steady_{c}_mps"].to_numpy()) ** 2)))
           for c in HORIZONTAL}
    out["coverage"] = cover
    return out


def orbit_errors(seg: pl.DataFrame, m: str, comps: tuple[str, ...]) -> Errors:
    """Per component (errors per orbit, their flights): `per_orbit`'s figure is their RMS."""
    out = {}
    for c in comps:
        e = seg[f"wind_{c}_mps_{m}"].to_numpy() - seg[f"true_wind_{c}_mps"].to_numpy()
        ok = np.isfinite(e)
        out[c] = (e[ok], seg["flight_id"].to_numpy()[ok])
    return out


def flight_errors(seg: pl.DataFrame, m: str) -> Errors:
    """Per component (errors per flight, the flights): `per_flight`'s figure is their RMS."""
    cols = [f"wind_{c}_mps_{m}" for c in HORIZONTAL] + [f"true_wind_steady_{c}_mps" for c in HORIZONTAL]
    fm = flight_means(seg.with_columns(pl.col(cols[:2]).fill_nan(None)), cols)
    return {c: (fm[f"wind_{c}_mps_{m}"].to_numpy() - fm[f"true_wind_steady_{c}_mps"].to_numpy(),
                fm["flight_id"].to_numpy()) for c in HORIZONTAL}


def scale_errors(seg: pl.DataFrame, m: str) -> Errors:
    col = f"airspeed_scale_{m}"
    fm = flight_means(seg.with_columns(pl.col(col).fill_nan(None)), [col, "true_airspeed_scale"])
    return {"rms_fraction": (fm[col].to_numpy() / fm["true_airspeed_scale"].to_numpy() - 1.0,
                             fm["flight_id"].to_numpy())}


def intervals(errs: Errors, reps: int, seed: int) -> dict[str, list[float]]:
    """95 % percentile interval of each component's RMS over a bootstrap of flights."""
    rmse_by_draw = _rmse_by_draw()
    out = {}
    for c, (e, flight) in errs.items():
        n_f = len(np.unique(flight))
        draws = np.random.default_rng(seed).integers(0, n_f, size=(reps, n_f))
        out[c] = [float(x) for x in np.percentile(rmse_by_draw(e, flight, draws), [2.5, 97.5])]
    return out


def scale_methods(seg: pl.DataFrame) -> list[str]:
    return sorted(c[len("airspeed_scale_"):] for c in seg.columns
                  if c.startswith("airspeed_scale_") and np.isfinite(seg[c].to_numpy()).any())


def per_flight_scale(seg: pl.DataFrame, m: str) -> dict[str, float]:
    """RMS over flights of (mean scale estimate over the flight's orbits) / (true scale) - 1."""
    col = f"airspeed_scale_{m}"
    cover = float(np.isfinite(seg[col].to_numpy()).mean())
    fm = flight_means(seg.with_columns(pl.col(col).fill_nan(None)), [col, "true_airspeed_scale"])
    rel = fm[col].to_numpy() / fm["true_airspeed_scale"].to_numpy() - 1.0
    return {"rms_fraction": float(np.sqrt(np.mean(rel ** 2))), "coverage": cover}


def _worst(fig: dict[str, float]) -> float:
    return max(v for k, v in fig.items() if k != "coverage")


def pick(tune: dict[str, dict | None], test: dict[str, dict | None]) -> tuple[str | None, str]:
    """The tuning flights' best candidate (full coverage on tuning and test), and a note."""
    ok = [m for m, f in tune.items() if f is not None and f["coverage"] == 1.0
          and test.get(m) is not None and test[m]["coverage"] == 1.0]
    partial = sorted(m for m, f in test.items() if f is not None and m not in ok)
    note = f"not candidates (do not estimate every orbit): {', '.join(partial)}" if partial else ""
    if not ok:
        return None, note or "no method estimates this"
    return min(ok, key=lambda m: _worst(tune[m])), note


def wind_goal(name, statement, tune_seg, test_seg, methods, fn, errs, reps: int, seed: int) -> Goal:
    tune = {m: fn(tune_seg, m) for m in methods}
    test = {m: fn(test_seg, m) for m in methods}
    best, note = pick(tune, test)
    value = {k: v for k, v in test[best].items() if k != "coverage"} if best else {}
    met = bool(best is not None and max(value.values()) <= LIMIT_WIND_MPS)
    skipped = sorted(m for m in methods if test[m] is None)
    if skipped:
        note = "; ".join(x for x in (note, f"do not estimate it: {', '.join(skipped)}") if x)
    return Goal(name, statement, LIMIT_WIND_MPS, best, value, met,
                {m: f for m, f in test.items() if f is not None},
                {m: f for m, f in tune.items() if f is not None}, note,
                intervals(errs(test_seg, best), reps, seed) if best else {})


def scale_goal(tune_seg, test_seg, reps: int, seed: int) -> Goal:
    ms = sorted(set(scale_methods(tune_seg)) & set(scale_methods(test_seg)))
    tune = {m: per_flight_scale(tune_seg, m) for m in ms}
    test = {m: per_flight_scale(test_seg, m) for m in ms}
    best, note = pick(tune, test)
    value = {"rms_fraction": test[best]["rms_fraction"]} if best else {}
    met = bool(best is not None and value["rms_fraction"] <= LIMIT_SCALE)
    return Goal("airspeed_scale", "per flight, airspeed scale within 2 % RMS of the truth", LIMIT_SCALE,
                best, value, met, test, tune, note,
                intervals(scale_errors(test_seg, best), reps, seed) if best else {})


def bootstrap_goal(test_seg: pl.DataFrame, best: str | None, reps: int, seed: int) -> Goal:
    statement = (f"the best per-orbit method beats {BASELINE} (PX4 EKF2-style, defaults) on north and east "
                 "per orbit, paired bootstrap 95 % interval of the RMSE difference below 0")
    if best is None or best == BASELINE or BASELINE not in methods_of(test_seg):
        return Goal("beats_ekf2", statement, 0.0, best, {}, False,
                    note="no best method other than the baseline, or no baseline")
    rmse_by_draw = _rmse_by_draw()
    flight = test_seg["flight_id"].to_numpy()
    n_f = len(np.unique(flight))
    draws = np.random.default_rng(seed).integers(0, n_f, size=(reps, n_f))
    value, met = {}, True
    for c in HORIZONTAL:
        t = test_seg[f"true_wind_{c}_mps"].to_numpy()
        d = (rmse_by_draw(test_seg[f"wind_{c}_mps_{best}"].to_numpy() - t, flight, draws)
             - rmse_by_draw(test_seg[f"wind_{c}_mps_{BASELINE}"].to_numpy() - t, flight, draws))
        lo, hi = np.percentile(d, [2.5, 97.5])
        full = (np.sqrt(np.mean((test_seg[f"wind_{c}_mps_{best}"].to_numpy() - t) ** 2))
                - np.sqrt(np.mean((test_seg[f"wind_{c}_mps_{BASELINE}"].to_numpy() - t) ** 2)))
        value.update({f"{c}_diff": float(full), f"{c}_lo": float(lo), f"{c}_hi": float(hi)})
        met = met and hi < 0.0
    return Goal("beats_ekf2", statement, 0.0, best, value, bool(met),
                note=f"{reps} bootstrap draws of {n_f} test flights, seed {seed}")


def evaluate(tune_seg: pl.DataFrame, test_seg: pl.DataFrame, *, reps: int = 4000,
             seed: int = 0) -> list[Goal]:
    tune_seg, test_seg = orbits(tune_seg, "--tune"), orbits(test_seg, "--test")
    shared = set(tune_seg["flight_id"].unique()) & set(test_seg["flight_id"].unique())
    if shared:
        raise InputError(f"tuning and test flights overlap (flight ids {sorted(shared)[:5]}): "
                         "the test flights must be other flights")
    ms = sorted(set(methods_of(tune_seg)) & set(methods_of(test_seg)))
    goals = [
        wind_goal("orbit_horizontal", "per orbit, north and east RMSE <= 0.3 m/s against the orbit's "
                  "mean total wind", tune_seg, test_seg, ms, lambda s, m: per_orbit(s, m, HORIZONTAL),
                  lambda s, m: orbit_errors(s, m, HORIZONTAL), reps, seed),
        wind_goal("orbit_vertical", "per orbit, down RMSE <= 0.3 m/s against the orbit's mean total wind",
                  tune_seg, test_seg, ms, lambda s, m: per_orbit(s, m, VERTICAL),
                  lambda s, m: orbit_errors(s, m, VERTICAL), reps, seed),
        wind_goal("flight_horizontal", "per flight (mean over its orbits), north and east RMSE <= 0.3 m/s "
                  "against the steady wind", tune_seg, test_seg, ms, per_flight, flight_errors, reps, seed),
        scale_goal(tune_seg, test_seg, reps, seed),
    ]
    goals.append(bootstrap_goal(test_seg, goals[0].best_method, reps, seed))
    return goals


def table(goals: list[Goal]) -> str:
    lines = ["| goal | best (picked on tuning) | test figure [95 % interval over flights] | limit | met |",
             "|---|---|---|---|---|"]
    for g in goals:
        fmt = "{} {:+.3f}" if g.name == "beats_ekf2" else "{} {:.3f}"
        fig = ", ".join(fmt.format(k, v) + (" [{:.3f}, {:.3f}]".format(*g.interval[k])
                                            if k in g.interval else "") for k, v in g.value.items())
        lines.append(f"| {g.name} | {g.best_method or '-'} | {fig or '-'} | {g.limit:g} | "
                     f"{'met' if g.met else 'MISSED'} |")
    return "\n".join(lines)


def run_info(tune_seg, test_seg, commands: list[str]) -> dict:
    def seeds(word):
        return [int(x) for cmd in commands for x in re.findall(rf"--{word} (\d+)", cmd)]

    def size(seg):
        o = seg.filter(pl.col("kind") == "orbit")
        ids = o["flight_id"].unique().sort().to_list()
        return {"flights": len(ids), "orbits": o.height, "flight_ids": [min(ids), max(ids)] if ids else []}
    return {"tuning": size(tune_seg), "test": size(test_seg), "flight_seeds": seeds("seed"),
            "noise_seeds": seeds("noise-seed"), "commands": commands}


def build_parser() -> Parser:
    p = Parser(prog="loiter_goals", description="Issue 19's loiter goals from estimate_wind segments tables.")
    p.add_argument("--tune", required=True, help="segments.parquet of the tuning flights")
    p.add_argument("--test", required=True, help="segments.parquet of the test flights (other flights)")
    p.add_argument("--commands", default=None, help="file of the commands that made them (one a line)")
    p.add_argument("--out", default=None, help="JSON to write (e.g. results/loiter_goals.json)")
    p.add_argument("--reps", type=positive_int, default=4000, help="bootstrap draws (default 4000)")
    p.add_argument("--seed", type=int, default=0, help="bootstrap seed (default 0)")
    p.add_argument("--strict", action="store_true", help="exit 1 when a goal is missed")
    return p


def _read(path: str, opt: str) -> pl.DataFrame:
    if not Path(path).is_file():
        raise InputError(f"{opt} {path}: no such file")
    return pl.read_parquet(path)


@command("loiter_goals")
def main(argv: list[str] | None = None) -> int:
    a = build_parser().parse_args(argv)
    tune_seg, test_seg = _read(a.tune, "--tune"), _read(a.test, "--test")
    commands = []
    if a.commands:
        if not Path(a.commands).is_file():
            raise InputError(f"--commands {a.commands}: no such file")
        commands = [x.strip() for x in Path(a.commands).read_text().splitlines() if x.strip()]
    goals = evaluate(tune_seg, test_seg, reps=a.reps, seed=a.seed)
    print(table(goals))
    if a.out:
        doc = {"run": run_info(tune_seg, test_seg, commands), "bootstrap": {"reps": a.reps, "seed": a.seed},
               "goals": [asdict(g) for g in goals], "all_met": all(g.met for g in goals)}
        Path(a.out).parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(Path(a.out)) as tmp:
            Path(tmp).write_text(json.dumps(doc, indent=1) + "\n")
    if a.strict and not all(g.met for g in goals):
        sys.stderr.write("loiter_goals: missed: " + ", ".join(g.name for g in goals if not g.met) + "\n")
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
