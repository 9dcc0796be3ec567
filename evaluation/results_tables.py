"""README's trim and robustness tables, rendered from the committed result files.

    python -m evaluation.results_tables [--estimation results/estimation_goals.json]
                                        [--robustness results/robustness.json] [--write-readme]

prints the markdown README.md carries (`estimation_markdown`, `robustness_markdown`), or
with ``--write-readme`` puts it between README's ``<!-- results: NAME -->`` markers;
``tests/test_results_trims.py`` parses README's rows and checks every number against the
JSON at the printed precision, so a figure that drifts from its result fails the suite.
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from cnn.columns import COMPONENTS

REPO = Path(__file__).resolve().parent.parent
ESTIMATION = REPO / "results" / "estimation_goals.json"
ROBUSTNESS = REPO / "results" / "robustness.json"
#: robustness test sets in README's column order, with their column titles
ROBUSTNESS_TESTS = {"in_domain": "in-domain", "jsbsim_full": "JSBSim full", "held_out": "held-out randomised",
                    "neighbour": "neighbour", "out_of_support": "out of support"}


def fmt(x: float) -> str:
    """Three decimals, or two significant digits in e-notation below 0.01."""
    return "nan" if not math.isfinite(x) else (f"{x:.3f}" if abs(x) >= 0.01 else f"{x:.1e}")


def _cells(values) -> str:
    return " | ".join(fmt(v) for v in values)


def estimation_markdown(res: dict) -> str:
    lines = ["| report | method | north | east | down |", "|---|---|---|---|---|"]
    for r in res["reports"]:
        for m in ("cnn", "model_inversion", "wind_triangle"):
            if m in r["rmse_mps"]:
                lines.append(f"| {r['report']} | {m} | {_cells(r['rmse_mps'][m][c] for c in COMPONENTS)} |")
        if r["floor_rmse_mps"]:
            lines.append(f"| {r['report']} | floor | {_cells(r['floor_rmse_mps'][c] for c in COMPONENTS)} |")
    lines.append("")
    for g in res["lines"]:
        verdict = "reported" if g["met"] is None else ("MET" if g["met"] else "MISSED")
        lines.append(f"- {g['report']}: goal {g['goal']} {verdict}: {g['label']}: {g['value']}")
    return "\n".join(lines)


def robustness_markdown(res: dict) -> str:
    present = [t for t in ROBUSTNESS_TESTS if any(s["test"] == t for s in res["scores"])]
    lines = ["| inputs | trained on | " + " | ".join(ROBUSTNESS_TESTS[t] for t in present) + " |",
             "|---" * (2 + len(present)) + "|"]
    score = {(s["inputs"], s["model"], s["test"]): s["rmse_mps"]["all"] for s in res["scores"]}
    for inputs in dict.fromkeys(s["inputs"] for s in res["scores"]):
        for model in ("randomised", "nominal"):
            lines.append(f"| {inputs} | {model} | {_cells(score[(inputs, model, t)] for t in present)} |")
    lines += ["", "| inputs | goal | value | target | verdict |", "|---|---|---|---|---|"]
    for g in res["goals"]:
        lines.append(f"| {g['inputs']} | {g['goal']} | {fmt(g['value'])} | <= {g['target']:g} | "
                     f"{'met' if g['met'] else 'MISSED'} |")
    if res.get("support"):
        lines += ["", "| test set | in support | method | inputs | noise | scored | north | east | down "
                      "| all |", "|---" * 10 + "|"]
        for s in res["support"]:
            r = s["rmse_mps"]
            lines.append(f"| {s['test']} | {'yes' if s['in_support'] else 'no'} | {s['method']} | "
                         f"{s['inputs'] or '-'} | {s['noise']} | {s['scored']}/{s['n']} | "
                         f"{_cells(r[c] for c in (*COMPONENTS, 'all'))} |")
    lines += ["", "| thrust law | throttle used | converged | north | east | down | all |", "|---" * 7 + "|"]
    for i in res["inversion"]:
        r = i["rmse_mps"]
        lines.append(f"| {i['thrust_law']} | {'yes' if i['uses_throttle'] else 'no'} | "
                     f"{i['converged']}/{i['n']} | {_cells(r[c] for c in (*COMPONENTS, 'all'))} |")
    return "\n".join(lines)


def fill(text: str, name: str, body: str) -> str:
    """``text`` with ``body`` between its ``<!-- results: name -->`` markers."""
    begin, end = f"<!-- results: {name} -->", f"<!-- /results: {name} -->"
    a, b = text.index(begin) + len(begin), text.index(end)
    return text[:a] + "\n" + body + "\n" + text[b:]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--estimation", type=Path, default=ESTIMATION)
    ap.add_argument("--robustness", type=Path, default=ROBUSTNESS)
    ap.add_argument("--write-readme", action="store_true", help="fill README.md's result markers")
    a = ap.parse_args(argv)
    renders = (("estimation", a.estimation, estimation_markdown),
               ("robustness", a.robustness, robustness_markdown))
    if a.write_readme:
        readme = REPO / "README.md"
        text = readme.read_text()
        for name, path, render in renders:
            if path.is_file():
                text = fill(text, name, render(json.loads(path.read_text())))
        readme.write_text(text)
        return 0
    for _, path, render in renders:
        if path.is_file():
            print(f"<!-- {path.name} -->")
            print(render(json.loads(path.read_text())))
            print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
