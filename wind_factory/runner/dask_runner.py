"""The Dask runner: the tasks of a job on a Dask cluster (`distributed`), beside
`pool.PoolRunner` behind the same seam (`runner`).

Where: an existing scheduler (``address='tcp://HOST:PORT'``: workers on any number of
hosts, started by ``dask worker``, dask-jobqueue, dask-kubernetes, ...) or, without an
address, a `LocalCluster` of `workers` processes with one thread each on this machine
(localhost only, no dashboard). The job is pickled once into a worker plugin; each worker
thread builds its state (the solver) once, on its first task, and reuses it. Results come
back to the client, which writes them (`on_result`); workers never touch the client's disk.

Guarantees, as for the pool: a task's result depends only on the job and the task id, so
the data are the same whatever the runner and the number of workers. Before a worker runs
anything it checks that it has the client's code and libraries (`runner.code_fingerprint`)
and whatever the job pins (``job.worker_fingerprint()``: the aircraft file's hash): a
worker that differs fails the build with one line instead of making other data.

Faults: a worker lost mid-task (process killed, host gone) -> the scheduler runs its tasks
again on another worker (the lost attempt's result never arrives, so nothing is doubled);
a task that has lost ``distributed.scheduler.allowed-failures`` + 1 workers (default 4)
fails the build; a task that raises fails the build (`BuildFailed`) at once; a scheduler
that cannot be reached within `timeout_s`, or that has no worker by then ->
`InputError` from `open` (before anything is written); a scheduler lost mid-build ->
`BuildFailed` (finished results already written are kept).
"""

from __future__ import annotations

import contextlib
import logging
import queue as _queue
import sys
import threading
import time
import uuid
from pathlib import Path
from typing import Any, Iterable

from ..errors import BuildFailed, InputError, WorkerMismatch
from .seam import (
    DEFAULT_DASK_TIMEOUT_S,
    OnResult,
    ProgressSink,
    TaskJob,
    check_dask_address,
    code_fingerprint,
    fault_reporter,
    worker_thread_env,
)

#: progress messages from a running task: at most one per this many seconds, times the
#: number of workers / 4, so that the scheduler gets at most ~16 a second from any cluster
#: (on a big one the bar moves by whole chunks, which is fine grained enough there)
REPORT_INTERVAL_S = 0.25
_POLL_S = 0.05

try:  # the plugin base class, so that a worker calls setup() (dask imported lazily elsewhere)
    from distributed.diagnostics.plugin import WorkerPlugin as _WorkerPluginBase
except Exception:  # pragma: no cover - distributed is a dependency; keep import errors for open()
    _WorkerPluginBase = object


def _one_line(e: BaseException) -> str:
    return " ".join(str(e).split()) or type(e).__name__


# --------------------------------------------------------------------------- worker side

class _JobPlugin(_WorkerPluginBase):
    """Travels to every worker of the cluster (also ones that join or restart later) with
    the job; holds that worker's state, one per worker thread."""

    def __init__(self, job: TaskJob, expect: dict[str, Any], scratch_dir: str, topic: str,
                 report_interval_s: float = REPORT_INTERVAL_S):
        self.job, self.expect, self.scratch_dir, self.topic = job, expect, scratch_dir, topic
        self.report_interval_s = report_interval_s
        self._local: threading.local | None = None

    def __getstate__(self) -> dict[str, Any]:
        return {k: v for k, v in self.__dict__.items() if k != "_local"}

    def __setstate__(self, d: dict[str, Any]) -> None:
        self.__dict__.update(d, _local=None)

    def setup(self, worker: Any) -> None:
        self._local = threading.local()

    def state(self) -> Any:
        loc = self._local if self._local is not None else threading.local()
        self._local = loc
        if not getattr(loc, "ready", False):
            have = {**code_fingerprint(), **_job_fingerprint(self.job)}
            diff = sorted(k for k in self.expect if self.expect[k] != have.get(k))
            if diff:
                raise WorkerMismatch("this worker differs from the client in " + "; ".join(
                    f"{k} ({have.get(k)} here, {self.expect[k]} on the client)" for k in diff))
            loc.state = self.job.worker_state()
            loc.ready = True
        return loc.state


