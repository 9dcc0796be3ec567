"""The multiprocessing runner: the tasks of a job (the factory's chunks, or flights) on N
local worker processes (the runner contract and the fault hook: `runner`).

A ProcessPoolExecutor ('spawn' by default). Each worker builds its state once in its
initializer (``job.worker_state()``: the solver, for scope 'worker') and reuses it. A
worker that dies (BrokenProcessPool) costs only the tasks not yet returned: the pool is
rebuilt and they are redone; a task that keeps killing workers, or a pool that keeps dying
without finishing anything, fails the build.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import queue as _queue
import signal
import sys
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

from ..errors import BuildFailed
from .seam import WORKER_THREAD_ENV, OnResult, ProgressSink, TaskJob, fault_reporter
from .signals import deferred_signals

MAX_CHUNK_ATTEMPTS = 3
MAX_BREAKS_WITHOUT_PROGRESS = 3


# --------------------------------------------------------------------------- worker side

@dataclass
class _Worker:
    """This worker process's own context: set once by `_worker_init`, read by the tasks
    it runs (each process has its own; the parent never sets it)."""
    job: TaskJob
    progress_q: Any
    scratch_dir: str
    state: Any = None


_worker: _Worker | None = None


def _set_parent_death_signal() -> None:
    """Linux: a worker gets SIGTERM when the parent dies, so no orphan keeps solving."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except Exception:
        pass


def _worker_init(job: TaskJob, progress_q: Any, scratch_dir: str) -> None:
    global _worker
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C and stops us
    _set_parent_death_signal()
    _worker = _Worker(job=job, progress_q=progress_q, scratch_dir=scratch_dir,
                      state=job.worker_state())


def _worker_run_task(task_id: int) -> tuple[int, Any]:
    w = _worker
    assert w is not None, "worker not initialised"
    q = w.progress_q
    q.put(("start", task_id, 0, 0))

    def on_batch(done: int, extra: int) -> None:
        q.put(("progress", task_id, done, extra))

    report = fault_reporter(task_id, w.job.task_size(task_id), w.scratch_dir, on_batch)
    return task_id, w.job.run_task(w.state, task_id, report)


# --------------------------------------------------------------------------- client side

@contextlib.contextmanager
def _worker_env():
    """One thread per worker for BLAS / polars (inherited by spawned workers only)."""
    saved = {k: os.environ.get(k) for k in WORKER_THREAD_ENV}
    for k in WORKER_THREAD_ENV:
        os.environ.setdefault(k, "1")
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _stop_pool(ex: ProcessPoolExecutor) -> None:
    procs = list((getattr(ex, "_processes", None) or {}).values())
    for p in procs:
        with contextlib.suppress(Exception):
            p.terminate()
    with contextlib.suppress(Exception):
        ex.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        with contextlib.suppress(Exception):
            p.join(timeout=5)
            if p.is_alive():
                p.kill()


def _drain(q: Any, progress: ProgressSink, started: set[int]) -> None:
    while True:
        try:
            kind, c, d, cv = q.get_nowait()
        except (_queue.Empty, OSError, EOFError, ValueError):
            return
        if kind == "start":
            started.add(c)
        progress.set(c, d, cv)


