"""What a build tells its user: the final `BuildReport` (counts, speed, converged fraction
per horizontal-wind bin). The live progress bar is `wind_factory.runner.progress`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

DEFAULT_WIND_BIN_MPS = 2.0


@dataclass(frozen=True)
class WindBin:
    lo_mps: float
    hi_mps: float
    n: int
    n_converged: int

    @property
    def converged_fraction(self) -> float:
        return self.n_converged / self.n if self.n else math.nan


def wind_bins(wind_h_mps: np.ndarray, converged: np.ndarray,
              width_mps: float = DEFAULT_WIND_BIN_MPS, top_mps: float | None = None) -> list[WindBin]:
    """Converged fraction per horizontal-wind-speed bin [k*width, (k+1)*width), bins up to
    the larger of the fastest wind and `top_mps` (the sampling's maximum)."""
    if not (math.isfinite(width_mps) and width_mps > 0):
        raise ValueError(f"wind bin width: must be > 0 m/s, got {width_mps!r}")
    if wind_h_mps.size == 0:
        return []
    top = max(float(wind_h_mps.max()), top_mps or 0.0)
    nbins = max(1, math.ceil(top / width_mps - 1e-9))
    k = np.clip(np.floor(wind_h_mps / width_mps).astype(np.int64), 0, nbins - 1)
    n = np.bincount(k, minlength=nbins)
    nc = np.bincount(k, weights=converged.astype(np.int64), minlength=nbins).astype(np.int64)
    return [WindBin(i * width_mps, (i + 1) * width_mps, int(n[i]), int(nc[i])) for i in range(nbins)]


@dataclass
class BuildReport:
    out: Path
    samples: int
    converged: int
    solved_this_run: int
    reused_chunks: int
    wall_s: float
    solve_wall_s: float
    workers: int
    worker_restarts: int
    metadata: dict[str, Any] = field(default_factory=dict)
    wind_h_mps: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    converged_mask: np.ndarray = field(default_factory=lambda: np.zeros(0, bool), repr=False)
    wind_h_max_mps: float | None = None
    runner: str = "multiprocessing"
    where: str = ""  # the runner's own words ('2 worker process(es)', '4 Dask worker(s) at ...')

    @property
    def converged_fraction(self) -> float:
        return self.converged / self.samples if self.samples else math.nan

    @property
    def trims_per_s(self) -> float:
        return self.solved_this_run / self.solve_wall_s if self.solve_wall_s > 0 else math.nan

    def wind_bins(self, width_mps: float = DEFAULT_WIND_BIN_MPS) -> list[WindBin]:
        return wind_bins(self.wind_h_mps, self.converged_mask, width_mps, self.wind_h_max_mps)

    def summary(self, wind_bin_mps: float = DEFAULT_WIND_BIN_MPS) -> str:
        lines = [
            f"wrote {self.out}",
            f"trims: {self.samples} ({self.solved_this_run} solved this run"
            + (f", {self.reused_chunks} chunk(s) reused from an earlier run" if self.reused_chunks else "")
            + f"), {self.trims_per_s:.1f} trims/s on {self.where or f'{self.workers} worker(s)'}, "
              f"wall {self.wall_s:.1f} s, ETA 0 s",
            f"converged: {self.converged}/{self.samples} = {100 * self.converged_fraction:.2f} %"
            + (f"  (worker restarts: {self.worker_restarts})" if self.worker_restarts else ""),
            "converged fraction by horizontal wind speed:",
        ]
        for b in self.wind_bins(wind_bin_mps):
            frac = f"{100 * b.converged_fraction:6.2f} %" if b.n else "     - "
            lines.append(f"  [{b.lo_mps:5.1f}, {b.hi_mps:5.1f}) m/s  n={b.n:6d}  converged {frac}")
        return "\n".join(lines)
