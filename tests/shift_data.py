"""Datasets for the domain-shift tests: in-house model (paper level, batched trims), built
by the factory in fixtures, so a solver or factory that cannot build them fails the tests
that need them (no skip)."""

import json
from pathlib import Path

import polars as pl

from wind_factory import dataset as ds


class InProcessEngine:
    """The factory's runner seam (`wind_factory.runner.seam.Runner`) run in this
    process: the job's own tasks, none of the workers' start-up (~1-2 s a build on a busy
    machine, and these tests build 40+ small datasets)."""

    name = "in-process (tests)"

    def open(self) -> None:
        pass

    def close(self) -> None:
        pass

    def describe(self) -> str:
        return "the test process"

    def run(self, job, task_ids, *, on_result, progress, scratch_dir) -> int:
        state = job.worker_state()
        for t in sorted(task_ids):
            on_result(t, job.run_task(state, t))
        return 0


def build_inhouse(path: Path, *, samples: int, seed: int) -> Path:
    from wind_factory.factory import BuildConfig, build_dataset

    chunk = min(samples, 5000)
    build_dataset(BuildConfig(samples=samples, seed=seed, workers=1, backend="inhouse", fidelity="paper",
                              method="batched", chunk_size=chunk, batch_size=chunk), path, progress=False,
                  runner=InProcessEngine())
    return path


def with_throttle_gain(src: Path, dst: Path, gain: float) -> Path:
    """`src` with every throttle multiplied by `gain` (same specs, same metadata)."""
    df = ds.read_dataset(src)
    ds.write_dataset(df.with_columns(pl.col("throttle") * gain), dst, ds.read_metadata(src))
    return dst


def run_cli(capsys, *args) -> tuple[int, str, str]:
    """wf-domain-shift in-process: exit code, stdout, stderr."""
    from shift import cli

    rc = cli.main([str(a) for a in args])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def read_report(out: Path) -> dict:
    return json.loads((Path(out) / "report.json").read_text())
