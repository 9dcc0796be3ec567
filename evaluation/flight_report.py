"""The report of ``estimate_wind``: scores per method from ``segments.parquet`` rows,
``report.json`` / ``report.md`` and the figure. Report sections are dataclasses.

Scores are against two truths per piece: the mean *total* wind the aircraft flew through
(``true_wind``: what any estimator's inputs carry) and the *steady* wind (``true_wind_steady``,
what the issue's goals name). Their difference, the piece's mean turbulence, is the
**turbulence floor**: no estimator working on the piece alone can beat its RMS against the
steady wind (`turbulence.segment_mean_floor_mps` gives its expected size).
"""
from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import polars as pl

from cnn.columns import COMPONENT_LETTERS, COMPONENTS
from wind_factory.fileio import atomic_path, atomic_write_text

NAMES = dict(zip(COMPONENT_LETTERS, COMPONENTS, strict=True))   # "n" -> "north"
TRUTHS = ("true_wind_steady", "true_wind")


@dataclass
class Score:
    method: str
    truth: str
    pieces: int
    rmse_mps: dict[str, float]
    mae_mps: dict[str, float]


@dataclass
class Goal:
    name: str
    value: float
    target: float
    met: bool
    tie: bool = False      # equal within 1 mm/s: the CNN's horizontal is the wind triangle by design

    @property
    def verdict(self) -> str:
        return "tie" if self.tie else ("yes" if self.met else "NO")


@dataclass
class Report:
    info: dict
    methods: list[str]
    scores: list[Score]
    floor_rmse_mps: dict[str, float] | None
    goals: list[Goal] = field(default_factory=list)
    summary: str = ""

    def score(self, method: str, truth: str) -> Score | None:
        return next((s for s in self.scores if s.method == method and s.truth == truth), None)


def methods_of(seg: pl.DataFrame) -> list[str]:
    return [c[len("wind_n_mps_"):] for c in seg.columns if c.startswith("wind_n_mps_")]


def _stats(err: np.ndarray) -> tuple[dict, dict]:
    rm = {NAMES[c]: float(np.sqrt(np.mean(err[:, i] ** 2))) for i, c in enumerate(COMPONENT_LETTERS)}
    ma = {NAMES[c]: float(np.mean(np.abs(err[:, i]))) for i, c in enumerate(COMPONENT_LETTERS)}
    rm["horizontal"] = float(np.sqrt(np.mean(err[:, 0] ** 2 + err[:, 1] ** 2) / 2))
    ma["horizontal"] = float(np.mean(np.abs(err[:, :2])))
    return rm, ma


def scores(seg: pl.DataFrame) -> tuple[list[Score], dict | None]:
    out = []
    truths = [t for t in TRUTHS if f"{t}_n_mps" in seg.columns]
    for m in methods_of(seg):
        est = seg.select([f"wind_{c}_mps_{m}" for c in COMPONENT_LETTERS]).to_numpy()
        for t in truths:
            tru = seg.select([f"{t}_{c}_mps" for c in COMPONENT_LETTERS]).to_numpy()
            err = est - tru
            ok = np.isfinite(err)
            rows = ok[:, 0] & ok[:, 1]
            if not rows.any():
                continue
            if m in ("ekf_px4", "ekf_ardupilot", "ekf2_log") or not ok[rows, 2].any():
                err = err.copy()   # horizontal-only estimators: down scored as 'no estimate' (0 m/s)
                err[:, 2] = np.where(np.isfinite(err[:, 2]), err[:, 2], -tru[:, 2])
            rm, ma = _stats(err[rows])
            out.append(Score(m, t, int(rows.sum()), rm, ma))
    floor = None
    if all(f"{t}_n_mps" in seg.columns for t in TRUTHS):
        d = (seg.select([f"true_wind_{c}_mps" for c in COMPONENT_LETTERS]).to_numpy()
             - seg.select([f"true_wind_steady_{c}_mps" for c in COMPONENT_LETTERS]).to_numpy())
        floor = _stats(d)[0]
    return out, floor


def goals(rep: Report) -> list[Goal]:
    """Issue 12's estimation goals for the windowed CNN (against the steady wind)."""
    cnn, tri = rep.score("windowed_cnn", "true_wind_steady"), rep.score("wind_triangle", "true_wind_steady")
    if cnn is None or tri is None:
        return []
    c, t = cnn.rmse_mps, tri.rmse_mps

    def le(name, k):
        return Goal(name, c[k], t[k], c[k] <= t[k] + 1e-3, abs(c[k] - t[k]) <= 1e-3)
    return [le("windowed CNN <= wind triangle, north", "north"), le("windowed CNN <= wind triangle, east", "east"),
            Goal("windowed CNN <= 1/3 wind triangle, down", c["down"], t["down"] / 3, c["down"] <= t["down"] / 3),
            Goal("windowed CNN horizontal RMSE <= 0.5 m/s", c["horizontal"], 0.5, c["horizontal"] <= 0.5),
            Goal("windowed CNN vertical RMSE <= 0.3 m/s", c["down"], 0.3, c["down"] <= 0.3)]


