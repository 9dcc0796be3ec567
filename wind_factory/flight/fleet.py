"""Many flights: flight k of a run is `flight_config(base, k, randomize)` flown by its own
FGFDMExec, so it depends only on the base config, the seed and k (the factory's
determinism rule: any number of workers, and any runner, gives the same files, bit for bit).

Per-flight randomisation (`Randomize`), drawn from ``flight_rng(seed, k, 'draws')`` in a
fixed order: the steady wind (horizontal speed ~ U[0, wind_h_max], direction ~ U[0, 360),
vertical ~ U[-wind_v_max, wind_v_max]) and the mission's rotation (~ U[0, 360) deg, all
tracks turned together), each drawn even when unused so that one switch changes nothing
else.

Where the flights are flown: by a runner of the factory's (`wind_factory.runner.seam`,
the one seam for both): `FlightJob` is a job whose task k is flight k. One worker flies in
this process; more use the process pool (`pool.PoolRunner`), or the Dask runner passed in
(`dask_runner.DaskRunner`: a LocalCluster or a running scheduler). A worker encodes its log
as the Parquet file's bytes (`log.log_bytes`); they come back to this process, which writes
them atomically (`log.write_log_bytes`): a run cut short leaves complete files only, workers
on other hosts never write to this disk, and all the client does per flight is write ~7 MB
(default mission). A worker lost mid-flight costs that flight, which the runner flies again
(same config, so the same file). What one client can take: its network or disk bandwidth
over the file size (a 1 Gb/s link, ~110 MB/s: ~15 default-mission flights a second).

Start method: 'spawn' for the pool (and Dask's own default for its worker processes,
``distributed.worker.multiprocessing-method``). A forked child of a process that has used
polars (its Rust thread pool) can deadlock in its first polars call: seen in pytest, a
forked flight worker hung at 0 % CPU in ``write_parquet``; polars' user guide
("Multiprocessing") says to use spawn. Spawn costs a fresh interpreter per worker (about a
second of imports), paid once per run, not per flight.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace
from functools import cached_property
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

import polars as pl

from . import log as flog
from .noise import apply_noise
from .seeds import flight_rng
from .simulate import FlightConfig, FlightError, Simulator, config_sha256, model_name, n_log_samples

#: the start method of the pool's worker processes (see the module docstring)
MP_CONTEXT = "spawn"


@dataclass(frozen=True)
class Randomize:
    wind_h_max_mps: float | None = None
    wind_v_max_mps: float = 0.0
    rotate_mission: bool = False

    @property
    def any(self) -> bool:
        return self.wind_h_max_mps is not None or self.rotate_mission


def flight_config(base: FlightConfig, k: int, randomize: Randomize = Randomize()) -> FlightConfig:
    rng = flight_rng(base.seed, k, "draws")
    u = rng.random(4)
    cfg = replace(base, flight_id=int(k))
    if randomize.wind_h_max_mps is not None:
        wh = u[0] * randomize.wind_h_max_mps
        chi = 2 * math.pi * u[1]
        wd = (2 * u[2] - 1) * randomize.wind_v_max_mps
        cfg = replace(cfg, wind_ned_mps=(wh * math.cos(chi), wh * math.sin(chi), wd))
    if randomize.rotate_mission:
        cfg = replace(cfg, mission=cfg.mission.rotated(2 * math.pi * u[3]))
    return cfg


def still_to_fly(configs: Iterable[FlightConfig],
                 paths: Mapping[int, str | os.PathLike]) -> list[FlightConfig]:
    """The configs whose file is not there yet (`--resume`). A file that is there must be that
    very flight (its metadata's ``config_sha256`` equals the config's), else `FlightError`
    naming it: a resume never replaces a file, and never skips one of another run. Files are
    written whole (atomically), so one that is there is complete."""
    todo = []
    for cfg in configs:
        path = Path(paths[cfg.flight_id])
        if not path.exists():
            todo.append(cfg)
            continue
        try:
            written = flog.read_log_metadata(path).get("config_sha256")
        except Exception as exc:  # not a Parquet file, or no flight metadata in it
            raise FlightError(f"--resume: {path} is not a flight log "
                              f"({' '.join(str(exc).split())[:120]})") from None
        if written != config_sha256(cfg):
            raise FlightError(f"--resume: {path} holds another flight than flight {cfg.flight_id} of this "
                              f"run (different config"
                              f"{'' if written else ', or written before --resume existed'}; "
                              f"use --overwrite to replace it)")
    return todo


def fly_one(sim: Simulator, cfg: FlightConfig,
            report: Callable[[int, int], None] | None = None) -> tuple[pl.DataFrame, dict]:
    """(log with noise applied, metadata) of one flight."""
    df, meta = sim.fly(cfg, report)
    df = apply_noise(df, cfg.noise, seed=cfg.seed)
    return df, meta


def flight_path(out_dir: Path, k: int) -> Path:
    return Path(out_dir) / f"flight_{k:05d}.parquet"


@dataclass(frozen=True)
class FlightJob:
    """Flights as a runner's job (`wind_factory.runner.seam.TaskJob`): task k is the
    flight whose flight_id is k. A worker builds one Simulator and reuses it (its trim
    solver starts every trim from a canonical state, so a flight does not depend on the
    flights flown before it in that worker: the tests compare 1 and 2 workers)."""

    configs: tuple[FlightConfig, ...]
    task_name = "flight"  # class attributes (not fields): for the runners' messages
    state_name = "simulator"

    def __post_init__(self) -> None:
        ids = [c.flight_id for c in self.configs]
        if len(set(ids)) != len(ids):
            raise ValueError("two flights share a flight_id (task ids must be unique)")

    @cached_property
    def by_id(self) -> Mapping[int, FlightConfig]:
        return {c.flight_id: c for c in self.configs}

    def worker_state(self) -> Simulator:
        return Simulator()

    def run_task(self, sim: Simulator, k: int,
                 report: Callable[[int, int], None] | None = None) -> tuple[int, bytes]:
        """(log samples, the log file's bytes): the client writes the bytes as they are."""
        df, meta = fly_one(sim, self.by_id[k], report)
        return df.height, flog.log_bytes(df, meta)

    def task_size(self, k: int) -> int:
        """Log samples of flight k (what `run_task` reports as done)."""
        c = self.by_id[k]
        return n_log_samples(c.flown_mission(), c.rate_hz)

    @staticmethod
    def result_progress(result: tuple[int, bytes]) -> tuple[int, int]:
        return result[0], 0

    def worker_fingerprint(self) -> dict[str, Any]:
        """What a worker on another host must find as this process does: the aircraft files."""
        from ..factory.aircraft import resolve_aircraft
        out: dict[str, Any] = {}
        for model in sorted({model_name(c.aircraft, c.fidelity) for c in self.configs}):
            try:
                out[f"aircraft file sha256 ({model})"] = resolve_aircraft(model).sha256
            except ValueError as e:
                out[f"aircraft file sha256 ({model})"] = f"not found: {e}"
        return out


@dataclass(frozen=True)
class FleetReport:
    paths: list[Path]      # in the order of the configs
    restarts: int          # flights flown again because a worker was lost
    where: str             # the runner's description


def fly_to(configs: Iterable[FlightConfig], paths: Mapping[int, str | os.PathLike], *,
           workers: int = 1, runner: Any = None, progress: bool = False,
           on_written: Callable[[int, str], None] | None = None) -> FleetReport:
    """Fly every config into ``paths[flight_id]``.

    runner: where the flights are flown (`wind_factory.runner.seam`); default: this
    process for one worker (or one flight), else the process pool of `workers`. A runner
    passed in is the caller's to open and close. progress: a bar of seconds flown (stderr).
    on_written(k, path): after flight k is on disk. Raises `BuildFailed` when the runner
    cannot finish (a flight that raises in a worker included); files already written are
    complete."""
    from ..runner import make_runner
    from ..runner.progress import Progress
    configs = list(configs)
    job = FlightJob(tuple(configs))
    out = {k: Path(paths[k]) for k in job.by_id}
    rate = configs[0].rate_hz if configs else 1.0
    bar = Progress(sum(job.task_size(k) for k in out), 0, 0, progress, unit="s", desc="flights",
                   extra=None, unit_scale=1.0 / rate if all(c.rate_hz == rate for c in configs) else 1.0)

    def write(k: int, result: tuple[int, bytes]) -> None:
        flog.write_log_bytes(result[1], out[k])
        if on_written:
            on_written(k, str(out[k]))

    restarts = 0
    try:
        if runner is None and (workers <= 1 or len(configs) <= 1):
            where = "this process"
            sim = job.worker_state()
            for k in out:
                def report(done: int, extra: int, k=k) -> None:
                    bar.set(k, done, extra)
                    bar.refresh()
                result = job.run_task(sim, k, report)
                write(k, result)
                bar.set(k, *job.result_progress(result))
        else:
            owned = runner is None
            if owned:
                runner = make_runner("multiprocessing", workers=min(workers, len(configs)),
                                     mp_context=MP_CONTEXT)
            try:
                runner.open()
                where = runner.describe()
                scratch = next(iter(out.values())).parent
                scratch.mkdir(parents=True, exist_ok=True)
                restarts = runner.run(job, sorted(out), on_result=write, progress=bar,
                                      scratch_dir=scratch)
            finally:
                if owned:
                    runner.close()
    finally:
        bar.close()
    return FleetReport([out[c.flight_id] for c in configs], restarts, where)


def fly_many(configs: Iterable[FlightConfig], out_dir: str | os.PathLike, *, workers: int = 1,
             progress: Callable[[int, str], None] | None = None, runner: Any = None) -> list[Path]:
    """Fly every config into ``out_dir/flight_KKKKK.parquet``; returns the paths in flight order
    (`fly_to` says where they are flown). progress(k, path): after flight k is written."""
    configs = list(configs)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {c.flight_id: flight_path(out_dir, c.flight_id) for c in configs}
    return fly_to(configs, paths, workers=workers, runner=runner, on_written=progress).paths


def check_randomize(base: FlightConfig, randomize: Randomize) -> None:
    """The strongest wind a randomised flight can draw must be flyable (else FlightError)."""
    if randomize.wind_h_max_mps is not None:
        worst = (randomize.wind_h_max_mps, 0.0, abs(randomize.wind_v_max_mps))
        replace(base, wind_ned_mps=worst).check()
    base.check()
