"""The issue-11 goal table from `wf-evaluate-estimators` reports.

    python -m evaluation.goals reports/*/report.json [--md goals.md] [--json results.json] [--strict]

Each report is classified by what it holds: a model of the ``autopilot`` set trained
without noise, at noise scale 0 -> goal 1 (RMSE <= 0.1 m/s per component); trained with
the ``typical`` profile and evaluated under it at scale 1 -> goal 2 (CNN <= 1.25 x the
floor per component, down <= 0.3 m/s, north and east no worse than ``wind_triangle``,
down <= 1/3 of it); anything else is listed beside (the ``paper`` set, ``conservative``,
the variants) without a threshold. Every line says met or missed with the numbers.

The floor is the first-order RMSE of the model inversion on the rows' own model
(`wind_factory.estimation.floor`, the model and inputs per fidelity of
`wind_factory.estimation.inversion.model_for_rows`): a yardstick, not a bound on a network
that knows the wind's prior. ``--json`` writes `GoalTable` (every line with its numbers,
and per report the RMSE per method at scale 1 and the floor) for `results/`; ``--strict``
exits 1 when a goal is missed (0 when every goal line is met).
"""
from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path

from cnn.columns import COMPONENTS

FLOOR_FACTOR = 1.25
DOWN_MAX_MPS = 0.3
NOISE_FREE_MAX_MPS = 0.1
SUMMARY_METHODS = ("cnn", "wind_triangle", "model_inversion")


@dataclass
class GoalLine:
    report: str              # the report's folder name
    name: str                # what the report holds (inputs, frame, training noise, data)
    goal: str                # '1', '2' or 'reported' (no threshold)
    label: str
    value: str               # the numbers, as printed
    met: bool | None         # None: reported, no threshold

    def text(self) -> str:
        if self.goal == "reported":
            return f"- reported ({self.name}), {self.label}: {self.value}"
        verdict = "MET" if self.met else "MISSED"
        return f"- goal {self.goal} {verdict} ({self.name}): {self.label}: {self.value}"


@dataclass
class ReportSummary:
    report: str
    name: str
    noise: str
    n_test: int | None
    rmse_mps: dict           # method -> component -> RMSE at noise scale 1 (0 when absent)
    floor_rmse_mps: dict | None
    floor_measurements: list | None


@dataclass
class GoalTable:
    run: str | None = None       # the command and the run's size, as the goal script passes it
    lines: list[GoalLine] = field(default_factory=list)
    reports: list[ReportSummary] = field(default_factory=list)

    def missed(self) -> list[GoalLine]:
        return [g for g in self.lines if g.met is False]


def _res(report: dict, method: str, scale: float) -> dict | None:
    return next((r for r in report["results"] if r["method"] == method and r["noise_scale"] == scale), None)


def _floor_entry(report: dict, scale: float) -> dict | None:
    return next((f for f in report["floor"] if f["noise_scale"] == scale and "rmse_mps" in f), None)


def _floor(report: dict, scale: float) -> dict | None:
    f = _floor_entry(report, scale)
    return f["rmse_mps"] if f else None


def _name(path: Path, report: dict) -> str:
    d, m = report["data"], report["model"]
    return (f"{path.parent.name}: {m.get('inputs')} / {m['frame']} frame, trained "
            f"{m.get('trained_noise')}, data {','.join(d.get('backend') or ['?'])} "
            f"{','.join(d.get('lateral_mode') or ['?'])}")


def _three(values) -> str:
    return " / ".join(f"{v:.3f}" for v in values)


