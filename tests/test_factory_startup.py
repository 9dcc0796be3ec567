"""Start-up and per-row costs of a build (issue 23) without changing a bit of the data:

* the sampling's reused Philox (`sampling._Draws`, its state reset per sample) gives exactly
  the numbers of a new ``Philox(key=[seed, i])`` per sample (the documented generator);
* the rows' columns made without polars (`dataset.columns_from_rows`, what a worker hands
  back) make the same frame as the row-wise construction they replace (written out here as
  the reference: a list per column, polars converting), NaN-filled engine columns, nulls
  and all;
* ``build_dataset.py --workers 1`` solves in its own process (no spawned worker, on the
  solver its checks built) and its JSBSim dataset equals a 2-process pool's bit for bit,
  for both JSBSim methods; and so does an in-process build that runs after other JSBSim
  work (another fidelity, the other method, other specs) in the same process. Both run in
  a fresh interpreter (a subprocess): that is the command's case; the pytest process's own
  history is what `wind_factory.runner.make_runner` keeps a pool for.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import polars as pl
import pytest

from wind_factory import dataset as ds
from wind_factory.factory.aircraft import REPO_ROOT
from wind_factory.factory.sampling import SamplingConfig, _Draws, sample_generator, sample_spec

SCRIPT = REPO_ROOT / "scripts" / "build_dataset.py"


def test_reused_philox_draws_equal_a_new_generator_per_sample():
    """Exact equality over 2,000 ids and five seeds (0, small, the largest allowed): the
    state a keyed Philox starts from is the whole state; one ulp off anywhere fails."""
    d = _Draws()
    rng = np.random.default_rng(7)
    ids = [*range(1000), *(int(i) for i in rng.integers(0, 2**63 - 1, 1000))]
    for seed in (0, 1, 31, 12345678901234, 2**63 - 1):
        for i in ids:
            assert d.uniforms(seed, i, 8) == sample_generator(seed, i).random(8).tolist()
    # the check of the check: the next sample's draws are not this one's
    assert d.uniforms(0, 5, 7) != sample_generator(0, 6).random(7).tolist()


def test_sample_spec_is_the_same_with_or_without_a_shared_generator():
    cfg = SamplingConfig(track_mode="uniform")
    d = _Draws()
    for i in (0, 1, 999, 10**12):
        assert sample_spec(cfg, 3, i, d) == sample_spec(cfg, 3, i)


def _rows():
    base = {c: 0.5 for c, t in ds.schema_dtypes().items() if t == pl.Float64}
    base.update(sample_id=0, aircraft="maraal", backend="jsbsim", fidelity="full",
                lateral_mode="sideslip", converged=True, fail_reason=None, iterations=3,
                method="root")
    rows = []
    for i in range(5):
        r = {**base, "sample_id": i, "throttle": 0.1 * i + 1e-17, "converged": i % 2 == 0,
             "fail_reason": None if i % 2 == 0 else f"failed {i}", "alpha_rad": math.nan if i == 3 else 0.1}
        if i != 2:  # one row (a trim that raised) without the per-engine and parameter columns
            r.update({"engine0_rpm": 2000.0 + i, "param:maraal/aero/CD0": 0.03 + i * 1e-9})
        rows.append(r)
    rows[4]["aileron_rad"] = None  # a null in a float column stays a null
    return rows


def _reference_frame(rows):
    """The row-wise construction the columns replace (the code before this change)."""
    engines = ds.engine_columns({c for r in rows for c in r})
    params = ds.param_columns(c for r in rows for c in r)
    schema = {**ds.schema_dtypes(), **{c: pl.Float64 for c in engines + params}}
    return pl.DataFrame({c: [r.get(c, float("nan")) for r in rows] for c in schema}, schema=schema)


def test_columns_make_the_frame_the_rows_made():
    rows = _rows()
    cols = ds.columns_from_rows(rows)
    assert isinstance(cols["throttle"], np.ndarray) and isinstance(cols["aileron_rad"], list)
    got, ref = ds.frame_from_columns(cols), _reference_frame(rows)
    assert got.schema == ref.schema and got.equals(ref, null_equal=True)
    assert got["engine0_rpm"][2] is not None and math.isnan(got["engine0_rpm"][2])
    assert got["aileron_rad"].null_count() == 1
    # the check of the check: one ulp in one value is seen
    rows[1]["throttle"] = float(np.nextafter(rows[1]["throttle"], 1.0))
    assert not ds.frame_from_rows(rows).equals(ref, null_equal=True)


def test_a_row_missing_a_schema_column_is_named():
    rows = _rows()
    del rows[0]["theta_rad"]
    with pytest.raises(ValueError, match="theta_rad"):
        ds.columns_from_rows(rows)


# ------------------------------------------------------------------ one worker, this process
N, SEED = 100, 23
#: another fidelity, the other method, other specs: JSBSim work the process does first
OTHER_WORK = """
from wind_factory.factory.sampling import SamplingConfig, sample_specs
from wind_factory.trim import make_solver
for fidelity, method in (("paper", "jsbsim"), ("full", "root"), ("full", "jsbsim")):
    make_solver(backend="jsbsim", fidelity=fidelity, method=method).solve_many(
        sample_specs(SamplingConfig(), 99, range(25)))
