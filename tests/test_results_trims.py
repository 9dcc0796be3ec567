"""README's trim and robustness figures are the committed results' (results/*.json, written
by benchmarks/estimation_goals.sh and benchmarks/robustness_goals.sh): README's table rows
and goal lines are parsed and every number compared with the JSON at the printed precision
(half a unit of the last printed digit), and every result is printed. A perturbed figure is
shown to fail. And every repository path README prints exists."""

from __future__ import annotations

import json
import re
from decimal import Decimal
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
README = REPO / "README.md"
ESTIMATION = REPO / "results" / "estimation_goals.json"
ROBUSTNESS = REPO / "results" / "robustness.json"
COMPONENTS = ("north", "east", "down")
TEST_TITLES = {"in-domain": "in_domain", "JSBSim full": "jsbsim_full", "held-out randomised": "held_out",
               "neighbour": "neighbour", "out of support": "out_of_support"}


def matches(printed: str, value: float) -> bool:
    """``printed`` is ``value`` at its printed precision."""
    d = Decimal(printed.strip().strip("*"))
    half = Decimal(1).scaleb(d.as_tuple().exponent) / 2
    return abs(Decimal(repr(float(value))) - d) <= half * Decimal("1.000001")


def tables(text: str) -> list[tuple[list[str], list[list[str]]]]:
    """Every markdown table: (header cells, body rows' cells)."""
    out, block = [], []
    for line in [*text.splitlines(), ""]:
        if line.startswith("|"):
            block.append([c.strip() for c in line.strip().strip("|").split("|")])
        elif block:
            if len(block) >= 2 and set("".join(block[1])) <= set("-: "):
                out.append((block[0], block[2:]))
            block = []
    return out


def _num(cells: list[str], values: list[float], where: str, problems: list[str]) -> None:
    for c, v in zip(cells, values, strict=True):
        if not matches(c, v):
            problems.append(f"{where}: README {c} vs result {v!r}")


def check_estimation(text: str, res: dict) -> list[str]:
    problems: list[str] = []
    want = {(r["report"], m) for r in res["reports"] for m in ("cnn", "model_inversion", "wind_triangle")
            if m in r["rmse_mps"]} | {(r["report"], "floor") for r in res["reports"] if r["floor_rmse_mps"]}
    seen = set()
    by_name = {r["report"]: r for r in res["reports"]}
    for head, rows in tables(text):
        if head != ["report", "method", *COMPONENTS]:
            continue
        for row in rows:
            r = by_name.get(row[0])
            if r is None:
                problems.append(f"estimation row {row[:2]}: no such report in the result")
                continue
            vals = r["floor_rmse_mps"] if row[1] == "floor" else r["rmse_mps"].get(row[1])
            if vals is None:
                problems.append(f"estimation row {row[:2]}: no such method")
                continue
            seen.add((row[0], row[1]))
            _num(row[2:], [vals[c] for c in COMPONENTS], f"estimation {row[:2]}", problems)
    if seen != want:
        problems.append(f"estimation rows missing from README: {sorted(want - seen)}")
    printed = set(re.findall(r"^- (\S+): goal (\S+) (MET|MISSED|reported): (.*)$", text, re.MULTILINE))
    expect = {(g["report"], g["goal"], "reported" if g["met"] is None else ("MET" if g["met"] else "MISSED"),
               f"{g['label']}: {g['value']}") for g in res["lines"]}
    if printed != expect:
        problems.append(f"goal lines differ: README only {sorted(printed - expect)}, result only "
                        f"{sorted(expect - printed)}")
    return problems


