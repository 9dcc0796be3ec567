"""Bit-identical means bit-identical (issue 10, item 11): a JSBSim dataset is the same, value
for value, whatever the number of workers, for an undisturbed repeat and after a worker was
killed, for both JSBSim methods at both fidelity levels.

Why these sizes: the leak this guards against (the IC wind's round-off random-walking over
every case a reused FGFDMExec had seen, `wind_factory.jsbsim.state.load_canonical_ic`) moved
about 1 trim in 50 by an ulp or more once a worker had solved a few thousand trims; with 250
trims a chunk a user's 4,000-sample build showed it only in its last chunks. So every build
here is 4,000 samples in chunks of 250 (16 chunks, 8 a worker), the paper's default envelope,
and every column but solve_time_s is compared exactly (NaN equal to NaN). On the code before
the fix the root-finder's datasets differed in 40-300 values (workers 1 vs 2, repeats).
Each case's 2-worker build is compared with its one-worker build (a rerun in which every
chunk has a longer history) and, for the root-finder, with an undisturbed repeat of it; the
JSBSim-trim method's rerun is its one-worker build (`builds` says why that covers a repeat).

Run: .venv/bin/python -m pytest tests/test_factory_determinism.py -q   (~3 min on 2 cores)
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import polars as pl
import pytest

from wind_factory import dataset as ds
from wind_factory.factory import BuildConfig, build_dataset

pytestmark = pytest.mark.slow  # 11 JSBSim builds of 4,000 trims

SAMPLES = 4000
CHUNK = 250
SEED = 31
KILL_CHUNK = 13          # late: the redoing worker starts fresh where the others have history


def _build(path, *, workers, method, fidelity, kill_chunk=None):
    with pytest.MonkeyPatch.context() as mp:
        if kill_chunk is not None:            # the factory's fault hook: a worker SIGKILLs itself
            mp.setenv("WIND_FACTORY_FAULT_KILL_CHUNK", str(kill_chunk))
            mp.setenv("WIND_FACTORY_FAULT_MARKER", str(path) + ".fired")
        rep = build_dataset(BuildConfig(samples=SAMPLES, seed=SEED, workers=workers, backend="jsbsim",
                                        fidelity=fidelity, method=method, chunk_size=CHUNK),
                            path, progress=False)
    if kill_chunk is not None:
        assert os.path.exists(str(path) + ".fired") and rep.worker_restarts == 1
    return ds.read_dataset(rep.out)


def differing_values(a: pl.DataFrame, b: pl.DataFrame) -> dict[str, int]:
    """Per column (all but the timing columns), how many values differ; floats compared
    exactly, NaN equal to NaN."""
    a, b = ds.comparable(a), ds.comparable(b)
    assert a.columns == b.columns and a.height == b.height
    out = {}
    for c in a.columns:
        x, y = a[c], b[c]
        if x.dtype.is_float():
            xa, ya = x.to_numpy(), y.to_numpy()
            same = (xa == ya) | (np.isnan(xa) & np.isnan(ya))
        else:
            same = np.array([p == q for p, q in zip(x.to_list(), y.to_list(), strict=True)])
        if (~same).any():
            out[c] = int((~same).sum())
    return out


CASES = [("root", "paper"), ("root", "full"), ("jsbsim", "paper"), ("jsbsim", "full")]
KILLED_CASE = ("root", "paper")     # the user's case (issue 10)
REPEATED = ("root",)                # methods with an undisturbed repeat of the 2-worker build


def _case(item) -> tuple[str, str] | None:
    """The case (method, fidelity) a collected test of this module runs on."""
    spec = getattr(item, "callspec", None)
    return None if spec is None else spec.params.get("builds")


@pytest.fixture(scope="module")
def one_worker_builds(request, tmp_path_factory):
    """The one-worker build of every case this run selected, run beside the module's 2-worker
    builds, and the killed-worker build (run first, alone: its fault hook is an environment
    variable, which the workers of any build started meanwhile would inherit).

    Two threads solve the one-worker builds, the cheap root-finder ones first: each alone
    keeps one core busy and holds the two 2-worker builds of its case waiting at the end;
    two of them beside a 2-worker build keep both cores busy for the whole module (4 worker
    processes share 2 cores). Each worker is its own process with its own solver, and which
    process runs when is exactly what the dataset must not depend on (what this module checks)."""
    selected = {_case(i) for i in request.session.items if i.module is request.module} - {None}
    d = tmp_path_factory.mktemp("det_one_worker")
    method, fidelity = KILLED_CASE
    killed = (_build(d / "k.parquet", workers=2, kill_chunk=KILL_CHUNK, method=method, fidelity=fidelity)
              if KILLED_CASE in selected else None)
    with ThreadPoolExecutor(max_workers=2) as beside:
        yield killed, {(m, f): beside.submit(_build, d / f"w1_{m}_{f}.parquet", workers=1, method=m,
                                             fidelity=f) for m, f in CASES if (m, f) in selected}


@pytest.fixture(scope="module", params=CASES, ids=lambda p: f"{p[0]}-{p[1]}")
def builds(request, one_worker_builds, tmp_path_factory):
    """The 2-worker build each comparison is against, an undisturbed repeat of it (the
    root-finder), the one-worker build and (the user's case) the killed-worker build.

    The JSBSim-trim method has no repeat: its one-worker build is itself an undisturbed
    rerun, each chunk solved after a longer history and in another process, so whatever can
    move a rerun's values (which worker runs a chunk, process timing, addresses, a state a
    reused FDM carries over) acts between it and the 2-worker build too. The repeat's
    comparison at the same history (~2,000 trims a worker) stays for the root-finder, at
    both levels; the one-worker builds (up to 3,750 trims of history) for all four cases."""
    method, fidelity = request.param
    killed, one = one_worker_builds
    d = tmp_path_factory.mktemp(f"det_{method}_{fidelity}")
    kw = dict(method=method, fidelity=fidelity)
    out = {"two": _build(d / "w2.parquet", workers=2, **kw)}
    if method in REPEATED:
        out["repeat"] = _build(d / "w2b.parquet", workers=2, **kw)
    out["one"] = one[request.param].result()
    if request.param == KILLED_CASE:
        out["killed"] = killed
    return out


def test_same_dataset_for_any_worker_count_repeat_and_killed_worker(builds):
    ref = builds["two"]
    assert ref.height == SAMPLES and ref["sample_id"].to_list() == list(range(SAMPLES))
    assert 0.8 < ref["converged"].mean() <= 1.0          # real trims, not all failures
    for name, other in builds.items():
        assert differing_values(ref, other) == {}, name


def test_the_comparison_sees_one_ulp(builds):
    """The check of the check: one control off by one ulp is counted."""
    ref = builds["two"]
    i = int(np.flatnonzero(ref["converged"].to_numpy())[0])
    bumped = ref.with_columns(pl.when(pl.col("sample_id") == ref["sample_id"][i])
                              .then(pl.col("throttle").map_elements(lambda v: float(np.nextafter(v, 2.0)),
                                                                    return_dtype=pl.Float64))
                              .otherwise(pl.col("throttle")).alias("throttle"))
    assert differing_values(ref, bumped) == {"throttle": 1}
