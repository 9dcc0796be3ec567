"""The seam between what is computed and where: a runner runs the tasks of a job.

A job (`TaskJob`; the factory's `work.ChunkJob`, the flights' job) is picklable and says
how to build one worker's reusable state and how to turn a task id into a result:

    state = job.worker_state()                      # once per worker (a solver, a simulator)
    result = job.run_task(state, task_id, report)   # report(done, extra): progress on the way
    job.task_size(task_id); job.result_progress(result) -> (done, extra)
    job.task_name, job.state_name       # 'chunk', 'solver': for messages

A runner runs a set of task ids somewhere and hands every result back to the client:

    runner.open()        # connect / check; InputError (nothing written yet) if it cannot
    runner.run(job, task_ids, on_result=..., progress=..., scratch_dir=...) -> restarts
    runner.close()

`run` calls ``on_result(task_id, result)`` in the client's process once per task (the
client writes the result, so a task counts as done once it is on the client's disk: workers
on other hosts cannot write there), feeds `progress` (``set(task, done, extra)``,
``forget(task)``, ``refresh()``), returns the number of tasks restarted because a worker was
lost, raises `BuildFailed` when it cannot finish (a task that raises included), and stops
or cancels its work on any exception (Ctrl-C included). `scratch_dir`: a folder of the
client's where the test fault hook may leave its marker.

Runners: `pool.PoolRunner` (N local processes, ``runner='multiprocessing'``) and
`dask_runner.DaskRunner` (a Dask LocalCluster, or an existing scheduler by address).

Test hook (fault injection), for every runner: with ``WIND_FACTORY_FAULT_KILL_CHUNK=K`` in
a worker's environment, the worker SIGKILLs its own process half-way through task K, once
(marker file ``WIND_FACTORY_FAULT_MARKER``, default ``<scratch_dir>/.fault-fired-K``).
"""

from __future__ import annotations

import functools
import hashlib
import os
import re
import signal
from pathlib import Path
from typing import Any, Callable, Iterable, Protocol

RUNNERS = ("multiprocessing", "dask")
DEFAULT_RUNNER = "multiprocessing"
#: how long the Dask runner tries to reach a scheduler and waits for its first worker [s]
DEFAULT_DASK_TIMEOUT_S = 10.0
FAULT_ENV = "WIND_FACTORY_FAULT_KILL_CHUNK"
FAULT_MARKER_ENV = "WIND_FACTORY_FAULT_MARKER"
#: one thread per worker process for the numeric libraries (a worker is one solver)
WORKER_THREAD_ENV = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                     "NUMEXPR_NUM_THREADS", "POLARS_MAX_THREADS")
_ADDRESS_RE = re.compile(r"^tcp://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(\d{1,5})$")

OnResult = Callable[[int, Any], None]
Report = Callable[[int, int], None]


class TaskJob(Protocol):
    task_name: str   # what a task is called in messages ('chunk', 'flight')
    state_name: str  # what worker_state() builds ('solver', 'simulator')

    def worker_state(self) -> Any: ...
    def run_task(self, state: Any, task_id: int, report: Report | None = None) -> Any: ...
    def task_size(self, task_id: int) -> int: ...
    def result_progress(self, result: Any) -> tuple[int, int]: ...


class ProgressSink(Protocol):
    def set(self, task: int, done: int, extra: int) -> None: ...
    def forget(self, task: int) -> None: ...
    def refresh(self) -> None: ...


class Runner(Protocol):
    def open(self) -> None: ...
    def run(self, job: TaskJob, task_ids: Iterable[int], *, on_result: OnResult,
            progress: ProgressSink, scratch_dir: str | Path) -> int: ...
    def close(self) -> None: ...
    def describe(self) -> str: ...


def check_dask_address(address: str) -> str:
    """`address` if it reads ``tcp://HOST:PORT`` (port 1-65535), else ValueError."""
    m = _ADDRESS_RE.match(address) if isinstance(address, str) else None
    if m is None or not 0 < int(m.group(2)) < 65536:
        raise ValueError(f"expected tcp://HOST:PORT (a Dask scheduler's address), got {address!r}")
    return address


def worker_thread_env() -> dict[str, str]:
    """The thread-count variables a worker gets (the user's own settings win)."""
    return {k: os.environ.get(k, "1") for k in WORKER_THREAD_ENV}


def fault_reporter(task_id: int, size: int, scratch_dir: str,
                   report: Report | None = None) -> Report | None:
    """`report`, wrapped so that the fault hook fires half-way through task `task_id` when
    ``WIND_FACTORY_FAULT_KILL_CHUNK`` names it (else `report` itself)."""
    want = os.environ.get(FAULT_ENV)
    if not want or want.strip() != str(task_id):
        return report
    half = max(1, size // 2)

    def wrapped(done: int, extra: int) -> None:
        if report is not None:
            report(done, extra)
        if done >= half:
            _fire_fault(task_id, scratch_dir)
    return wrapped


def _fire_fault(task_id: int, scratch_dir: str) -> None:
    marker = os.environ.get(FAULT_MARKER_ENV) or os.path.join(scratch_dir, f".fault-fired-{task_id}")
    try:
        fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        return
    os.close(fd)
    os.kill(os.getpid(), signal.SIGKILL)


@functools.lru_cache(maxsize=1)
def code_fingerprint() -> dict[str, str | None]:
    """What a remote worker must share with the client for the data to be the same: the
    sha256 of this package's Python source and the versions of the numeric libraries."""
    root = Path(__file__).resolve().parents[1]  # the wind_factory package
    h = hashlib.sha256()
    for p in sorted(root.rglob("*.py")):
        h.update(p.relative_to(root).as_posix().encode() + b"\0" + p.read_bytes() + b"\0")
    from ..versions import versions  # the libraries a dataset's metadata records
    libs = {k: v for k, v in versions().items() if k not in ("python", "wind_factory")}
    return {"wind_factory source sha256": h.hexdigest(), **libs}
