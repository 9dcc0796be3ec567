"""Where a job's tasks are computed: the runners and their seam.

A job (the factory's chunks, the flights of a fleet) says how to build one worker's state
and how to run task k (`seam.TaskJob`); a runner runs a set of task ids somewhere and hands
every result back to the client (`seam.Runner`):

    runner = make_runner("multiprocessing", workers=2)   # or "dask" (a LocalCluster / an address)
    runner.open(); runner.run(job, task_ids, on_result=..., progress=..., scratch_dir=...)
    runner.close()

`pool.PoolRunner` (local processes), `inprocess.InProcessRunner` (one local worker: this
process, no spawn), `dask_runner.DaskRunner` (a Dask cluster), `progress.Progress` (the bar
they feed). The command-line word for a runner is
``--runner`` (``--engine`` is accepted as the same option).

May import: the standard library, numpy/tqdm/dask, and `wind_factory.errors`,
`wind_factory.versions`. Never the factory, the flights or the physics (they import it).
"""

from typing import Any

from .seam import DEFAULT_DASK_TIMEOUT_S, DEFAULT_RUNNER, RUNNERS, Runner, TaskJob, check_dask_address

__all__ = ["Runner", "TaskJob", "make_runner", "RUNNERS", "DEFAULT_RUNNER", "check_dask_address",
           "PoolRunner", "InProcessRunner"]


def make_runner(runner: str = DEFAULT_RUNNER, *, workers: int, mp_context: str = "spawn",
                dask_address: str | None = None, dask_timeout_s: float | None = None) -> Runner:
    """The runner called `runner` ('multiprocessing' or 'dask'); nothing is started yet.
    'multiprocessing' is a pool of `workers` fresh processes, one worker included: in the
    client's own process (`InProcessRunner`, which a caller may pass to `build_dataset`
    itself) the rows were not always bit-identical to a pool's. Seen in the full test suite
    (JSBSim rows, one worker in the pytest process against two pool workers: fail reasons and
    values at round-off), not reproduced in a fresh process. The fail reasons' cause was
    found and removed (JSBSim's trim failure took the last error message the process had
    logged, possibly an earlier case's: `wind_factory.jsbsim.fdmexec.simple_trim`); the
    values' was not, so a caller's process with a history of its own keeps a pool. The build
    command, a process started for that build alone, solves one worker in itself
    (`wind_factory.factory.cli.local_runner`; equal to a pool bit for bit, also after other
    JSBSim work in that process: tests/test_factory_startup.py)."""
    if runner == "multiprocessing":
        from .pool import PoolRunner
        return PoolRunner(workers, mp_context)
    if runner == "dask":
        from .dask_runner import DaskRunner
        return DaskRunner(workers=workers, address=dask_address,
                          timeout_s=dask_timeout_s or DEFAULT_DASK_TIMEOUT_S)
    raise ValueError(f"unknown runner {runner!r} (one of {RUNNERS})")


def __getattr__(name: str) -> Any:
    """`PoolRunner`, `InProcessRunner`: imported at first use (a build on one local worker in
    its own process never loads the pool's multiprocessing machinery)."""
    if name == "PoolRunner":
        from .pool import PoolRunner
        return PoolRunner
    if name == "InProcessRunner":
        from .inprocess import InProcessRunner
        return InProcessRunner
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
