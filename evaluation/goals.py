"""The issue-11 goal table from `wf-evaluate-estimators` reports.

    python -m evaluation.goals reports/*/report.json [--md goals.md]

Each report is classified by what it holds: a model of the ``autopilot`` set trained
without noise, at noise scale 0 -> goal 1 (RMSE <= 0.1 m/s per component); trained with
the ``typical`` profile and evaluated under it at scale 1 -> goal 2 (CNN <= 1.25 x the
floor per component, down <= 0.3 m/s, north and east no worse than ``wind_triangle``,
down <= 1/3 of it); anything else is listed beside (the ``paper`` set, ``conservative``,
the variants) without a threshold. Every line says met or missed with the numbers.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from cnn.columns import COMPONENTS


def _res(report: dict, method: str, scale: float) -> dict | None:
    return next((r for r in report["results"] if r["method"] == method and r["noise_scale"] == scale), None)


def _floor(report: dict, scale: float) -> dict | None:
    f = next((f for f in report["floor"] if f["noise_scale"] == scale), None)
    return f["rmse_mps"] if f else None


def _name(path: Path, report: dict) -> str:
    d = report["data"]
    return (f"{path.parent.name}: {report['model'].get('inputs')} / {report['model']['frame']} frame, trained "
            f"{report['model'].get('trained_noise')}, data {','.join(d.get('backend') or ['?'])} "
            f"{','.join(d.get('lateral_mode') or ['?'])}")


def check(path: Path) -> list[str]:
    r = json.loads(path.read_text())
    name = _name(path, r)
    lines = []
    trained = r["model"].get("trained_noise")
    ap = r["model"].get("inputs") == "autopilot"
    cnn0 = _res(r, "cnn", 0.0)
    if ap and trained == "none" and cnn0:
        ok = all(cnn0["rmse_mps"][c] <= 0.1 for c in COMPONENTS)
        lines.append(f"- goal 1 {'MET' if ok else 'MISSED'} ({name}): noise-free RMSE "
                     + " / ".join(f"{cnn0['rmse_mps'][c]:.3f}" for c in COMPONENTS) + " m/s (<= 0.1)")
    cnn1, tri1, fl1 = _res(r, "cnn", 1.0), _res(r, "wind_triangle", 1.0), _floor(r, 1.0)
    if ap and trained == r["noise"] == "typical" and cnn1 and tri1 and fl1:
        c, t = cnn1["rmse_mps"], tri1["rmse_mps"]
        ratio = [c[k] / fl1[k] for k in COMPONENTS]
        checks = [("CNN <= 1.25 x floor per component", all(x <= 1.25 for x in ratio),
                   " / ".join(f"{x:.2f}" for x in ratio)),
                  ("down <= 0.3 m/s", c["down"] <= 0.3, f"{c['down']:.3f}"),
                  ("north, east no worse than wind_triangle", c["north"] <= t["north"] and c["east"] <= t["east"],
                   f"{c['north']:.3f} / {c['east']:.3f} vs {t['north']:.3f} / {t['east']:.3f}"),
                  ("down <= 1/3 of wind_triangle", c["down"] <= t["down"] / 3, f"{c['down']:.3f} vs {t['down']:.3f}")]
        for label, ok, val in checks:
            lines.append(f"- goal 2 {'MET' if ok else 'MISSED'} ({name}): {label}: {val}")
    if not lines:
        s = 1.0 if cnn1 else 0.0
        row = _res(r, "cnn", s)
        fl = _floor(r, s)
        tri = _res(r, "wind_triangle", s)
        extra = ""
        if fl and all(fl[k] > 0 for k in COMPONENTS):
            extra += "; / floor " + " / ".join(f"{row['rmse_mps'][k] / fl[k]:.2f}" for k in COMPONENTS)
        if tri:
            extra += "; wind_triangle " + " / ".join(f"{tri['rmse_mps'][k]:.3f}" for k in COMPONENTS)
        lines.append(f"- reported ({name}), noise {r['noise']} x {s:g}: CNN RMSE "
                     + " / ".join(f"{row['rmse_mps'][k]:.3f}" for k in COMPONENTS) + extra)
    return lines


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("reports", nargs="+", type=Path)
    p.add_argument("--md", type=Path, default=None, help="also write the lines here")
    a = p.parse_args(argv)
    lines = [line for path in a.reports for line in check(path)]
    print("\n".join(lines))
    if a.md:
        a.md.write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
