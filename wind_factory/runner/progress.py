"""A progress bar over a job's tasks that runners feed (`seam.ProgressSink`)."""

from __future__ import annotations

import sys


class Progress:
    """A tqdm bar over all samples (chunks reused from an earlier run count as done);
    engines report ``set(chunk, rows done, rows converged)`` and call ``refresh()``
    (`engine.ProgressSink`). Other jobs name their own unit (flights: log samples shown
    as seconds flown, ``unit_scale`` = 1 / rate) and ``extra=None`` drops the postfix."""

    def __init__(self, total: int, initial: int, initial_conv: int, enabled: bool, *,
                 unit: str = "trim", desc: str = "trims", extra: str | None = "converged",
                 unit_scale: float = 1.0):
        self.base, self.base_conv = initial, initial_conv
        self.extra = extra
        self.chunks: dict[int, tuple[int, int]] = {}
        self.bar = None
        if enabled:
            from tqdm.auto import tqdm
            self.bar = tqdm(total=total, initial=initial, unit=unit, desc=desc,
                            unit_scale=unit_scale if unit_scale != 1.0 else False,
                            dynamic_ncols=True, file=sys.stderr, smoothing=0.1)

    def set(self, chunk: int, done: int, conv: int) -> None:
        self.chunks[chunk] = (done, conv)

    def forget(self, chunk: int) -> None:
        """A chunk whose work was lost (its worker died): it starts again from zero."""
        self.chunks.pop(chunk, None)

    def refresh(self) -> None:
        if self.bar is None:
            return
        n = self.base + sum(d for d, _ in self.chunks.values())
        c = self.base_conv + sum(c for _, c in self.chunks.values())
        self.bar.n = n
        if self.extra is not None:
            self.bar.set_postfix_str(f"{self.extra}={100 * c / n:.1f}%" if n else f"{self.extra}=-",
                                     refresh=False)
        self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.refresh()
            self.bar.close()