class _IgnoreSigint(_WorkerPluginBase):
    """On the LocalCluster's own workers: Ctrl-C is the client's to handle (it stops them),
    as in the process pool; a worker that died of it would only be restarted."""

    name = "wind-factory-ignore-sigint"

    def setup(self, worker: Any) -> None:
        import signal
        with contextlib.suppress(ValueError):  # not the main thread: leave it
            signal.signal(signal.SIGINT, signal.SIG_IGN)


def _job_fingerprint(job: TaskJob) -> dict[str, Any]:
    f = getattr(job, "worker_fingerprint", None)
    return dict(f()) if callable(f) else {}


def _run_on_worker(plugin_name: str, task_id: int) -> Any:
    """One task, on a Dask worker."""
    from distributed import get_worker
    w = get_worker()
    plugin: _JobPlugin = w.plugins[plugin_name]
    state = plugin.state()
    w.log_event(plugin.topic, ["start", int(task_id), 0, 0])
    last = [time.monotonic()]

    def report(done: int, extra: int) -> None:
        now = time.monotonic()
        if now - last[0] >= plugin.report_interval_s:
            last[0] = now
            w.log_event(plugin.topic, ["progress", int(task_id), int(done), int(extra)])

    report_f = fault_reporter(task_id, plugin.job.task_size(task_id), plugin.scratch_dir, report)
    return plugin.job.run_task(state, task_id, report_f)


# --------------------------------------------------------------------------- client side

