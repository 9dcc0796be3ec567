"""Issue 20's goal: the loiter goal figures (results/loiter_goals.json, 50-Hz logs with their
controls) against those of the same flights thinned to 10 Hz with the controls dropped
(results/loiter_goals_10hz.json, benchmarks/loiter_10hz.sh): per goal and component, the
10-Hz figure, the 50-Hz one, their ratio and whether it lies within 10 % (|ratio - 1| <= 0.1).

    python benchmarks/compare_loiter_goals.py --base results/loiter_goals.json \\
        --other results/loiter_goals_10hz.json --out results/loiter_10hz_comparison.json

Every loiter goal is scored on classical methods only (triangle, EKFs, orbit fit), none of
which needs the controls. Compared per goal: the goal's own figure (its best method, picked on
the tuning flights of each run: ``best_same`` says whether both runs picked the same one), and
for every method each run scored, that method's figure (``methods``). ``beats_ekf2``'s figures
are differences of RMSEs (negative: the best method wins) and compare the same way.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from wind_factory.cliargs import Parser, command  # noqa: E402
from wind_factory.errors import InputError  # noqa: E402
from wind_factory.fileio import atomic_path  # noqa: E402

TOLERANCE = 0.10


def _row(other: float, base: float) -> dict:
    ratio = other / base if base != 0 else float("nan")
    return {"10hz": other, "50hz": base, "ratio": ratio, "within_10pct": bool(abs(ratio - 1.0) <= TOLERANCE)}


def _figures(d: dict) -> dict:
    return {k: v for k, v in d.items() if k != "coverage"}


def compare(base: dict, other: dict) -> dict:
    goals = {}
    by_name = {g["name"]: g for g in base["goals"]}
    for g in other["goals"]:
        b = by_name.get(g["name"])
        if b is None:
            continue
        value = {k: _row(v, b["value"][k]) for k, v in g["value"].items() if k in b["value"]}
        methods = {}
        for m, figs in g.get("methods", {}).items():
            if m in b.get("methods", {}):
                bf = _figures(b["methods"][m])
                methods[m] = {k: _row(v, bf[k]) for k, v in _figures(figs).items() if k in bf}
        goals[g["name"]] = {
            "best_method_10hz": g["best_method"], "best_method_50hz": b["best_method"],
            "best_same": g["best_method"] == b["best_method"], "met_10hz": g["met"], "met_50hz": b["met"],
            "value": value, "within_10pct": all(r["within_10pct"] for r in value.values()),
            "methods": methods}
    return {"tolerance": TOLERANCE, "base_run": base["run"]["test"], "other_run": other["run"]["test"],
            "goals": goals, "all_within_10pct": all(g["within_10pct"] for g in goals.values())}


def table(doc: dict) -> str:
    lines = ["| goal | best (10 Hz / 50 Hz) | component | 10 Hz | 50 Hz | ratio | within 10 % |",
             "|---|---|---|---|---|---|---|"]
    for name, g in doc["goals"].items():
        for k, r in g["value"].items():
            lines.append(f"| {name} | {g['best_method_10hz']} / {g['best_method_50hz']} | {k} | "
                         f"{r['10hz']:.4f} | {r['50hz']:.4f} | {r['ratio']:.3f} | "
                         f"{'yes' if r['within_10pct'] else 'NO'} |")
    return "\n".join(lines)


def _load(path: str, opt: str) -> dict:
    if not Path(path).is_file():
        raise InputError(f"{opt} {path}: no such file")
    return json.loads(Path(path).read_text())


def build_parser() -> Parser:
    p = Parser(prog="compare_loiter_goals",
               description="Loiter goal figures of two runs, their ratio and the 10 % check.")
    p.add_argument("--base", required=True, help="loiter_goals JSON of the reference run (50 Hz)")
    p.add_argument("--other", required=True, help="loiter_goals JSON of the thinned run (10 Hz)")
    p.add_argument("--out", default=None, help="JSON to write")
    return p


@command("compare_loiter_goals")
def main(argv: list[str] | None = None) -> int:
    a = build_parser().parse_args(argv)
    doc = compare(_load(a.base, "--base"), _load(a.other, "--other"))
    doc = {"base": a.base, "other": a.other, **doc}
    print(table(doc))
    if a.out:
        Path(a.out).parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(Path(a.out)) as tmp:
            Path(tmp).write_text(json.dumps(doc, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
