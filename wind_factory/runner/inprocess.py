"""The in-process runner: one worker, this process (the runner contract: `seam`).

What a caller gets who passes it (``build_dataset(config, out, runner=InProcessRunner())``;
`make_runner` never picks it; the build command does for ``--workers 1`` in a process
started for that build alone, `wind_factory.factory.cli.local_runner`): the tasks run
here, one after the other, on one state built once (``job.worker_state()``, or the one
given), so a small job does not pay for a spawned interpreter (about
a second of imports, measured in benchmarks/bench_startup.py). The same job code on the same
state in the same order; but this process's own state can reach JSBSim trims: in the full
test suite JSBSim rows solved here differed at round-off (and in two failure reasons) from a
pool's, which a fresh process did not reproduce (see `make_runner`). For JSBSim datasets
that must equal a pool's bit for bit, use the pool, or a fresh process that has done
nothing else (the build command's case, checked by tests/test_factory_startup.py).

What it gives up, documented here: a task that crashes the interpreter (a JSBSim abort)
ends the run instead of being redone on a fresh process; the results already handed to
``on_result`` are kept (the factory's parts: ``--resume`` finishes the build). The fault
hook of `seam` (``WIND_FACTORY_FAULT_KILL_CHUNK``) does not fire here: there is no worker
to kill but the client. A task that raises is a `BuildFailed`, as in the pool.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable

from ..errors import BuildFailed
from .seam import OnResult, ProgressSink, TaskJob
from .signals import deferred_signals


class InProcessRunner:
    """Tasks one after the other in this process, on one reused worker state. `state`: a
    worker state already built (``job.worker_state()``'s, e.g. the solver a build's checks
    built and used for nothing else), taken by the first `run` instead of building one."""

    name = "multiprocessing"   # what the user asked for: one local worker
    workers = 1

    def __init__(self, state: Any = None) -> None:
        self._state = state

    def open(self) -> None:
        """Nothing to start."""

    def close(self) -> None:
        """Nothing left running."""

    def describe(self) -> str:
        return "1 worker (this process)"

    def run(self, job: TaskJob, task_ids: Iterable[int], *, on_result: OnResult,
            progress: ProgressSink, scratch_dir: str | Path) -> int:
        """Run `task_ids` in order; returns 0 (no worker is ever restarted)."""
        todo = sorted(set(task_ids))
        if not todo:
            return 0
        try:
            state, self._state = (self._state if self._state is not None else job.worker_state()), None
        except Exception as e:  # as a pool whose worker cannot build its state
            msg = " ".join(str(e).split())
            raise BuildFailed(f"the {job.state_name} does not build: {type(e).__name__}: {msg}") from e
        for task_id in todo:
            def report(done: int, extra: int, task_id: int = task_id) -> None:
                progress.set(task_id, done, extra)
                progress.refresh()
            try:
                result = job.run_task(state, task_id, report)
            except Exception as e:  # a bug in the solver or the job: stop, as the pool does
                msg = " ".join(str(e).split())
                raise BuildFailed(f"{job.task_name} {task_id} failed in a worker: "
                                  f"{type(e).__name__}: {msg}") from e
            with deferred_signals():  # a Ctrl-C waits until the result is on disk
                on_result(task_id, result)
                progress.set(task_id, *job.result_progress(result))
            progress.refresh()
        return 0
