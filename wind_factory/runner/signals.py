"""Signals held back while a runner's bookkeeping runs (`deferred_signals`): the pool's and
the in-process runner's. Imports nothing but the standard library's signal handling, so
the in-process runner does not load the pool's machinery (multiprocessing,
concurrent.futures)."""

from __future__ import annotations

import contextlib
import signal
import threading
from typing import Any


@contextlib.contextmanager
def deferred_signals():
    """SIGINT / SIGTERM held back while the pool's bookkeeping runs, delivered at safe points.

    The command line's handlers raise (KeyboardInterrupt) wherever the main thread is. Raised
    inside ``concurrent.futures`` or a ``multiprocessing`` queue, between a lock's acquire and
    its ``try``, such an exception leaves the lock held, and the interpreter's exit hook (which
    joins the executor's manager thread) can then wait forever. Seen in the suite on a loaded
    machine: tests/test_factory_cli.py's signal test's build process hung in a futex wait
    after the signal, no workers left, and outlived the test (not reproduced in 24 runs of
    that test alone, before or after this change: rare; this removes the hazard). Here a
    signal only records itself; ``deliver()`` (called between waits, at most 0.25 s later,
    and on leaving) runs the handler that was installed before, so the caller sees the same
    exception at a point where no lock is held."""
    if threading.current_thread() is not threading.main_thread():
        yield lambda: None
        return
    pending: list[tuple[int, Any]] = []
    sigs = (signal.SIGINT, signal.SIGTERM)
    old = {s: signal.getsignal(s) for s in sigs}

    def record(signum: int, frame: Any) -> None:
        pending.append((signum, frame))

    def deliver() -> None:
        if not pending:
            return
        signum, frame = pending.pop(0)
        handler = old[signum]
        if callable(handler):
            handler(signum, frame)  # the caller's handler: raises as it would have
        elif handler != signal.SIG_IGN:
            raise KeyboardInterrupt

    for s in sigs:
        signal.signal(s, record)
    try:
        yield deliver
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    deliver()