class PoolRunner:
    """Tasks on `workers` local processes started with `mp_context`."""

    name = "multiprocessing"

    def __init__(self, workers: int, mp_context: str = "spawn"):
        self.workers = workers
        self.mp_context = mp_context

    def open(self) -> None:
        """Nothing to connect to: a pool is started per `run`."""

    def close(self) -> None:
        """Nothing left running: `run` stops its pools."""

    def describe(self) -> str:
        return f"{self.workers} worker process(es)"

    def run(self, job: TaskJob, task_ids: Iterable[int], *, on_result: OnResult,
            progress: ProgressSink, scratch_dir: str | Path) -> int:
        """Run `task_ids`; returns the number of pool restarts (dead workers)."""
        todo = set(task_ids)
        tn = job.task_name
        attempts: dict[int, int] = {}
        restarts = breaks_without_progress = 0
        with _worker_env():
            while todo:
                started, finished = self._one_pool(job, todo, on_result, progress, str(scratch_dir))
                todo -= finished
                if not todo:
                    break
                # a worker died: what came back is kept, the chunks it was on are redone
                restarts += 1
                for c in started & todo:
                    attempts[c] = attempts.get(c, 0) + 1
                    progress.forget(c)
                breaks_without_progress = 0 if finished else breaks_without_progress + 1
                bad = sorted(c for c, a in attempts.items() if a >= MAX_CHUNK_ATTEMPTS and c in todo)
                if bad or breaks_without_progress >= MAX_BREAKS_WITHOUT_PROGRESS:
                    what = (f"{tn}(s) {bad} crashed a worker {MAX_CHUNK_ATTEMPTS} times" if bad else
                            f"workers died {MAX_BREAKS_WITHOUT_PROGRESS} times without finishing a "
                            f"{tn} (does the {job.state_name} build in a worker process?)")
                    raise BuildFailed(what)
                print(f"wind-factory: a worker process died; redoing {tn}(s) "
                      f"{sorted(started & todo) or '(none started)'} on a fresh pool", file=sys.stderr)
        return restarts

    def _one_pool(self, job: TaskJob, todo: set[int], on_result: OnResult,
                  progress: ProgressSink, scratch_dir: str) -> tuple[set[int], set[int]]:
        """Run `todo` on one pool until done or broken: (chunks started, chunks finished)."""
        with deferred_signals() as deliver:
            return self._run_pool(job, todo, on_result, progress, scratch_dir, deliver)

    def _run_pool(self, job: TaskJob, todo: set[int], on_result: OnResult, progress: ProgressSink,
                  scratch_dir: str, deliver: Any) -> tuple[set[int], set[int]]:
        ctx = mp.get_context(self.mp_context)
        q = ctx.Queue()
        ex = ProcessPoolExecutor(max_workers=max(1, min(self.workers, len(todo))), mp_context=ctx,
                                 initializer=_worker_init, initargs=(job, q, scratch_dir))
        started: set[int] = set()
        finished: set[int] = set()
        broken = False
        futs: dict[Future, int] = {}
        try:
            futs = {ex.submit(_worker_run_task, c): c for c in sorted(todo)}
            while futs and not broken:
                done, _ = wait(futs, timeout=0.25, return_when=FIRST_COMPLETED)
                _drain(q, progress, started)
                deliver()  # a signal received meanwhile raises here, no lock held
                for f in sorted(done, key=lambda f: f.exception() is not None):  # results first
                    c = futs.pop(f)
                    try:
                        _, result = f.result()
                    except BrokenProcessPool:
                        broken = True
                        continue
                    except Exception as e:  # a bug in the solver or the worker: stop
                        msg = " ".join(str(e).split())
                        raise BuildFailed(f"{job.task_name} {c} failed in a worker: {type(e).__name__}: "
                                          f"{msg}") from e
                    self._accept(job, c, result, on_result, progress, finished)
                progress.refresh()
            if broken:
                self._harvest(job, futs, on_result, progress, finished)
        except BaseException:
            self._harvest(job, futs, on_result, progress, finished)
            _stop_pool(ex)
            raise
        finally:
            with contextlib.suppress(Exception):
                q.close()
                q.cancel_join_thread()
        if broken:
            _stop_pool(ex)
        else:
            ex.shutdown(wait=True)
        return started, finished

    def _harvest(self, job: TaskJob, futs: dict[Future, int], on_result: OnResult,
                 progress: ProgressSink, finished: set[int]) -> None:
        """Keep every chunk that came back before the pool broke or the build was stopped
        (a result still on its way from a worker is lost: that chunk is redone)."""
        for f, c in list(futs.items()):
            if c not in finished and f.done() and not f.cancelled() and f.exception() is None:
                futs.pop(f)
                self._accept(job, c, f.result()[1], on_result, progress, finished)

    @staticmethod
    def _accept(job: TaskJob, c: int, result: Any, on_result: OnResult, progress: ProgressSink,
                finished: set[int]) -> None:
        on_result(c, result)
        finished.add(c)
        progress.set(c, *job.result_progress(result))
