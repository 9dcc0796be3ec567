"""One estimate for the whole flight: per flight and method, the mean of its pieces' winds,
with the spread of the pieces as its uncertainty, and the airspeed scale where a method
estimates one (a ``airspeed_scale_<method>`` column of the pieces); and the figure of the
wind per piece against time, the pieces coloured by kind when the pieces have a ``kind``.

The spread (sample standard deviation over the pieces) is what a user sees of a method's
repeatability on the flight; the standard error (spread / sqrt(pieces)) is its uncertainty
only as far as the pieces are independent and the wind steady over the flight (a wind that
changes during the flight widens the spread, which is then not an error of the method). For
the EKFs the pieces are means of one filter's output, so their spread is not the filter's
covariance; it is reported the same way for every method, so that they compare.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import polars as pl

from cnn.columns import COMPONENT_LETTERS
from wind_factory.fileio import atomic_path

from .flight_report import NAMES, methods_of


@dataclass
class FlightWind:
    flight_id: int
    method: str
    pieces: int
    wind_mps: dict[str, float]            # north, east, down: mean of the pieces
    spread_mps: dict[str, float]          # sample sd of the pieces (NaN with one piece)
    standard_error_mps: dict[str, float]  # spread / sqrt(pieces)
    speed_mps: float                      # horizontal
    from_deg: float                       # the direction the wind blows FROM, clockwise from north
    airspeed_scale: float | None = None
    airspeed_scale_spread: float | None = None
    true_steady_mps: dict[str, float] | None = None

    def to_dict(self) -> dict:
        return asdict(self)


def _sd(x: np.ndarray) -> float:
    return float(np.std(x, ddof=1)) if len(x) > 1 else math.nan


def flight_winds(seg: pl.DataFrame) -> list[FlightWind]:
    out = []
    for fid in sorted(seg["flight_id"].unique().to_list()):
        f = seg.filter(pl.col("flight_id") == fid)
        for m in methods_of(f):
            w = f.select([f"wind_{c}_mps_{m}" for c in COMPONENT_LETTERS]).to_numpy()
            ok = np.isfinite(w[:, 0]) & np.isfinite(w[:, 1])
            if not ok.any():
                continue
            w = w[ok]
            mean, sd = {}, {}
            for i, c in enumerate(COMPONENT_LETTERS):
                col = w[:, i][np.isfinite(w[:, i])]
                mean[NAMES[c]] = float(col.mean()) if len(col) else math.nan
                sd[NAMES[c]] = _sd(col)
            n = int(ok.sum())
            fw = FlightWind(int(fid), m, n, mean, sd, {k: v / math.sqrt(n) for k, v in sd.items()},
                            float(math.hypot(mean["north"], mean["east"])),
                            float(math.degrees(math.atan2(-mean["east"], -mean["north"])) % 360.0))
            sc = f"airspeed_scale_{m}"
            if sc in f.columns:
                s = f[sc].to_numpy().astype(float)
                s = s[np.isfinite(s)]
                if len(s):
                    fw.airspeed_scale, fw.airspeed_scale_spread = float(s.mean()), _sd(s)
            if "true_wind_steady_n_mps" in f.columns:
                fw.true_steady_mps = {NAMES[c]: float(f[f"true_wind_steady_{c}_mps"].mean())
                                      for c in COMPONENT_LETTERS}
            out.append(fw)
    return out


def _f(x: float | None, fmt: str = ".2f") -> str:
    return "-" if x is None or not math.isfinite(x) else format(x, fmt)


def markdown(winds: list[FlightWind]) -> str:
    if not winds:
        return ""
    lines = ["## The flight's wind (mean of its pieces; +- the spread of the pieces) [m/s]", "",
             "| flight | method | pieces | north | east | down | speed | from [deg] | airspeed scale |",
             "|---|---|---|---|---|---|---|---|---|"]
    for w in winds:
        cells = [f"{_f(w.wind_mps[k])} +- {_f(w.spread_mps[k])}" for k in ("north", "east", "down")]
        scale = ("-" if w.airspeed_scale is None
                 else f"{w.airspeed_scale:.3f} +- {_f(w.airspeed_scale_spread, '.3f')}")
        lines.append(f"| {w.flight_id} | {w.method} | {w.pieces} | {' | '.join(cells)} | {_f(w.speed_mps)} | "
                     f"{_f(w.from_deg, '.0f')} | {scale} |")
    truth = {w.flight_id: w.true_steady_mps for w in winds if w.true_steady_mps}
    if truth:
        lines += ["", "True steady wind (simulated flights): " + "; ".join(
            f"flight {k}: {v['north']:.2f} / {v['east']:.2f} / {v['down']:.2f}" for k, v in truth.items())]
    lines += ["", "Spread: the sample standard deviation of the pieces' estimates (standard error: spread / "
              "sqrt(pieces), in report.json); 'from': the direction the wind blows from.", ""]
    return "\n".join(lines)


def pieces_figure(path, seg: pl.DataFrame, flight_id: int) -> None:
    """Wind per piece against time (piece mid-time), one panel per component, one marker per
    method; pieces coloured by ``kind`` when the pieces have one, else by method."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    f = seg.filter(pl.col("flight_id") == flight_id).sort("t_start_s")
    t = 0.5 * (f["t_start_s"].to_numpy() + f["t_end_s"].to_numpy())
    methods = methods_of(f)
    kinds = f["kind"].cast(pl.String).to_list() if "kind" in f.columns else None
    palette = {k: f"C{i}" for i, k in enumerate(sorted(set(kinds)))} if kinds else {}
    markers = "os^vD<>px*h"
    fig, axes = plt.subplots(3, 1, figsize=(10, 7.5), sharex=True)
    for ax, c in zip(axes, COMPONENT_LETTERS, strict=True):
        if f"true_wind_steady_{c}_mps" in f.columns:
            ax.plot(t, f[f"true_wind_steady_{c}_mps"].to_numpy(), "k--", lw=1, label="true steady wind")
        for j, m in enumerate(methods):
            y = f[f"wind_{c}_mps_{m}"].to_numpy()
            colour = [palette[k] for k in kinds] if kinds else f"C{j}"
            ax.scatter(t, y, s=22, marker=markers[j % len(markers)], c=colour, label=m,
                       edgecolors="none" if kinds else None)
        ax.set_ylabel(f"wind {NAMES[c]} [m/s]")
    handles, labels = axes[0].get_legend_handles_labels()
    if kinds:
        from matplotlib.lines import Line2D
        handles += [Line2D([], [], ls="", marker="s", color=v) for v in palette.values()]
        labels += [f"kind: {k}" for k in palette]
    axes[0].legend(handles, labels, loc="best", fontsize=7, ncol=3)
    axes[0].set_title(f"flight {flight_id}: wind per piece" + (" (colour: piece kind)" if kinds else ""))
    axes[-1].set_xlabel("time [s] (piece mid-time)")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