class DaskRunner:
    """Tasks on a Dask cluster: the scheduler at `address`, or a LocalCluster of `workers`
    single-threaded processes. `open()` before `run()`, `close()` after (or ``with``)."""

    name = "dask"

    def __init__(self, workers: int = 2, address: str | None = None,
                 timeout_s: float = DEFAULT_DASK_TIMEOUT_S):
        if address is not None:
            check_dask_address(address)
        self.workers, self.address, self.timeout_s = workers, address, float(timeout_s)
        self.client: Any = None
        self.cluster: Any = None

    def __enter__(self) -> "DaskRunner":
        self.open()
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    # -- lifecycle ----------------------------------------------------------------------
    def open(self) -> None:
        """Connect to the scheduler (or start the LocalCluster) and wait for a worker;
        InputError (field 'dask_address') when that fails within `timeout_s`."""
        if self.client is not None:
            return
        try:
            from distributed import Client, LocalCluster
        except ImportError as e:  # pragma: no cover - a dependency
            raise InputError(f"the Dask runner needs dask and distributed: {e}",
                               field="runner") from None
        if self.address is None:
            self.cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1,
                                        processes=True, host="127.0.0.1", scheduler_port=0,
                                        dashboard_address=None, silence_logs=logging.ERROR,
                                        env=worker_thread_env(),
                                        # its health/metrics HTTP server: localhost, any port
                                        scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
            self.client = Client(self.cluster, set_as_default=False)
            self.client.register_plugin(_IgnoreSigint(), name=_IgnoreSigint.name)
            return
        try:
            self.client = Client(self.address, timeout=self.timeout_s, set_as_default=False)
        except (OSError, TimeoutError):
            raise InputError(f"no Dask scheduler answered at {self.address} within "
                               f"{self.timeout_s:g} s (is 'dask scheduler' running there, and the "
                               f"port reachable from here?)", field="dask_address") from None
        try:
            self.client.wait_for_workers(1, timeout=self.timeout_s)
        except (OSError, TimeoutError):
            self.close()
            raise InputError(f"the Dask scheduler at {self.address} has no workers (waited "
                               f"{self.timeout_s:g} s; start some with 'dask worker "
                               f"{self.address}')", field="dask_address") from None

    def close(self) -> None:
        client, cluster = self.client, self.cluster
        self.client = self.cluster = None
        if client is not None:
            with contextlib.suppress(Exception):
                client.close(timeout=self.timeout_s)
        if cluster is not None:
            with contextlib.suppress(Exception):
                cluster.close(timeout=self.timeout_s)

    def worker_count(self) -> int:
        if self.client is None:
            return self.workers if self.address is None else 0
        return len(self.client.scheduler_info(n_workers=-1).get("workers", {}))

    def describe(self) -> str:
        n = self.worker_count()
        if self.address is None:
            return f"{n} Dask worker(s) (LocalCluster)"
        return f"{n} Dask worker(s) at {self.address}"

    # -- work -----------------------------------------------------------------------------
    def run(self, job: TaskJob, task_ids: Iterable[int], *, on_result: OnResult,
            progress: ProgressSink, scratch_dir: str | Path) -> int:
        """Run `task_ids`; returns the number of tasks restarted after a lost worker."""
        from distributed import as_completed
        todo = sorted(set(task_ids))
        if not todo:
            return 0
        self.open()
        client = self.client
        token = uuid.uuid4().hex[:12]
        name, topic = f"wind-factory-{token}", f"wind-factory-progress-{token}"
        events: _queue.Queue = _queue.Queue()
        expect = {**code_fingerprint(), **_job_fingerprint(job)}
        client.subscribe_topic(topic, events.put)
        interval = REPORT_INTERVAL_S * max(1.0, self.worker_count() / 4)
        client.register_plugin(_JobPlugin(job, expect, str(scratch_dir), topic, interval), name=name)
        futs: dict[Any, int] = {}
        started: set[int] = set()
        restarts = 0
        try:
            futs = {client.submit(_run_on_worker, name, c, key=f"{name}-{c:06d}",
                                  pure=False): c for c in todo}
            ac = as_completed(futs, loop=client.loop, with_results=True, raise_errors=False)
            lost_since: float | None = None
            shown = 0.0
            while futs:
                batch = ac.next_batch(block=False)
                restarts += self._drain(events, progress, started, job)
                for f, result in batch:
                    c = futs.pop(f)
                    self._take(job, c, f, result, on_result, progress)
                if batch or time.monotonic() - shown >= REPORT_INTERVAL_S:
                    progress.refresh()
                    shown = time.monotonic()
                if not batch:
                    lost_since = self._check_scheduler(lost_since)
                    time.sleep(_POLL_S)
        except BaseException:
            self._harvest(job, futs, on_result, progress)
            with contextlib.suppress(Exception):
                client.cancel(list(futs), force=True)
            raise
        finally:
            futs.clear()
            with contextlib.suppress(Exception):
                client.unsubscribe_topic(topic)
            if self.cluster is None:  # a LocalCluster's workers go away with it
                with contextlib.suppress(Exception):
                    client.unregister_worker_plugin(name)
        return restarts

    def _take(self, job: TaskJob, c: int, f: Any, result: Any, on_result: OnResult,
              progress: ProgressSink) -> None:
        tn = job.task_name
        if f.status == "finished":
            on_result(c, result)
            progress.set(c, *job.result_progress(result))
            return
        if f.status == "cancelled":
            raise BuildFailed(f"{tn} {c} was cancelled by the Dask scheduler (lost the "
                              f"scheduler, or the cluster was shut down)")
        exc = f.exception()
        if type(exc).__name__ == "KilledWorker":
            raise BuildFailed(f"{tn} {c} lost a Dask worker on every attempt (each worker "
                              f"running it died; does the {job.state_name} crash its process?)")
        raise BuildFailed(f"{tn} {c} failed in a worker: {type(exc).__name__}: {_one_line(exc)}")

    def _drain(self, events: _queue.Queue, progress: ProgressSink, started: set[int],
               job: TaskJob) -> int:
        """Progress messages from the workers; returns how many tasks started again."""
        again = 0
        while True:
            try:
                _, (kind, c, done, extra) = events.get_nowait()
            except _queue.Empty:
                return again
            if kind == "start":
                if c in started:
                    again += 1
                    print(f"wind-factory: a Dask worker was lost; {job.task_name} {c} runs "
                          f"again on another worker", file=sys.stderr)
                started.add(c)
            progress.set(c, done, extra)

    def _check_scheduler(self, lost_since: float | None) -> float | None:
        """BuildFailed once the client has been cut off from the scheduler for timeout_s."""
        if self.client.status == "running":
            return None
        now = time.monotonic()
        if lost_since is None:
            return now
        if now - lost_since > self.timeout_s:
            where = self.address or "the LocalCluster"
            raise BuildFailed(f"lost the Dask scheduler at {where} (no connection for "
                              f"{self.timeout_s:g} s)")
        return lost_since

    @staticmethod
    def _harvest(job: TaskJob, futs: dict[Any, int], on_result: OnResult,
                 progress: ProgressSink) -> None:
        """On a stop: keep every task whose result is already at the scheduler's workers."""
        for f, c in list(futs.items()):
            if f.status != "finished":
                continue
            with contextlib.suppress(Exception):
                result = f.result(timeout=5)
                futs.pop(f)
                on_result(c, result)
                progress.set(c, *job.result_progress(result))
