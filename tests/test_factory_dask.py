"""The Dask runner on localhost: a LocalCluster, and a real ``dask scheduler`` + ``dask worker
--nworkers 2 --nthreads 1`` pair started by the tests as subprocesses (the README's cluster
example). Every process a test starts is in its own process group, stopped by a finalizer
(SIGTERM, then SIGKILL after 10 s) whatever the outcome; every wait has a timeout.

The reference for "the same data" is the multiprocessing build of the same config: the
runners share no code but the chunk's solve, so a chunk lost, doubled, reordered or solved
with other inputs on a worker shows as a difference (values compared exactly, solve_time_s
aside: `dataset.comparable`).
"""

import os
import signal
import sys
import threading
import time
from dataclasses import replace

import pytest
import test_factory_fakes as fakes
from dask_cluster import STARTUP_S, Processes, free_port, start_pair

from wind_factory import dataset as ds
from wind_factory.factory import BuildConfig, BuildFailed, FactoryError, build_dataset, cli, parts_dir_for
from wind_factory.factory.aircraft import REPO_ROOT
from wind_factory.runner.dask_runner import DaskRunner, WorkerMismatch, _JobPlugin
from wind_factory.runner.seam import code_fingerprint

N = 42
FAKE = BuildConfig(samples=N, chunk_size=7, batch_size=3, backend="fake", fidelity="full",
                   solver_factory=fakes.make_fake_solver)
INHOUSE = BuildConfig(samples=40, chunk_size=10, backend="inhouse")


@pytest.fixture
def processes(request):
    procs = Processes()
    request.addfinalizer(procs.stop)
    return procs


@pytest.fixture(scope="module")
def dask_pair(request, tmp_path_factory):
    """`dask scheduler --port P` and `dask worker tcp://127.0.0.1:P --nworkers 2 --nthreads 1`
    (tests/ on the workers' path for the fake solvers): the scheduler's address."""
    procs = Processes()
    request.addfinalizer(procs.stop)
    return start_pair(procs, tmp_path_factory.mktemp("dask_pair"))


def _build(config, out, **kw):
    return build_dataset(config, out, progress=False, **kw)


def _same(a, b) -> bool:
    return ds.comparable(ds.read_dataset(a)).equals(ds.comparable(ds.read_dataset(b)))


@pytest.fixture(scope="module")
def fake_reference(tmp_path_factory):
    """The multiprocessing build of FAKE (2 workers)."""
    return _build(FAKE, tmp_path_factory.mktemp("ref") / "fake.parquet").out


@pytest.mark.slow
def test_inhouse_multiprocessing_localcluster_and_scheduler_pair_give_one_dataset(dask_pair,
                                                                                  tmp_path):
    mp = _build(INHOUSE, tmp_path / "mp.parquet")
    local = _build(replace(INHOUSE, runner="dask", workers=2), tmp_path / "local.parquet")
    pair = _build(replace(INHOUSE, runner="dask", dask_address=dask_pair), tmp_path / "pair.parquet")
    assert ds.read_dataset(mp.out).height == 40
    assert ds.read_dataset(mp.out)["converged"].sum() >= 30  # real trims, not empty rows
    assert _same(mp.out, local.out) and _same(mp.out, pair.out)
    assert (local.runner, local.workers, pair.runner, pair.workers) == ("dask", 2, "dask", 2)
    assert "LocalCluster" in local.summary() and dask_pair in pair.summary()
    # the metadata differ only in the creation time (the runner is not part of the data)
    strip = lambda m: {k: v for k, v in m.items() if k != "created_utc"}  # noqa: E731
    assert strip(ds.read_metadata(mp.out)) == strip(ds.read_metadata(pair.out))


@pytest.mark.slow
def test_jsbsim_on_the_scheduler_pair_equals_multiprocessing(dask_pair, tmp_path):
    """JSBSim (the default backend) on remote workers: each finds the aircraft itself. The
    default solver scope, one solver reused per worker: every trim starts from the canonical
    initial condition (issue 10 item 11), so which chunks a worker ran before does not show,
    and the rows equal the process pool's bit for bit (6-sample chunks on 2 workers of each
    runner: the chunk-to-worker assignment differs between them)."""
    cfg = BuildConfig(samples=24, chunk_size=6, batch_size=6, backend="jsbsim", fidelity="full")
    mp = _build(cfg, tmp_path / "mp.parquet")
    pair = _build(replace(cfg, runner="dask", dask_address=dask_pair), tmp_path / "pair.parquet")
    assert _same(mp.out, pair.out)
    assert ds.read_dataset(pair.out)["converged"].sum() >= 18