def check_robustness(text: str, res: dict) -> list[str]:
    problems: list[str] = []
    score = {(s["inputs"], s["model"], s["test"]): s["rmse_mps"]["all"] for s in res["scores"]}
    counts = {"scores": 0, "goals": 0, "support": 0, "inversion": 0}
    for head, rows in tables(text):
        if head[:2] == ["inputs", "trained on"]:
            tests = [TEST_TITLES[h] for h in head[2:]]
            for row in rows:
                counts["scores"] += len(tests)
                _num(row[2:], [score[(row[0], row[1], t)] for t in tests], f"robustness {row[:2]}", problems)
        elif head == ["inputs", "goal", "value", "target", "verdict"]:
            goals = {(g["inputs"], g["goal"]): g for g in res["goals"]}
            for row in rows:
                g = goals[(row[0], row[1])]
                counts["goals"] += 1
                _num([row[2], row[3].removeprefix("<= ")], [g["value"], g["target"]], f"goal {row[:2]}",
                     problems)
                if row[4] != ("met" if g["met"] else "MISSED"):
                    problems.append(f"goal {row[:2]}: README says {row[4]}, the result met={g['met']}")
        elif head[:3] == ["test set", "in support", "method"]:
            sup = {(s["test"], s["method"], s["inputs"] or "-", s["noise"]): s for s in res["support"]}
            for row in rows:
                s = sup[(row[0], row[2], row[3], row[4])]
                counts["support"] += 1
                if row[1] != ("yes" if s["in_support"] else "no") or row[5] != f"{s['scored']}/{s['n']}":
                    problems.append(f"support {row[:5]}: support flag or counts differ")
                _num(row[6:], [s["rmse_mps"][c] for c in (*COMPONENTS, "all")], f"support {row[:5]}",
                     problems)
        elif head[:2] == ["thrust law", "throttle used"]:
            inv = {i["thrust_law"]: i for i in res["inversion"]}
            for row in rows:
                i = inv[row[0]]
                counts["inversion"] += 1
                if row[2] != f"{i['converged']}/{i['n']}":
                    problems.append(f"inversion {row[0]}: counts differ")
                _num(row[3:], [i["rmse_mps"][c] for c in (*COMPONENTS, "all")], f"inversion {row[0]}",
                     problems)
    expect = {"scores": len(res["scores"]), "goals": len(res["goals"]), "support": len(res["support"]),
              "inversion": len(res["inversion"])}
    if counts != expect:
        problems.append(f"robustness figures printed {counts}, the result holds {expect}")
    return problems


def test_readme_trim_figures_are_the_results():
    text = README.read_text()
    assert check_estimation(text, json.loads(ESTIMATION.read_text())) == []
    assert check_robustness(text, json.loads(ROBUSTNESS.read_text())) == []


def test_a_drifted_figure_fails():
    text = README.read_text()
    est, rob = json.loads(ESTIMATION.read_text()), json.loads(ROBUSTNESS.read_text())
    row = next(line for line in text.splitlines() if re.match(r"^\| \S+ \| cnn \| ", line))
    cells = row.split("|")
    cells[3] = f" {float(cells[3]) + 0.002:.3f} "
    assert check_estimation(text.replace(row, "|".join(cells)), est) != []
    goal = next(line for line in text.splitlines() if re.match(r"^- \S+: goal \S+ (MET|MISSED)", line))
    flipped = goal.replace(" MET:", " MISSED:") if " MET:" in goal else goal.replace(" MISSED:", " MET:")
    assert check_estimation(text.replace(goal, flipped), est) != []
    rrow = next(line for line in text.splitlines() if line.startswith("| autopilot | randomised |"))
    cells = rrow.split("|")
    cells[3] = f" {float(cells[3].strip().strip('*')) * 1.1:.3f} "
    assert check_robustness(text.replace(rrow, "|".join(cells)), rob) != []
    assert matches("0.141", 0.14149) and not matches("0.141", 0.1416) and matches("2.0e-03", 0.002049)


#: the top-level entries of the repository; a code-span word starting with one of them is a
#: repository path (data/, runs/, reports/ are what the commands write: not in a clone)
TOP = {p.name for p in REPO.iterdir() if not p.name.startswith(".")} - {"data", "runs", "reports"}


def printed_paths(text: str) -> set[str]:
    words = {w.strip(".,;:()'\"") for span in re.findall(r"`([^`]+)`", text) for w in span.split()}
    return {w for w in words
            if "/" in w and w.split("/")[0] in TOP and not re.search(r"[A-Z]{3,}|\*|<|\{", w)}


def test_paths_printed_in_readme_exist():
    paths = printed_paths(README.read_text())
    assert "results/robustness.json" in paths and "benchmarks/estimation_goals.sh" in paths
    assert sorted(p for p in paths if not (REPO / p).exists()) == []
    assert printed_paths("see `results/nothing.json` and `scripts/no_such.py --x`") == {
        "results/nothing.json", "scripts/no_such.py"}
    assert not any((REPO / p).exists() for p in ("results/nothing.json", "scripts/no_such.py"))
