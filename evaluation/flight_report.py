"""The report of ``estimate_wind``: scores per method from ``segments.parquet`` rows,
``report.json`` / ``report.md`` and the figure. Report sections are dataclasses.

Scores are against two truths per piece, in this order: first the mean *total* wind the
aircraft flew through (``true_wind``: what a piece's samples carry, so what an estimator
working on the piece can tell), then the *steady* wind (``true_wind_steady``, what the
issue-12 goals name). Their difference, the piece's mean turbulence, is the error
against the steady wind of the **mean-wind oracle**, the estimator that knows the piece's
mean total wind exactly (`turbulence.segment_mean_std_mps` gives its expected size). It is
one estimator's error, not a lower bound: an estimator that passes only part of the
turbulence into its estimate, leans on the prior of the steady winds or carries a flight's
history can score below it against the steady wind. No per-piece lower bound is derived here.

Each score says whether its method works on the piece alone (``history = False``: the wind
triangle, the CNNs) or carries the flight's history into it (``history = True``: the EKFs,
run over the whole flight, EKF2's logged wind, and ``<method>+flight`` running means).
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
#: the truths, in the order the tables give them
TRUTHS = ("true_wind", "true_wind_steady")
TRUTH_TITLES = {
    "true_wind": "against the piece's mean total wind (steady + turbulence: what it flew through)",
    "true_wind_steady": "against the steady wind"}
#: methods whose estimate for a piece uses the flight before it (filters run over the whole flight)
HISTORY_METHODS = ("ekf_px4", "ekf_ardupilot", "ekf_px4_3d", "ekf2_log")
HORIZONTAL_ONLY = ("ekf_px4", "ekf_ardupilot", "ekf2_log")


def carries_history(method: str) -> bool:
    """Does ``method``'s estimate for a piece use the flight before the piece?"""
    return method in HISTORY_METHODS or method.endswith("+flight")


@dataclass
class Score:
    method: str
    truth: str
    pieces: int
    rmse_mps: dict[str, float]
    mae_mps: dict[str, float]
    history: bool = False    # the method carries the flight's history (not a per-piece estimator)


@dataclass
class Goal:
    name: str
    value: float
    target: float
    met: bool
    truth: str = "true_wind_steady"

    @property
    def verdict(self) -> str:
        return "yes" if self.met else "NO"


@dataclass
class Report:
    info: dict
    methods: list[str]
    scores: list[Score]
    mean_wind_oracle_rmse_mps: dict[str, float] | None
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
    """(every method against every truth the pieces carry, in `TRUTHS` order; the
    mean-wind oracle's RMSE against the steady wind, or None)."""
    out = []
    truths = [t for t in TRUTHS if f"{t}_n_mps" in seg.columns]
    for t in truths:
        tru = seg.select([f"{t}_{c}_mps" for c in COMPONENT_LETTERS]).to_numpy()
        for m in methods_of(seg):
            est = seg.select([f"wind_{c}_mps_{m}" for c in COMPONENT_LETTERS]).to_numpy()
            err = est - tru
            ok = np.isfinite(err)
            rows = ok[:, 0] & ok[:, 1]
            if not rows.any():
                continue
            if m.split("+")[0] in HORIZONTAL_ONLY or not ok[rows, 2].any():
                err = err.copy()   # horizontal-only estimators: down scored as 'no estimate' (0 m/s)
                err[:, 2] = np.where(np.isfinite(err[:, 2]), err[:, 2], -tru[:, 2])
            rm, ma = _stats(err[rows])
            out.append(Score(m, t, int(rows.sum()), rm, ma, carries_history(m)))
    oracle = None
    if all(f"{t}_n_mps" in seg.columns for t in TRUTHS):
        d = (seg.select([f"true_wind_{c}_mps" for c in COMPONENT_LETTERS]).to_numpy()
             - seg.select([f"true_wind_steady_{c}_mps" for c in COMPONENT_LETTERS]).to_numpy())
        oracle = _stats(d)[0]
    return out, oracle


def goals(rep: Report) -> list[Goal]:
    """Issue 12's estimation goals for the windowed CNN, against the steady wind (as the
    issue states them). Every comparison is strict, with no tolerance: each can fail."""
    cnn, tri = rep.score("windowed_cnn", "true_wind_steady"), rep.score("wind_triangle", "true_wind_steady")
    if cnn is None or tri is None:
        return []
    c, t = cnn.rmse_mps, tri.rmse_mps
    return [Goal("windowed CNN <= wind triangle, north", c["north"], t["north"], c["north"] <= t["north"]),
            Goal("windowed CNN <= wind triangle, east", c["east"], t["east"], c["east"] <= t["east"]),
            Goal("windowed CNN <= 1/3 wind triangle, down", c["down"], t["down"] / 3,
                 c["down"] <= t["down"] / 3),
            Goal("windowed CNN horizontal RMSE <= 0.5 m/s", c["horizontal"], 0.5, c["horizontal"] <= 0.5),
            Goal("windowed CNN vertical RMSE <= 0.3 m/s", c["down"], 0.3, c["down"] <= 0.3)]


