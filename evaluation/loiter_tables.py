"""The flight README's turns-and-orbits tables, rendered from the committed result files
(results/loiter_goals.json from benchmarks/loiter_goals.sh, results/loiter_cnn.json from
benchmarks/loiter_cnn.sh); tests/test_results_loiter.py checks the README against them.

    python -m evaluation.loiter_tables        # prints the tables the README holds
"""

from __future__ import annotations

import json
from pathlib import Path

from .flight_goals import HORIZONTAL_ONLY
from .loiter_goals import Goal, table

ROOT = Path(__file__).resolve().parents[1]
GOALS = ROOT / "results" / "loiter_goals.json"
CNN = ROOT / "results" / "loiter_cnn.json"


#: methods with no vertical estimate (their down is shown as '-', not scored as zero)
NO_DOWN = tuple(HORIZONTAL_ONLY) + ("ekf_px4_scale", "orbit_fit")


def _f(x) -> str:
    return "-" if x is None else f"{x:.3f}"


def markdown(goals: dict, cnn: dict) -> str:
    """Each table after the marker naming what it holds."""
    run = goals["run"]
    lines = ["<!-- results/loiter_goals.json goals -->",
             f"Goals on {run['test']['flights']} test flights ({run['test']['orbits']} orbits; the "
             f"best method picked on {run['tuning']['flights']} tuning flights):", "",
             table([Goal(**g) for g in goals["goals"]]), ""]
    r = cnn["rmse_per_orbit_mps"]
    lines += ["<!-- results/loiter_cnn.json rmse -->",
              f"Per-orbit RMSE against the orbit's mean total wind [m/s], {cnn['flights']} test "
              f"flights ({cnn['orbits']} orbits), the CNNs beside the classical methods on the same "
              "pieces ('-': no vertical estimate):", "",
              "| method | north | east | down |", "|---|---|---|---|"]
    for m in sorted(r, key=lambda m: (r[m]["north"] + r[m]["east"])):
        down = None if m in NO_DOWN else r[m]["down"]
        lines.append(f"| `{m}` | {_f(r[m]['north'])} | {_f(r[m]['east'])} | {_f(down)} |")
    lines += ["", "<!-- results/loiter_cnn.json bootstrap -->",
              "Paired bootstrap over flights, CNN minus the best classical method (chosen on these test "
              "flights, which can only favour the classical side) [m/s], 95 % interval:", "",
              "| CNN | north | east | down |", "|---|---|---|---|"]
    for m, comps in cnn["bootstrap"]["cnn_vs_best"].items():
        cells = [f"{c['minus_best_mps']:+.3f} [{c['interval_95_mps'][0]:+.3f}, "
                 f"{c['interval_95_mps'][1]:+.3f}] vs `{c['against']}`: {c['verdict']}"
                 for c in (comps[k] for k in ("north", "east", "down"))]
        lines.append(f"| `{m}` | " + " | ".join(cells) + " |")
    lines.append("")
    return "\n".join(lines)


def main() -> int:
    print(markdown(json.loads(GOALS.read_text()), json.loads(CNN.read_text())))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