"""


def _env():
    env = {k: v for k, v in os.environ.items() if k not in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS")}
    env["PYTHONPATH"] = os.pathsep.join([str(REPO_ROOT), env.get("PYTHONPATH", "")])
    return env


def _cli(out: Path, workers: int, method: str, chunk: int) -> str:
    r = subprocess.run([sys.executable, str(SCRIPT), "--samples", str(N), "--seed", str(SEED),
                        "--workers", str(workers), "--method", method, "--chunk-size", str(chunk),
                        "--batch-size", "7", "--no-progress", "--out", str(out)],
                       capture_output=True, text=True, timeout=300, env=_env(), cwd=out.parent)
    assert r.returncode == 0, r.stderr
    return r.stdout


def _after_other_work(out: Path, method: str) -> None:
    code = OTHER_WORK + f"""
from wind_factory.factory import BuildConfig, build_dataset
from wind_factory.runner import InProcessRunner
build_dataset(BuildConfig(samples={N}, seed={SEED}, workers=1, method={method!r}, chunk_size=30,
                          batch_size=7), {str(out)!r}, progress=False, runner=InProcessRunner())
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                       env=_env(), cwd=out.parent)
    assert r.returncode == 0, r.stderr


@pytest.mark.slow
@pytest.mark.parametrize("method", ["root", "jsbsim"])
def test_one_worker_in_this_process_equals_a_pool_bit_for_bit(tmp_path, method):
    """JSBSim at the full level, every column but solve_time_s exactly (NaN equal to NaN,
    fail reasons included); chunking differs (100 in one chunk / 30 / 20 a chunk), so a
    solver's history within a build cannot hide either."""
    one = _cli(tmp_path / "one.parquet", 1, method, N)
    assert "on 1 worker (this process)" in one
    assert "worker process(es)" in _cli(tmp_path / "pool.parquet", 2, method, 20)
    _after_other_work(tmp_path / "after.parquet", method)
    ref = ds.comparable(ds.read_dataset(tmp_path / "pool.parquet"))
    assert ref.height == N and ref["converged"].mean() > 0.8   # real trims
    for name in ("one", "after"):
        got = ds.comparable(ds.read_dataset(tmp_path / f"{name}.parquet"))
        assert got.equals(ref), name
    # the check of the check: one ulp in one control is seen
    i = int(np.flatnonzero(ref["converged"].to_numpy())[0])
    bumped = ref.with_columns(pl.Series("throttle", [float(np.nextafter(v, 2.0)) if k == i else v
                                                     for k, v in enumerate(ref["throttle"])]))
    assert not bumped.equals(ref)
