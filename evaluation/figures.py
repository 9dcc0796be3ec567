"""Figures of an estimator report (matplotlib's object-oriented API on the Agg canvas):

- ``rmse_vs_noise_scale.png``: RMSE per method against the noise scale, one panel per
  component, the floor dashed;
- ``error_vs_heading.png``: RMSE per method in 30-degree bins of the true heading, at
  noise scale 1 (or the largest scale below it), one panel per component.
"""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from cnn.columns import COMPONENTS

__all__ = ["save_figures"]


def save_figures(out: Path, report, arrays: dict, *, dpi: int = 110) -> list[Path]:
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as exc:
        warnings.warn(f"matplotlib not importable ({exc}); figures skipped", stacklevel=2)
        return []
    written = []

    def save(fig, name: str) -> None:
        FigureCanvasAgg(fig)
        fig.tight_layout()
        fig.savefig(out / name, dpi=dpi)
        written.append(out / name)

    scales = sorted({r.noise_scale for r in report.results})
    methods = list(dict.fromkeys(r.method for r in report.results))
    fig = Figure(figsize=(13, 4))
    axes = fig.subplots(1, 3)
    for ax, c in zip(axes, COMPONENTS, strict=True):
        for m in methods:
            pts = [(r.noise_scale, r.rmse_mps[c]) for r in report.results if r.method == m]
            ax.plot(*zip(*pts, strict=True), "o-", label=m, ms=3)
        fl = [(f.noise_scale, f.rmse_mps[c]) for f in report.floor if f.rmse_mps]
        if fl:
            ax.plot(*zip(*fl, strict=True), "k--", label="floor")
        ax.set(xlabel=f"noise scale ({report.noise})", ylabel=f"RMSE {c} (m/s)",
               title=f"wind {c}")
        ax.set_yscale("symlog", linthresh=0.05)
    axes[0].legend(fontsize=7)
    save(fig, "rmse_vs_noise_scale.png")

    heading = arrays.get("heading")
    if heading is not None and scales:
        s = max([x for x in scales if x <= 1.0] or scales)
        errs = arrays["errors"][s]
        h = np.mod(np.degrees(heading), 360.0)
        edges = np.arange(0.0, 361.0, 30.0)
        mid = 0.5 * (edges[1:] + edges[:-1])
        fig = Figure(figsize=(13, 4))
        axes = fig.subplots(1, 3)
        for i, (ax, c) in enumerate(zip(axes, COMPONENTS, strict=True)):
            for m, e in errs.items():
                vals = [np.sqrt(np.mean(e[(h >= lo) & (h < hi), i] ** 2))
                        if np.any((h >= lo) & (h < hi)) else np.nan
                        for lo, hi in zip(edges[:-1], edges[1:], strict=False)]
                ax.plot(mid, vals, "o-", ms=3, label=m)
            ax.set(xlabel="true heading (deg)", ylabel=f"RMSE {c} (m/s)",
                   title=f"wind {c}, noise scale {s:g}", xticks=np.arange(0, 361, 60))
            ax.set_yscale("symlog", linthresh=0.05)
        axes[0].legend(fontsize=7)
        save(fig, "error_vs_heading.png")
    return written
