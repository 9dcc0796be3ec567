"""The dataset factory: a `BuildConfig` in, one Parquet dataset out.

    from wind_factory.factory import BuildConfig, build_dataset
    report = build_dataset(BuildConfig(samples=1000, backend="inhouse"), "data/x.parquet")
    print(report.summary())

The steps, each in its own module: the config is resolved (`config`: aircraft found and
load-checked once, sampling settled, the solver built once); the output is checked
(nothing is written until all input is known to be good); the parts folder
``<out>.parts/`` gets the manifest (`parts`); a runner (`runner`: `pool.PoolRunner`, N local
worker processes, or `dask_runner.DaskRunner`, a Dask cluster; `inprocess.InProcessRunner`
when a caller passes it) solves the chunks not on disk yet (`work`), and this process writes each finished
chunk as a part, atomically; the parts are assembled in sample order into `out` (atomically,
with the metadata of `provenance`); the parts folder is removed.

Faults: a worker that dies costs only its unfinished chunks (the runner redoes them). An
interrupted build (Ctrl-C, SIGTERM) leaves its finished parts; ``resume=True`` finishes the
job, with any runner, and refuses parts made with another config (their manifest's hash
differs). Because
sample i's random numbers depend only on (seed, i) and every chunk is solved in fixed
sub-batches, the result equals an undisturbed run (solve_time_s aside), whatever the
number of workers.
"""

from __future__ import annotations

import os
import shutil
import time
from pathlib import Path

from .. import dataset as ds
from ..errors import BuildFailed
from ..fileio import check_writable_file
from ..runner.progress import Progress
from ..runner.seam import Runner
from .config import BuildConfig, BuildPlan, FactoryError
from .parts import (
    MANIFEST_NAME,
    assemble,
    converged_count,
    diff_keys,
    parts_dir_for,
    read_manifest,
    scan,
    write_manifest,
    write_part,
)
from .provenance import dataset_metadata
from .report import BuildReport
from .work import as_frame


def _check_output(out: Path, parts: Path, plan: BuildPlan, resume: bool, overwrite: bool) -> None:
    """FactoryError if `out` cannot or must not be written, or leftover parts are in the way."""
    try:
        check_writable_file(out)
    except ValueError as e:
        raise FactoryError(str(e), field="out") from None
    if out.exists() and not overwrite:
        raise FactoryError(f"{out} exists (pass --overwrite to replace it)", field="out")
    if not parts.exists():
        return
    if resume:
        man = read_manifest(parts)
        if man.get("config_hash") != plan.config_hash:
            diff = diff_keys(man.get("config", {}), plan.manifest()) or ["(hash)"]
            raise FactoryError(f"parts in {parts} were made with a different config (differs in: "
                               f"{', '.join(diff)}); use --overwrite to start over", field="resume")
    elif not overwrite:
        raise FactoryError(f"parts of an unfinished build exist in {parts} (pass --resume to "
                           f"finish it or --overwrite to start over)", field="out")


def build_dataset(config: BuildConfig | BuildPlan, out: str | os.PathLike | None = None, *,
                  resume: bool = False, overwrite: bool = False, progress: bool = True,
                  runner: Runner | None = None) -> BuildReport:
    """Build (or, with `resume`, finish) the dataset `config` describes into `out`
    (default `BuildPlan.default_output_path`, under ./data); returns a `BuildReport`.

    config: a `BuildConfig`, or the `BuildPlan` its ``resolve()`` gave (resolved once).
    resume: finish from the parts of an interrupted build of the same config.
    overwrite: replace an existing `out` (and discard leftover parts unless `resume`).
    runner: where chunks are solved (default ``config.make_runner()``: the config's `runner`,
    `workers`, `dask_address`, closed at the end); opened here before anything is written.
    A runner passed in is the caller's to close (so one Dask cluster can serve many builds).
    Raises FactoryError (a ValueError) for bad input (an unreachable Dask scheduler
    included) before anything is written,
    BuildFailed when the runner cannot finish, KeyboardInterrupt when interrupted (parts kept).
    """
    t0 = time.perf_counter()
    plan = config if isinstance(config, BuildPlan) else config.resolve()
    c = plan.config
    out = Path(out) if out is not None else plan.default_output_path()
    parts = parts_dir_for(out)
    _check_output(out, parts, plan, resume, overwrite)
    owned = runner is None
    runner = runner or c.make_runner()
    try:
        runner.open()  # FactoryError if it cannot start: still nothing written
        return _build(plan, out, parts, resume, progress, runner, t0)
    finally:
        if owned:
            runner.close()


def _build(plan: BuildPlan, out: Path, parts: Path, resume: bool, progress: bool,
           runner: Runner, t0: float) -> BuildReport:
    c = plan.config
    # ---- from here on, things get written
    if parts.exists() and not resume:
        shutil.rmtree(parts)
    parts.mkdir(parents=True, exist_ok=True)
    if not (parts / MANIFEST_NAME).exists():
        write_manifest(parts, {"config_hash": plan.config_hash, "config": plan.manifest()})
    job = plan.job()
    have = scan(parts, job, plan.config_hash)
    prog = Progress(c.samples, sum(len(job.sample_ids(k)) for k in have),
                    converged_count(parts, have), progress)
    solved = 0
    frames: dict = {}  # chunk -> its frame, solved this run: assembled without reading it back

    def on_result(chunk_id, rows) -> None:
        nonlocal solved
        frame = as_frame(rows)
        write_part(parts, chunk_id, frame, plan.config_hash)
        frames[chunk_id] = frame
        solved += frame.height

    t_solve = time.perf_counter()
    where = runner.describe()
    count = getattr(runner, "worker_count", None)
    workers = count() if callable(count) else c.workers
    try:
        restarts = runner.run(job, set(range(job.n_chunks)) - have, on_result=on_result,
                              progress=prog, scratch_dir=parts)
    except BuildFailed as e:
        raise BuildFailed(f"{e}; finished parts are kept in {parts} (--resume retries)") from e
    finally:
        prog.close()
    solve_wall = time.perf_counter() - t_solve

    df = assemble(parts, job, frames)
    converged = int(df["converged"].sum())
    meta = dataset_metadata(plan, converged, df.columns)
    out.parent.mkdir(parents=True, exist_ok=True)
    ds.write_dataset(df, out, meta)
    shutil.rmtree(parts, ignore_errors=True)
    wind_h = (df["wind_n_mps"] ** 2 + df["wind_e_mps"] ** 2).sqrt().to_numpy()
    return BuildReport(out=out, samples=c.samples, converged=converged, solved_this_run=solved,
                       reused_chunks=len(have), wall_s=time.perf_counter() - t0,
                       solve_wall_s=solve_wall, workers=workers, worker_restarts=restarts,
                       runner=getattr(runner, "name", type(runner).__name__), where=where,
                       metadata=meta, wind_h_mps=wind_h, converged_mask=df["converged"].to_numpy(),
                       wind_h_max_mps=plan.sampling.wind_h_max_mps)