def markdown(rep: Report) -> str:
    i = rep.info
    lines = [f"# Wind per steady segment: {i['log']}", "",
             f"{i['flights']} flight(s), {i['pieces']} pieces of "
             f"{i['segment_s']:g} s; noise: {i['noise']} (seed {i['noise_seed']}); "
             f"models: {i['models'] or 'none'}.", ""]
    if i.get("detection"):
        d = i["detection"]
        lines += [f"Segment detection against the mission's settled straight legs: "
                  f"precision {d['precision']:.3f}, recall {d['recall']:.3f} ({d['segments']} segments, "
                  f"{d['detected_s']:.0f} s detected, {d['settled_s']:.0f} s settled).", ""]
    for truth in TRUTHS:
        sc = sorted((s for s in rep.scores if s.truth == truth), key=lambda s: s.history)
        if not sc:
            continue
        lines += [f"## RMSE {TRUTH_TITLES[truth]} [m/s]", "",
                  "| method | uses | pieces | north | east | down | horizontal |",
                  "|---|---|---|---|---|---|---|"]
        lines += [f"| {s.method} | {'flight history' if s.history else 'the piece'} | {s.pieces} | "
                  f"{s.rmse_mps['north']:.3f} | {s.rmse_mps['east']:.3f} | "
                  f"{s.rmse_mps['down']:.3f} | {s.rmse_mps['horizontal']:.3f} |" for s in sc]
        if truth == "true_wind_steady" and rep.mean_wind_oracle_rmse_mps:
            f = rep.mean_wind_oracle_rmse_mps
            lines.append(f"| *mean-wind oracle* (knows the piece's mean total wind; not a bound) | "
                         f"the piece's truth | | {f['north']:.3f} | {f['east']:.3f} | {f['down']:.3f} | "
                         f"{f['horizontal']:.3f} |")
        lines.append("")
    lines += ["'flight history': the filters run over the whole flight (the EKFs, EKF2's logged wind) "
              "and running means carry the flight before the piece into its estimate; the other methods "
              "see the piece alone.",
              "Horizontal-only estimators (the 2-D EKFs, EKF2's logged wind) are scored on down as an "
              "estimate of 0 m/s.", ""]
    if rep.goals:
        lines += ["## Goals (issue 12, windowed CNN against the steady wind)", "",
                  "| goal | value | target | met |", "|---|---|---|---|"]
        lines += [f"| {g.name} | {g.value:.3f} | {g.target:.3f} | {g.verdict} |" for g in rep.goals]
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
    for ax, c in zip(axes, COMPONENT_LETTERS, strict=True):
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
    axes[0].set_title(f"flight {fid}: estimates per {rep.info['segment_s']:g}-s piece of the detected "
                      "segments (shaded)")
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)


def write_report(out: Path, seg: pl.DataFrame, info: dict, figure_data, extra: dict | None = None,
                 extra_md: str = "") -> dict:
    """``extra``: more top-level sections of report.json; ``extra_md``: appended to report.md."""
    info = {**info, "pieces": seg.height}
    sc, oracle = scores(seg)
    rep = Report(info=info, methods=methods_of(seg), scores=sc, mean_wind_oracle_rmse_mps=oracle)
    rep.goals = goals(rep)
    tri = rep.score("wind_triangle", "true_wind_steady") or rep.score("wind_triangle", "true_wind")
    rep.summary = (f"{seg.height} pieces, methods {', '.join(rep.methods)}"
                   + (f"; wind triangle RMSE N/E/D {tri.rmse_mps['north']:.2f}/{tri.rmse_mps['east']:.2f}/"
                      f"{tri.rmse_mps['down']:.2f} m/s" if tri else "") + f" -> {out}")
    doc = {**asdict(rep), **(extra or {})}
    atomic_write_text(out / "report.json", json.dumps(doc, indent=2))
    atomic_write_text(out / "report.md", markdown(rep) + extra_md)
    if figure_data is not None:
        figure(out / "wind.png", figure_data, rep)
    return doc