def markdown(rep: Report) -> str:
    i = rep.info
    lines = [f"# Wind per steady segment: {i['log']}", "",
             f"{i['flights']} flight(s), {i['pieces']} pieces of "
             f"{i['segment_s']:g} s; noise: {i['noise']} (seed {i['noise_seed']}); models: {i['models'] or 'none'}.", ""]
    if i.get("detection"):
        d = i["detection"]
        lines += [f"Segment detection against the mission's settled straight legs: precision {d['precision']:.3f}, "
                  f"recall {d['recall']:.3f} ({d['segments']} segments, {d['detected_s']:.0f} s detected, "
                  f"{d['settled_s']:.0f} s settled).", ""]
    for truth, title in (("true_wind_steady", "against the steady wind"),
                         ("true_wind", "against the piece's mean total wind (steady + turbulence)")):
        sc = [s for s in rep.scores if s.truth == truth]
        if not sc:
            continue
        lines += [f"## RMSE {title} [m/s]", "", "| method | pieces | north | east | down | horizontal |",
                  "|---|---|---|---|---|---|"]
        lines += [f"| {s.method} | {s.pieces} | {s.rmse_mps['north']:.3f} | {s.rmse_mps['east']:.3f} | "
                  f"{s.rmse_mps['down']:.3f} | {s.rmse_mps['horizontal']:.3f} |" for s in sc]
        if truth == "true_wind_steady" and rep.floor_rmse_mps:
            f = rep.floor_rmse_mps
            lines.append(f"| *turbulence floor* (mean turbulence over a piece) | | {f['north']:.3f} | {f['east']:.3f} | "
                         f"{f['down']:.3f} | {f['horizontal']:.3f} |")
        lines.append("")
    lines += ["Horizontal-only estimators (the 2-D EKFs, EKF2's logged wind) are scored on down as an estimate "
              "of 0 m/s.", ""]
    if rep.goals:
        lines += ["## Goals (issue 12, windowed CNN against the steady wind)", "", "| goal | value | target | met |",
                  "|---|---|---|---|"]
        lines += [f"| {g.name} | {g.value:.3f} | {g.target:.3f} | {g.verdict} |" for g in rep.goals]
        if any(g.tie for g in rep.goals):
            lines += ["", "tie: equal within 1 mm/s - the windowed CNN corrects the vertical only, so its horizontal "
                      "estimate is the wind triangle's on the same samples."]
        lines.append("")
    return "\n".join(lines)


def figure(path: Path, data, rep: Report) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fid, f, segs, rows = data
    t = f["time_s"].to_numpy()
    fig, axes = plt.subplots(3, 1, figsize=(11, 8), sharex=True)
    methods = methods_of(pl.DataFrame(rows)) if rows else []
    for ax, c in zip(axes, COMPONENT_LETTERS):
        for s in segs:
            ax.axvspan(s.t_start_s, s.t_end_s, color="0.9", lw=0)
        if f"true_wind_{c}_mps" in f.columns:
            ax.plot(t, f[f"true_wind_{c}_mps"].to_numpy(), color="0.6", lw=0.5, label="true total wind")
            ax.plot(t, f[f"true_wind_steady_{c}_mps"].to_numpy(), "k--", lw=1, label="true steady wind")
        for k, m in enumerate(methods):
            xs, ys = [], []
            for r in rows:
                xs += [r["t_start_s"], r["t_end_s"], math.nan]
                v = r.get(f"wind_{c}_mps_{m}", math.nan)
                ys += [v, v, math.nan]
            ax.plot(xs, ys, lw=2, color=f"C{k}", label=m)
        ax.set_ylabel(f"wind {NAMES[c]} [m/s]")
    axes[0].legend(loc="upper right", fontsize=7, ncol=3)
    axes[0].set_title(f"flight {fid}: estimates per {rep.info['segment_s']:g}-s piece of the detected segments (shaded)")
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)


def write_report(out: Path, seg: pl.DataFrame, info: dict, figure_data) -> dict:
    info = {**info, "pieces": seg.height}
    sc, floor = scores(seg)
    rep = Report(info=info, methods=methods_of(seg), scores=sc, floor_rmse_mps=floor)
    rep.goals = goals(rep)
    tri = rep.score("wind_triangle", "true_wind_steady") or rep.score("wind_triangle", "true_wind")
    rep.summary = (f"{seg.height} pieces, methods {', '.join(rep.methods)}"
                   + (f"; wind triangle RMSE N/E/D {tri.rmse_mps['north']:.2f}/{tri.rmse_mps['east']:.2f}/"
                      f"{tri.rmse_mps['down']:.2f} m/s" if tri else "") + f" -> {out}")
    doc = asdict(rep)
    atomic_write_text(out / "report.json", json.dumps(doc, indent=2))
    atomic_write_text(out / "report.md", markdown(rep))
    if figure_data is not None:
        figure(out / "wind.png", figure_data, rep)
    return doc