@pytest.mark.slow
def test_worker_killed_by_the_fault_hook_on_a_localcluster(fake_reference, tmp_path, monkeypatch):
    """The Dask runner counts the chunks that ran again: chunk 3, and any chunk the killed
    worker had finished whose result the client had not fetched yet (it lived in that
    worker's memory), so 1 or more (2 seen once in a loaded suite run); the data are the same."""
    monkeypatch.setenv("WIND_FACTORY_FAULT_KILL_CHUNK", "3")
    monkeypatch.setenv("WIND_FACTORY_FAULT_MARKER", str(tmp_path / "fired"))
    rep = _build(replace(FAKE, runner="dask", workers=2), tmp_path / "k.parquet")
    assert (tmp_path / "fired").exists()  # the worker did kill itself in chunk 3
    assert rep.worker_restarts >= 1
    assert _same(rep.out, fake_reference)


@pytest.mark.slow
def test_worker_process_killed_by_the_test_mid_build(dask_pair, tmp_path):
    """A `dask worker` process SIGKILLed while it runs a chunk: the scheduler gives the chunk
    to another worker (the nanny restarts the dead one); nothing lost or doubled."""
    from distributed import Client
    cfg = replace(FAKE, samples=28, solver_factory=fakes.make_slower_fake_solver)  # ~2 s a chunk
    ref = _build(replace(cfg, solver_factory=fakes.make_fake_solver), tmp_path / "ref.parquet")
    out = tmp_path / "kill.parquet"
    box: dict = {}

    def run():
        try:
            box["report"] = _build(replace(cfg, runner="dask", dask_address=dask_pair), out)
        except BaseException as e:  # noqa: BLE001 - handed to the test thread
            box["error"] = e

    t = threading.Thread(target=run, daemon=True)
    t.start()
    killed = None
    with Client(dask_pair, timeout=30, set_as_default=False) as c:
        pids = c.run(os.getpid)
        deadline = time.monotonic() + 60
        while killed is None and time.monotonic() < deadline and t.is_alive():
            busy = [w for w, stack in c.call_stack().items()
                    if any(str(k).startswith("wind-factory-") for k in stack)]
            if busy:
                killed = busy[0]
                os.kill(pids[killed], signal.SIGKILL)
            time.sleep(0.05)
    assert killed is not None, "no worker was seen running a chunk"
    t.join(timeout=120)
    assert not t.is_alive(), "the build did not finish"
    assert "error" not in box, box.get("error")
    rep = box["report"]
    assert rep.worker_restarts >= 1  # the killed worker's chunk ran again
    assert _same(rep.out, ref.out)
    with Client(dask_pair, timeout=30, set_as_default=False) as c:  # the nanny restored it
        c.wait_for_workers(2, timeout=STARTUP_S)


@pytest.mark.slow
def test_a_chunk_that_raises_fails_the_build_keeping_parts(dask_pair, tmp_path):
    out = tmp_path / "c.parquet"
    with pytest.raises(BuildFailed, match="chunk 0 failed in a worker: RuntimeError: solver "
                                          "returned a result.*finished parts are kept"):
        _build(replace(FAKE, samples=7, runner="dask", dask_address=dask_pair,
                       solver_factory=fakes.make_order_breaking_solver), out)
    assert not out.exists() and (parts_dir_for(out) / "manifest.json").exists()
    with pytest.raises(BuildFailed, match="failed in a worker: RuntimeError: fake: no solver"):
        _build(replace(FAKE, samples=7, runner="dask", dask_address=dask_pair,
                       solver_factory=fakes.make_broken_in_worker), tmp_path / "b.parquet")


@pytest.mark.slow
def test_unreachable_or_empty_scheduler_is_one_line_exit_2_and_writes_nothing(tmp_path, capsys):
    from distributed import LocalCluster
    out = tmp_path / "sub" / "x.parquet"
    base = ["--samples", "14", "--no-progress", "--out", str(out), "--runner", "dask",
            "--solver-factory", "test_factory_fakes:make_fake_solver", "--dask-timeout", "1"]
    nobody = f"tcp://127.0.0.1:{free_port()}"
    with LocalCluster(n_workers=0, processes=False, protocol="tcp", host="127.0.0.1",
                      scheduler_port=0, dashboard_address=None,
                      scheduler_kwargs={"dashboard_address": "127.0.0.1:0"}) as empty:
        cases = [(["--dask-address", nobody], f"--dask-address: no Dask scheduler answered at {nobody}"),
                 (["--dask-address", empty.scheduler_address], "has no workers"),
                 (["--dask-address", "127.0.0.1:8786"], "expected tcp://HOST:PORT"),
                 (["--dask-address", "tcp://127.0.0.1:0"], "expected tcp://HOST:PORT"),
                 (["--dask-timeout", "0"], "--dask-timeout")]
        for extra, msg in cases:
            t0 = time.monotonic()
            assert cli.main(base + extra) == 2, extra
            err = capsys.readouterr().err
            assert err.count("\n") == 1 and msg in err, err
            assert time.monotonic() - t0 < 30  # the connect timeout bounds it
            assert not (tmp_path / "sub").exists()
    assert cli.main(["--samples", "14", "--dask-address", nobody, "--out", str(out)]) == 2
    assert "needs runner 'dask'" in capsys.readouterr().err


