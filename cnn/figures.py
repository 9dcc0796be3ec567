"""PNG figures of a training run (matplotlib's object-oriented API on the Agg canvas, so
no global backend is changed). If matplotlib cannot be imported the figures are skipped
with a warning.

- ``fig4_mse.png``: training and validation MSE per epoch (the paper's Fig. 4);
- ``fig5_estimated_vs_actual.png``: estimated and actual wind per component over test
  samples (the paper's Fig. 5; its caption says "actual power", it means the wind,
  docs/paper-departures.md §11);
- ``scatter_pred_vs_true.png``: predicted against true wind per component.
"""
from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import numpy as np

from cnn.columns import COMPONENTS

__all__ = ["save_figures"]


def save_figures(out_dir: str | Path, history: list[dict[str, Any]], y_true: np.ndarray, y_pred: np.ndarray,
                 *, max_samples: int = 200, dpi: int = 110) -> list[Path]:
    """Write the three figures; returns the paths written (empty if matplotlib is missing)."""
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as exc:
        warnings.warn(f"matplotlib not importable ({exc}); figures skipped", stacklevel=2)
        return []
    out = Path(out_dir)
    written: list[Path] = []

    def save(fig: Any, name: str) -> None:
        FigureCanvasAgg(fig)
        fig.tight_layout()
        path = out / name
        fig.savefig(path, dpi=dpi)
        written.append(path)

    epochs = [h["epoch"] for h in history]
    fig = Figure(figsize=(10, 4))
    ax1, ax2 = fig.subplots(1, 2)
    ax1.plot(epochs, [h["train_mse"] for h in history], label="training")
    ax1.plot(epochs, [h["val_mse"] for h in history], label="validation")
    ax1.set(xlabel="epoch", ylabel="MSE (standardised outputs)", yscale="log",
            title="Fig. 4: MSE per epoch")
    ax1.legend()
    for c in COMPONENTS:
        ax2.plot(epochs, [h["val_mse_mps2"][c] for h in history], label=f"validation, {c}")
    ax2.set(xlabel="epoch", ylabel="MSE (m/s)$^2$", yscale="log", title="validation MSE per component")
    ax2.legend()
    save(fig, "fig4_mse.png")

    n = min(max_samples, y_true.shape[0])
    idx = np.arange(n)
    fig = Figure(figsize=(10, 7))
    axes = fig.subplots(3, 1, sharex=True)
    for i, (ax, c) in enumerate(zip(axes, COMPONENTS, strict=True)):
        ax.plot(idx, y_true[:n, i], "-", color="k", lw=1.0, label="actual")
        ax.plot(idx, y_pred[:n, i], ".", color="tab:red", ms=3, label="estimated")
        ax.set_ylabel(f"wind {c} (m/s)")
    axes[0].set_title(f"Fig. 5: estimated vs actual wind, first {n} test samples (by sample_id)")
    axes[0].legend(loc="upper right")
    axes[-1].set_xlabel("test sample")
    save(fig, "fig5_estimated_vs_actual.png")

    fig = Figure(figsize=(12, 4))
    axes = fig.subplots(1, 3)
    for i, (ax, c) in enumerate(zip(axes, COMPONENTS, strict=True)):
        ax.plot(y_true[:, i], y_pred[:, i], ".", ms=2, alpha=0.5)
        lo = float(min(y_true[:, i].min(), y_pred[:, i].min()))
        hi = float(max(y_true[:, i].max(), y_pred[:, i].max()))
        ax.plot([lo, hi], [lo, hi], "k--", lw=0.8)
        ax.set(xlabel=f"true wind {c} (m/s)", ylabel=f"predicted wind {c} (m/s)", aspect="equal")
    save(fig, "scatter_pred_vs_true.png")
    return written
