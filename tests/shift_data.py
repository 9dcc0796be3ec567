"""Datasets for the domain-shift tests: in-house model (paper level, batched trims), built
by the factory in fixtures, so a solver or factory that cannot build them fails the tests
that need them (no skip)."""

import json
from pathlib import Path

import polars as pl

from wind_factory import dataset as ds


def build_inhouse(path: Path, *, samples: int, seed: int) -> Path:
    from wind_factory.factory import BuildConfig, build_dataset

    chunk = min(samples, 5000)
    # solved in this process (`wind_factory.runner.InProcessRunner`), none of a worker's
    # start-up (~1-2 s a build on a busy machine; these tests build 40+ small datasets); the
    # in-house batched solve has no JSBSim state to carry
    from wind_factory.runner import InProcessRunner

    build_dataset(BuildConfig(samples=samples, seed=seed, workers=1, backend="inhouse", fidelity="paper",
                              method="batched", chunk_size=chunk, batch_size=chunk), path, progress=False,
                  runner=InProcessRunner())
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