@pytest.mark.slow
def test_interrupted_dask_build_resumes_with_multiprocessing(tmp_path, processes):
    """The command line on a LocalCluster, SIGTERMed once some chunks are written: exit 143,
    finished parts kept, every process it started gone; --resume with the other runner
    finishes the same dataset."""
    cfg = replace(FAKE, backend="jsbsim")  # what the command line makes of --solver-factory
    ref = _build(cfg, tmp_path / "ref.parquet")
    out = tmp_path / "r.parquet"
    p = processes.start([sys.executable, REPO_ROOT / "scripts" / "build_dataset.py", "--samples", N,
                         "--chunk-size", 7, "--batch-size", 3, "--fidelity", "full",
                         "--solver-factory", "test_factory_fakes:make_fake_solver", "--runner", "dask",
                         "--workers", 2, "--no-progress", "--out", out],
                        tmp_path, tmp_path / "cli.log", WF_FAKE_DELAY_S="0.1")
    parts = parts_dir_for(out)
    deadline = time.monotonic() + STARTUP_S
    while time.monotonic() < deadline and p.poll() is None:
        if parts.is_dir() and any(x.name.startswith("part-") for x in parts.iterdir()):
            break
        time.sleep(0.05)
    assert p.poll() is None, (tmp_path / "cli.log").read_text()
    p.send_signal(signal.SIGTERM)
    assert p.wait(timeout=60) == 143, (tmp_path / "cli.log").read_text()
    deadline = time.monotonic() + 20
    while processes.group_alive(p) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not processes.group_alive(p), "the Dask workers outlived the interrupted build"
    assert "rerun with --resume" in (tmp_path / "cli.log").read_text()
    kept = sorted(x.name for x in parts.iterdir() if x.name.startswith("part-"))
    assert 1 <= len(kept) < N // 7 and not out.exists()
    rep = _build(cfg, out, resume=True)  # multiprocessing
    assert rep.reused_chunks == len(kept) and rep.solved_this_run == N - 7 * len(kept)
    assert _same(out, ref.out) and not parts.exists()


@pytest.mark.slow
def test_interrupted_multiprocessing_build_resumes_on_the_scheduler_pair(fake_reference, dask_pair,
                                                                         tmp_path, monkeypatch):
    out = tmp_path / "r.parquet"
    monkeypatch.setenv("WF_FAKE_INTERRUPT_AT_CALL", "30")  # in chunk 4 of the only worker
    with pytest.raises(KeyboardInterrupt):
        _build(replace(FAKE, workers=1), out)
    monkeypatch.delenv("WF_FAKE_INTERRUPT_AT_CALL")
    kept = [x for x in parts_dir_for(out).iterdir() if x.name.startswith("part-")]
    assert 4 <= len(kept) < N // 7
    with pytest.raises(FactoryError, match="different config"):
        _build(replace(FAKE, seed=1, runner="dask", dask_address=dask_pair), out, resume=True)
    rep = _build(replace(FAKE, runner="dask", dask_address=dask_pair), out, resume=True)
    assert rep.reused_chunks == len(kept) and rep.solved_this_run == N - 7 * len(kept)
    assert _same(out, fake_reference)


def test_a_worker_with_other_code_or_files_refuses_to_run(tmp_path):
    """The check a remote worker makes before building its solver (here in-process): any
    difference from what the client expects is named, with both values."""
    job = replace(FAKE, workers=1).resolve().job()
    have = {**code_fingerprint(), **job.worker_fingerprint()}
    assert set(have) == {"wind_factory source sha256", "jsbsim", "numpy", "scipy", "polars",
                         "aircraft file sha256"}
    ok = _JobPlugin(job, have, str(tmp_path), "t")
    assert isinstance(ok.state(), fakes.FakeSolver)
    bad = _JobPlugin(job, {**have, "numpy": "0.1", "aircraft file sha256": "ab12"}, str(tmp_path), "t")
    with pytest.raises(WorkerMismatch, match=r"aircraft file sha256 \(.* here, ab12 on the client\); "
                                             r"numpy \(.* here, 0.1 on the client\)"):
        bad.state()


def test_engine_settings_are_checked_and_do_not_change_the_config_hash():
    a = INHOUSE.resolve()
    b = replace(INHOUSE, runner="dask", dask_address="tcp://127.0.0.1:8786").resolve()
    assert a.config_hash == b.config_hash and a.manifest() == b.manifest()
    for kw, field in [(dict(runner="spark"), "runner"), (dict(dask_address="tcp://h:1"), "dask_address"),
                      (dict(runner="dask", dask_address="h:1"), "dask_address"),
                      (dict(runner="dask", dask_timeout_s=-1.0), "dask_timeout_s")]:
        with pytest.raises(FactoryError) as e:
            replace(INHOUSE, **kw)
        assert e.value.field == field
    assert isinstance(replace(INHOUSE, runner="dask").make_runner(), DaskRunner)
