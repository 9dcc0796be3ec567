"""The flight goal check and its small result file: what the flight README prints.

    python -m evaluation.flight_goals runs/flight_goals --out results/flight_goals.json [--strict]
    python -m evaluation.flight_goals --json results/flight_goals.json --markdown   # the README tables

Reads, under the run folder of ``benchmarks/flight_goals.sh``: ``report_<turbulence>_<noise>/
report.json`` (``estimate_wind.py``), their ``bootstrap_<truth>.json`` (and ``_pool``)
(``benchmarks/segment_bootstrap.py --json``), ``speed.json`` (``benchmarks/bench_flight.py
--json``) and ``run.json`` (what the script ran: flights, seeds, epochs). Writes one JSON of
the figures (RMSE per method and truth to 1e-6 m/s, detection, the goals, the
bootstrap differences) and prints the goal table. ``--strict`` exits 1 when a goal is
missed (2 when the input is bad). ``--markdown`` prints the tables the flight README holds,
from the JSON (tests/test_results_flight.py checks the README against the JSON).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from cnn.columns import COMPONENTS
from wind_factory.fileio import atomic_write_text

TRUTHS = ("true_wind", "true_wind_steady")
HORIZONTAL_ONLY = ("ekf_px4", "ekf_ardupilot", "ekf2_log")
CONDITION_TITLES = {"light_typical": "light, typical", "moderate_typical": "moderate, typical",
                    "light_conservative": "light, conservative",
                    "moderate_conservative": "moderate, conservative"}


def _r(x: float) -> float:
    """Six decimals: the tables print three, and rounding twice (to 4, then 3) can differ
    from rounding once."""
    return round(float(x), 6)


def condition(report: dict) -> dict:
    """The figures of one ``report.json``."""
    rm: dict[str, dict] = {t: {} for t in TRUTHS}
    history = {}
    for s in report["scores"]:
        rm[s["truth"]][s["method"]] = {k: _r(s["rmse_mps"][k]) for k in (*COMPONENTS, "horizontal")}
        history[s["method"]] = bool(s.get("history", False))
    oracle = report.get("mean_wind_oracle_rmse_mps")
    det = report["info"].get("detection")
    return {"flights": report["info"]["flights"], "pieces": report["info"]["pieces"],
            "noise": report["info"]["noise"], "noise_seed": report["info"]["noise_seed"],
            "detection": (None if det is None
                          else {"precision": _r(det["precision"]), "recall": _r(det["recall"])}),
            "history": history, "rmse_mps": rm,
            "mean_wind_oracle_rmse_mps": None if oracle is None else {k: _r(v) for k, v in oracle.items()},
            "goals": [{"name": g["name"], "value": _r(g["value"]), "target": _r(g["target"]), "met": g["met"]}
                      for g in report["goals"]]}


def bootstrap(doc: dict) -> dict:
    return {"truth": doc["truth"], "flights": doc["flights"], "pieces": doc["pieces"], "reps": doc["reps"],
            "components": {c: {"rmse_mps": {m: _r(v) for m, v in d["rmse_mps"].items()},
                               "turbulence_gain": {m: round(v, 2) for m, v in d["turbulence_gain"].items()},
                               "differences": [{"a": x["a"], "b": x["b"],
                                                "difference_mps": _r(x["difference_mps"]),
                                                "interval_95_mps": [_r(v) for v in x["interval_95_mps"]]}
                                               for x in d["differences"]]}
                           for c, d in doc["components"].items()}}


def collect(run: Path) -> dict:
    """Every figure of a ``flight_goals.sh`` run folder."""
    order = {k: i for i, k in enumerate(CONDITION_TITLES)}
    reports = sorted(run.glob("report_*_*/report.json"),
                     key=lambda p: (order.get(p.parent.name[len("report_"):], len(order)), p.parent.name))
    if not reports:
        raise ValueError(f"{run}: no report_<turbulence>_<noise>/report.json")
    out: dict = {"run": json.loads((run / "run.json").read_text()) if (run / "run.json").is_file() else {},
                 "conditions": {}, "bootstrap": {}}
    for p in reports:
        key = p.parent.name[len("report_"):]
        out["conditions"][key] = condition(json.loads(p.read_text()))
        for b in sorted(p.parent.glob("bootstrap_*.json")):
            out["bootstrap"][f"{key}/{b.stem[len('bootstrap_'):]}"] = bootstrap(json.loads(b.read_text()))
    if (run / "speed.json").is_file():
        sp = json.loads((run / "speed.json").read_text())
        out["speed"] = {"x_real_time": round(sp["x_real_time"]),
                        "bare_x_real_time": round(sp["bare_x_real_time"]),
                        "target_x_real_time": sp["target_x_real_time"], "met": sp["met"]}
    return out


def goal_lines(res: dict) -> list[tuple[str, str, bool]]:
    """(goal, measured, met) of every goal the result holds."""
    lines = []
    if "speed" in res:
        s = res["speed"]
        lines.append((f"simulation >= {s['target_x_real_time']}x real time per core (autopilot, sensors on)",
                      f"{s['x_real_time']}x (bare JSBSim steps: {s['bare_x_real_time']}x)", s["met"]))
    for key, c in res["conditions"].items():
        d = c["detection"]
        if d is not None:
            ok = d["precision"] >= 0.95 and d["recall"] >= 0.9
            lines.append((f"{key}: detection precision >= 0.95, recall >= 0.9",
                          f"{d['precision']:.3f} / {d['recall']:.3f}", ok))
        lines += [(f"{key}: {g['name']}", f"{g['value']:.3f} (target {g['target']:.3f})", g["met"])
                  for g in c["goals"]]
    return lines


def _cell(r: dict | None, method: str) -> str:
    if r is None:
        return "-"
    down = "-" if method in HORIZONTAL_ONLY else f"{r['down']:.3f}"
    return f"{r['north']:.3f} / {r['east']:.3f} / {down}"


def markdown(res: dict, bootstrap_of: str = "light_typical") -> str:
    """The flight README's result tables, each after a marker naming what it holds: the
    goals, RMSE against each truth per condition, the bootstraps of one condition."""
    conds = [k for k in CONDITION_TITLES if k in res["conditions"]]
    lines = ["<!-- results/flight_goals.json goals -->", "| goal | measured | met |", "|---|---|---|"]
    lines += [f"| {g} | {v} | {'met' if ok else 'missed'} |" for g, v, ok in goal_lines(res)]
    lines.append("")
    first = res["conditions"][conds[0]]
    titles = (("true_wind", "against the piece's mean total wind (what the aircraft flew through)"),
              ("true_wind_steady", "against the steady wind"))
    for truth, title in titles:
        lines += [f"<!-- results/flight_goals.json rmse {truth} -->",
                  f"RMSE per 30-s piece {title} [m/s], north / east / down:", "",
                  "| method | uses | " + " | ".join(CONDITION_TITLES[k] for k in conds) + " |",
                  "|---|---|" + "---|" * len(conds)]
        methods = sorted(first["rmse_mps"][truth], key=lambda m: first["history"][m])
        for m in methods:
            uses = "flight history" if first["history"][m] else "the piece"
            cells = [_cell(res["conditions"][k]["rmse_mps"][truth].get(m), m) for k in conds]
            lines.append(f"| `{m}` | {uses} | " + " | ".join(cells) + " |")
        if truth == "true_wind_steady":
            lines.append("| mean-wind oracle (knows the piece's mean total wind; not a bound) | the truth | "
                         + " | ".join(_cell(res["conditions"][k]["mean_wind_oracle_rmse_mps"], "")
                                      for k in conds) + " |")
        lines.append("")
    for key, b in res["bootstrap"].items():
        if not key.startswith(bootstrap_of + "/"):
            continue
        lines += [f"<!-- results/flight_goals.json bootstrap {key} -->",
                  f"Paired bootstrap over flights ({key.replace('/', ', ')}; {b['flights']} flights, "
                  f"{b['pieces']} pieces, against the {b['truth']} wind): difference of RMSE [m/s] "
                  "with its 95 % interval", "",
                  "| a - b | " + " | ".join(b["components"]) + " |", "|---|" + "---|" * len(b["components"])]
        comps = list(b["components"].values())
        for i, d in enumerate(comps[0]["differences"]):
            cells = []
            for c in comps:
                x = c["differences"][i]
                cells.append(f"{x['difference_mps']:+.3f} [{x['interval_95_mps'][0]:+.3f}, "
                             f"{x['interval_95_mps'][1]:+.3f}]")
            lines.append(f"| `{d['a']}` - `{d['b']}` | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("run", nargs="?", type=Path, help="the run folder of benchmarks/flight_goals.sh")
    p.add_argument("--out", type=Path, default=None, help="write the result JSON here")
    p.add_argument("--json", type=Path, default=None, help="read a result JSON instead of a run folder")
    p.add_argument("--markdown", action="store_true", help="print the README's tables")
    p.add_argument("--strict", action="store_true", help="exit 1 when a goal is missed")
    a = p.parse_args(argv)
    try:
        if (a.run is None) == (a.json is None):
            raise ValueError("give a run folder or --json, not both")
        res = collect(a.run) if a.run is not None else json.loads(a.json.read_text())
    except (ValueError, OSError, KeyError, json.JSONDecodeError) as exc:
        sys.stderr.write(f"flight_goals: error: {' '.join(str(exc).split())}\n")
        return 2
    if a.out:
        atomic_write_text(a.out, json.dumps(res, indent=1) + "\n")
    lines = goal_lines(res)
    print("\n".join(f"- {'met' if ok else 'MISSED'}: {g}: {v}" for g, v, ok in lines))
    if a.markdown:
        print()
        print(markdown(res))
    return 1 if a.strict and not all(ok for _, _, ok in lines) else 0


if __name__ == "__main__":
    raise SystemExit(main())