def goal_lines(path: Path, r: dict) -> list[GoalLine]:
    """The goal lines of one report (module docstring)."""
    name, rep = _name(path, r), path.parent.name
    lines = []
    trained = r["model"].get("trained_noise")
    ap = r["model"].get("inputs") == "autopilot"
    cnn0 = _res(r, "cnn", 0.0)
    if ap and trained == "none" and cnn0:
        ok = all(cnn0["rmse_mps"][c] <= NOISE_FREE_MAX_MPS for c in COMPONENTS)
        lines.append(GoalLine(rep, name, "1", f"noise-free RMSE <= {NOISE_FREE_MAX_MPS:g} m/s",
                              _three(cnn0["rmse_mps"][c] for c in COMPONENTS) + " m/s", ok))
    cnn1, tri1, fl1 = _res(r, "cnn", 1.0), _res(r, "wind_triangle", 1.0), _floor(r, 1.0)
    if ap and trained == r["noise"] == "typical" and cnn1 and tri1 and fl1:
        c, t = cnn1["rmse_mps"], tri1["rmse_mps"]
        ratio = [c[k] / fl1[k] for k in COMPONENTS]
        checks = [(f"CNN <= {FLOOR_FACTOR:g} x floor per component", all(x <= FLOOR_FACTOR for x in ratio),
                   " / ".join(f"{x:.2f}" for x in ratio)),
                  (f"down <= {DOWN_MAX_MPS:g} m/s", c["down"] <= DOWN_MAX_MPS, f"{c['down']:.3f}"),
                  ("north, east no worse than wind_triangle",
                   c["north"] <= t["north"] and c["east"] <= t["east"],
                   f"{c['north']:.3f} / {c['east']:.3f} vs {t['north']:.3f} / {t['east']:.3f}"),
                  ("down <= 1/3 of wind_triangle", c["down"] <= t["down"] / 3,
                   f"{c['down']:.3f} vs {t['down']:.3f}")]
        lines += [GoalLine(rep, name, "2", label, val, ok) for label, ok, val in checks]
    if not lines:
        s = 1.0 if cnn1 else 0.0
        row = _res(r, "cnn", s)
        fl = _floor(r, s)
        tri = _res(r, "wind_triangle", s)
        extra = ""
        if fl and all(fl[k] > 0 for k in COMPONENTS):
            extra += "; / floor " + " / ".join(f"{row['rmse_mps'][k] / fl[k]:.2f}" for k in COMPONENTS)
        if tri:
            extra += "; wind_triangle " + _three(tri["rmse_mps"][k] for k in COMPONENTS)
        lines.append(GoalLine(rep, name, "reported", f"noise {r['noise']} x {s:g}: CNN RMSE",
                              _three(row["rmse_mps"][k] for k in COMPONENTS) + extra, None))
    return lines


def summary(path: Path, r: dict) -> ReportSummary:
    rmse = {m: {k: x["rmse_mps"][k] for k in (*COMPONENTS, "all")} for m in SUMMARY_METHODS
            if (x := _res(r, m, 1.0) or _res(r, m, 0.0))}
    f = _floor_entry(r, 1.0)
    return ReportSummary(report=path.parent.name, name=_name(path, r), noise=r["noise"],
                         n_test=r["data"].get("n_test"), rmse_mps=rmse,
                         floor_rmse_mps=f["rmse_mps"] if f else None,
                         floor_measurements=f.get("measurements") if f else None)


def check(path: Path) -> list[str]:
    """The printed goal lines of one report."""
    return [g.text() for g in goal_lines(path, json.loads(path.read_text()))]


def goal_table(paths) -> GoalTable:
    t = GoalTable()
    for path in paths:
        r = json.loads(Path(path).read_text())
        t.lines += goal_lines(Path(path), r)
        t.reports.append(summary(Path(path), r))
    return t


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("reports", nargs="+", type=Path)
    p.add_argument("--md", type=Path, default=None, help="also write the lines here")
    p.add_argument("--json", type=Path, default=None, help="write the goal table (lines and numbers) here")
    p.add_argument("--strict", action="store_true", help="exit 1 when a goal is missed")
    p.add_argument("--run", default=None, help="the command and size of the run (recorded in --json)")
    a = p.parse_args(argv)
    missing = [str(x) for x in a.reports if not x.is_file()]
    if missing:
        print(f"evaluation.goals: error: no such report: {missing[0]}", file=sys.stderr)
        return 2
    table = goal_table(a.reports)
    table.run = a.run
    lines = [g.text() for g in table.lines]
    print("\n".join(lines))
    if a.md:
        a.md.write_text("\n".join(lines) + "\n")
    if a.json:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps(asdict(table), indent=1) + "\n")
    if a.strict and table.missed():
        print(f"evaluation.goals: {len(table.missed())} goal(s) missed", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
