"""The factory's machinery with the deterministic fake solver (tests/test_factory_fakes.py)."""

import json
import math
from dataclasses import replace

import polars as pl
import pytest
import test_factory_fakes as fakes

from wind_factory import dataset as ds
from wind_factory.factory import (
    BuildConfig,
    BuildFailed,
    FactoryError,
    SamplingConfig,
    build_dataset,
    default_output_path,
    parts_dir_for,
)
from wind_factory.factory.aircraft import REPO_ROOT, resolve_aircraft
from wind_factory.factory.work import ChunkJob, solve_rows
from wind_factory.runner import InProcessRunner

N = 60
CONFIG = BuildConfig(samples=N, chunk_size=7, batch_size=3, aircraft="maraal", backend="fake",
                     fidelity="full", solver_factory=fakes.make_fake_solver)


def _build(path, *, resume=False, overwrite=False, runner=None, **config):
    return build_dataset(replace(CONFIG, **config), path, resume=resume, overwrite=overwrite,
                         progress=False, runner=runner)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The undisturbed 2-worker dataset."""
    p = tmp_path_factory.mktemp("ref") / "ref.parquet"
    rep = _build(p, workers=2)
    return p, rep, ds.read_dataset(p)


def test_dataset_is_complete_and_matches_a_serial_solve(reference):
    p, rep, df = reference
    assert df.height == N and df["sample_id"].to_list() == list(range(N))
    assert dict(df.schema) == ds.SCHEMA
    assert not parts_dir_for(p).exists()
    assert sorted(x.name for x in p.parent.iterdir()) == ["ref.parquet"]
    # the same rows, solved in this process in one go
    job = ChunkJob(solver_factory=None, solver_kwargs={}, sampling=SamplingConfig(), seed=0,
                   samples=N, chunk_size=N, batch_size=N, aircraft="maraal", backend="fake",
                   fidelity="full")
    serial = ds.frame_from_rows(solve_rows(fakes.FakeSolver(), job, list(range(N))))
    assert ds.comparable(df).equals(ds.comparable(serial))
    assert set(df["aircraft"]) == {"maraal"} and set(df["backend"]) == {"fake"}
    assert set(df["lateral_mode"]) == {"sideslip"} and set(df["method"]) == {"fake"}


def test_failed_trims_are_kept_with_reason(reference):
    _, rep, df = reference
    wh = (df["wind_n_mps"] ** 2 + df["wind_e_mps"] ** 2).sqrt()
    assert df.filter(wh > 8)["converged"].sum() == 0 and (wh > 8).sum() > 0
    assert df.filter(wh <= 8)["converged"].all()
    failed = df.filter(~pl.col("converged"))
    assert set(failed["fail_reason"]) == {"fake: horizontal wind too strong"}
    assert failed["residual_max"].to_list() == [math.inf] * failed.height
    assert df.filter(pl.col("converged"))["fail_reason"].null_count() == df["converged"].sum()
    assert rep.converged == df["converged"].sum() and rep.samples == N
    bins = rep.wind_bins()
    assert sum(b.n for b in bins) == N and len(bins) == 5
    assert [b.lo_mps for b in bins] == [0, 2, 4, 6, 8]
    assert bins[4].converged_fraction == 0.0 and bins[0].converged_fraction == 1.0
    assert [b.n for b in bins] == [int(((wh >= lo) & (wh < lo + 2)).sum()) for lo in (0, 2, 4, 6, 8)]
    assert [b.lo_mps for b in rep.wind_bins(5.0)] == [0, 5]
    s = rep.summary()
    assert "trims/s" in s and "converged" in s and str(rep.out) in s and "[  8.0,  10.0)" in s
    assert "[  5.0,  10.0)" in rep.summary(5.0)


def test_metadata(reference):
    p, rep, _ = reference
    m = ds.read_metadata(p)
    assert m["seed"] == 0 and m["samples"] == N and m["backend"] == "fake"
    assert m["fidelity"] == "full" and m["lateral_mode"] == "sideslip"
    assert m["sampling"] == SamplingConfig().to_dict()
    assert m["aircraft"]["name"] == "maraal"
    assert m["aircraft"]["xml_sha256"] == resolve_aircraft("maraal").sha256
    for k in ("wind_factory", "jsbsim", "numpy", "scipy", "polars"):
        assert m["versions"][k]
    assert "git_commit" in m and "created_utc" in m and m["method"] == "fake"
    text = json.dumps(m)
    assert str(REPO_ROOT) not in text and str(p.parent) not in text  # no developer paths
    assert m == rep.metadata


def test_one_worker_equals_two_workers(reference, tmp_path):
    _, _, ref = reference
    df = ds.read_dataset(_build(tmp_path / "w1.parquet", workers=1).out)
    assert ds.comparable(df).equals(ds.comparable(ref))


@pytest.mark.slow
def test_chunk_scoped_solver_makes_a_leaky_solver_reproducible(tmp_path):
    kw = dict(solver_factory=fakes.make_leaky_solver, samples=40, chunk_size=5)
    a = ds.read_dataset(_build(tmp_path / "a.parquet", workers=1, **kw).out)
    c = ds.read_dataset(_build(tmp_path / "c.parquet", workers=1, solver_scope="chunk", **kw).out)
    d = ds.read_dataset(_build(tmp_path / "d.parquet", workers=2, solver_scope="chunk", **kw).out)
    # reused, the leaky solver's later chunks carry its history; fresh per chunk they do not
    assert a["elevator_rad"][:5].equals(c["elevator_rad"][:5])
    assert not a["elevator_rad"][5:].equals(c["elevator_rad"][5:])
    assert ds.comparable(c).equals(ds.comparable(d))
    assert ds.read_metadata(tmp_path / "d.parquet")["solver_scope"] == "chunk"


def test_spec_columns_do_not_depend_on_chunking(reference, tmp_path):
    _, _, ref = reference
    df = ds.read_dataset(_build(tmp_path / "c.parquet", workers=2, chunk_size=25, batch_size=25).out)
    assert ds.comparable(df).equals(ds.comparable(ref))


@pytest.mark.slow
def test_killed_worker_chunk_is_redone(reference, tmp_path, monkeypatch):
    _, _, ref = reference
    monkeypatch.setenv("WIND_FACTORY_FAULT_KILL_CHUNK", "3")
    monkeypatch.setenv("WIND_FACTORY_FAULT_MARKER", str(tmp_path / "fired"))
    rep = _build(tmp_path / "k.parquet", workers=2)
    assert (tmp_path / "fired").exists()  # the fault did fire
    assert rep.worker_restarts == 1
    df = ds.read_dataset(rep.out)
    assert ds.comparable(df).equals(ds.comparable(ref))


def test_interrupted_build_resumes_to_the_same_dataset(reference, tmp_path, monkeypatch):
    _, _, ref = reference
    out = tmp_path / "r.parquet"
    monkeypatch.setenv("WF_FAKE_INTERRUPT_AT_CALL", "30")  # in chunk 4 of the only worker
    with pytest.raises(KeyboardInterrupt):
        _build(out, workers=1)
    parts = parts_dir_for(out)
    assert not out.exists()
    # chunks 0-3 came back before the interrupt, chunk 4 did not; the worker goes on with the
    # chunks queued for it until it is stopped, and what came back by then is kept too
    names = sorted(x.name for x in parts.iterdir() if x.name.startswith("part-"))
    kept = [int(n[5:11]) for n in names]
    assert {0, 1, 2, 3} <= set(kept) and 4 not in kept, names
    with pytest.raises(FactoryError, match="--resume"):
        _build(out, workers=2)  # parts present: neither resume nor overwrite
    with pytest.raises(FactoryError, match="different config.*seed"):
        _build(out, workers=2, seed=1, resume=True)
    monkeypatch.delenv("WF_FAKE_INTERRUPT_AT_CALL")
    rep = _build(out, workers=2, resume=True)
    assert rep.reused_chunks == len(kept)
    assert rep.solved_this_run == N - sum(min(7, N - 7 * c) for c in kept)
    df = ds.read_dataset(out)
    assert ds.comparable(df).equals(ds.comparable(ref))
    assert not parts.exists()


def test_existing_output_needs_overwrite(reference, tmp_path):
    out = tmp_path / "o.parquet"
    out.write_bytes(b"precious")
    with pytest.raises(FactoryError, match="exists.*--overwrite"):
        _build(out, workers=1)
    assert out.read_bytes() == b"precious" and not parts_dir_for(out).exists()
    _build(out, workers=1, overwrite=True, samples=10)
    assert ds.read_dataset(out).height == 10


def test_solver_exceptions_become_failed_rows(tmp_path):
    rep = _build(tmp_path / "e.parquet", workers=2, solver_factory=fakes.make_raising_solver)
    df = ds.read_dataset(rep.out)
    wh = (df["wind_n_mps"] ** 2 + df["wind_e_mps"] ** 2).sqrt()
    bad = df.filter(wh > 9)
    assert bad.height > 0 and not bad["converged"].any()
    assert all(r.startswith("exception: RuntimeError: fake: blew up") for r in bad["fail_reason"])
    assert df.height == N


def test_a_solver_breaking_the_contract_fails_the_build_keeping_parts(tmp_path):
    out = tmp_path / "c.parquet"
    with pytest.raises(BuildFailed, match="failed in a worker: RuntimeError: solver returned a result"):
        _build(out, workers=1, solver_factory=fakes.make_order_breaking_solver)
    assert not out.exists() and (parts_dir_for(out) / "manifest.json").exists()


def test_zero_arg_factory_and_more_workers_than_chunks(tmp_path):
    rep = _build(tmp_path / "z.parquet", workers=2, samples=5, solver_factory=fakes.make_fake_zero_arg)
    df = ds.read_dataset(rep.out)
    assert df.height == 5 and set(df["method"]) == {"fake0"}
    assert ds.read_metadata(rep.out)["method"] == "fake0"


@pytest.mark.slow
def test_workers_that_cannot_build_a_solver_fail_the_build(tmp_path):
    out = tmp_path / "b.parquet"
    with pytest.raises(BuildFailed, match="workers died"):  # 2 workers: a pool (of 1 for 1 chunk)
        _build(out, workers=2, samples=7, solver_factory=fakes.make_broken_in_worker)
    assert not out.exists() and parts_dir_for(out).exists()


def test_the_in_process_runner_solves_here_as_a_pool_does(reference, tmp_path):
    """InProcessRunner, when passed: no process spawned (a solver that cannot build in a child
    builds here), the same rows as the 2-process pool's; a solver that cannot build fails."""
    _, _, ref = reference
    rep = _build(tmp_path / "w1.parquet", workers=1, solver_factory=fakes.make_broken_in_worker,
                 runner=InProcessRunner())
    assert rep.where == "1 worker (this process)" and rep.worker_restarts == 0
    assert ds.comparable(ds.read_dataset(rep.out)).equals(ds.comparable(ref))
    out = tmp_path / "b.parquet"
    with pytest.raises(BuildFailed, match="the solver does not build: RuntimeError: fake: second"):
        _build(out, workers=1, solver_factory=fakes.make_probe_only_solver, runner=InProcessRunner())
    assert not out.exists() and parts_dir_for(out).exists()


@pytest.mark.parametrize("kw, msg", [
    (dict(samples=0), "samples"), (dict(workers=0), "workers"), (dict(chunk_size=-1), "chunk_size"),
    (dict(seed=-1), "seed"), (dict(solver_scope="process"), "solver_scope"),
    (dict(aircraft="nope_plane"), "unknown aircraft"),
    (dict(solver_factory=fakes.make_unloadable), "JSBSim could not load"),
    (dict(solver_factory=lambda **kw: fakes.FakeSolver()), "pickled"),
])
def test_bad_input_writes_nothing(tmp_path, kw, msg):
    out = tmp_path / "sub" / "x.parquet"
    with pytest.raises(FactoryError, match=msg):
        _build(out, **{"workers": 1, **kw})
    assert not (tmp_path / "sub").exists()


def test_default_output_path():
    assert str(default_output_path("maraal", "jsbsim", "full", "sideslip", 0)) == \
        "data/maraal_jsbsim_full_sideslip_s0.parquet"
    assert default_output_path("maraal", "inhouse", "paper", "crab", 3, 100).name == \
        "maraal_inhouse_paper_crab_s3_n100.parquet"
