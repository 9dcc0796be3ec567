"""Flights on the factory's runners (issue 14 item 1 for ``simulate_flight.py --flights N``):
the process pool and Dask (a LocalCluster, and a real ``dask scheduler`` + ``dask worker``
pair started here on 127.0.0.1, stopped by a finalizer: `dask_cluster`).

The reference is one worker in this process: flight k depends only on the seed and k, so
any runner and worker count must write the same bytes; a flight lost, doubled, swapped,
flown with another config or another noise draw on a worker shows as a difference. The
flights are short (3 of 6 s: ~0.1 s of CPU each) and carry light turbulence, typical noise,
a random wind and mission rotation, so that every per-flight seed is exercised.

Killed workers: the runners' fault hook (``WIND_FACTORY_FAULT_KILL_CHUNK=K``) makes the
worker flying flight K SIGKILL its own process half-way through it (at 150 of its 300 log
samples), once; on the pair that is a real `dask worker` process that its nanny restarts.
"""

import time

import pytest
from dask_cluster import Processes, free_port, start_pair

from wind_factory.flight import cli
from wind_factory.flight import log as flog
from wind_factory.flight.fleet import FlightJob, Randomize, flight_config, fly_many, fly_to
from wind_factory.flight.mission import build_mission
from wind_factory.flight.simulate import FlightConfig
from wind_factory.runner.dask_runner import DaskRunner

LEG = {"track_deg": 0, "airspeed_mps": 25, "altitude_m": 150, "duration_s": 6}
BASE = FlightConfig(mission=build_mission([LEG], name="m"), turbulence="light", noise="typical", seed=3)
RND = Randomize(wind_h_max_mps=6.0, wind_v_max_mps=0.5, rotate_mission=True)
CONFIGS = [flight_config(BASE, k, RND) for k in range(3)]
KILLED = 1  # the flight during which the pair's fault hook kills its worker


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The three flights flown one after the other in this process: their bytes."""
    paths = fly_many(CONFIGS, tmp_path_factory.mktemp("ref"), workers=1)
    for k, p in enumerate(paths):
        df = flog.read_log(p)
        assert df.height == 300 and df["flight_id"].unique().to_list() == [k]  # real logs
    return [p.read_bytes() for p in paths]


@pytest.fixture(scope="module")
def faulty_pair(request, tmp_path_factory):
    """A scheduler + 2 workers whose fault hook kills the worker that flies flight KILLED,
    once (the marker file records that it fired): (address, marker)."""
    d = tmp_path_factory.mktemp("flight_pair")
    procs = Processes()
    request.addfinalizer(procs.stop)
    marker = d / "fired"
    return (start_pair(procs, d, WIND_FACTORY_FAULT_KILL_CHUNK=KILLED, WIND_FACTORY_FAULT_MARKER=marker),
            marker)


def _bytes(paths):
    return [p.read_bytes() for p in paths]


@pytest.mark.slow
def test_two_processes_and_a_killed_one_write_the_same_files(reference, tmp_path, monkeypatch):
    assert _bytes(fly_many(CONFIGS, tmp_path / "w2", workers=2)) == reference
    monkeypatch.setenv("WIND_FACTORY_FAULT_KILL_CHUNK", "2")
    monkeypatch.setenv("WIND_FACTORY_FAULT_MARKER", str(tmp_path / "fired"))
    rep = fly_to(CONFIGS, {c.flight_id: tmp_path / "kill" / f"{c.flight_id}.parquet" for c in CONFIGS},
                 workers=2)
    assert (tmp_path / "fired").exists()  # the worker did die in flight 2
    assert rep.restarts == 1 and _bytes(rep.paths) == reference


@pytest.mark.slow
def test_a_localcluster_writes_the_same_files(reference, tmp_path):
    with DaskRunner(workers=2) as eng:
        rep = fly_to(CONFIGS, {c.flight_id: tmp_path / f"{c.flight_id}.parquet" for c in CONFIGS}, runner=eng)
        assert "LocalCluster" in rep.where
    assert rep.restarts == 0 and _bytes(rep.paths) == reference


@pytest.mark.slow
def test_the_command_line_on_a_scheduler_pair_with_a_killed_worker(reference, faulty_pair, tmp_path, capsys):
    """The README's cluster example: same files as one worker here, though the worker flying
    flight 1 was SIGKILLed half-way through it (the scheduler gave the flight to another)."""
    address, marker = faulty_pair
    ref_cli, out = tmp_path / "one", tmp_path / "pair"
    common = ["--mission", str(_mission_file(tmp_path)), "--turbulence", "light", "--noise", "typical",
              "--seed", "3", "--wind-random", "6", "0.5", "--rotate-mission", "--flights", "3",
              "--no-progress"]
    assert cli.main(common + ["--out", str(ref_cli)]) == 0
    assert _bytes(sorted(ref_cli.glob("*.parquet"))) == reference  # the CLI flies CONFIGS (mission m.toml)
    capsys.readouterr()
    assert cli.main(common + ["--runner", "dask", "--dask-address", address, "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert marker.exists(), "the fault hook did not fire in the pair's worker"
    assert "1 flown again after a lost worker" in printed and address in printed
    assert _bytes(sorted(out.glob("*.parquet"))) == reference


def _mission_file(tmp_path):
    p = tmp_path / "m.toml"
    p.write_text("[[leg]]\n" + "".join(f"{k} = {v}\n" for k, v in LEG.items()))
    return p


@pytest.mark.slow
def test_unreachable_scheduler_is_one_line_exit_2_nothing_written(tmp_path, capsys):
    nobody = f"tcp://127.0.0.1:{free_port()}"
    for flights, out in (("2", tmp_path / "sub" / "many"), ("1", tmp_path / "sub" / "one.parquet")):
        t0 = time.monotonic()
        assert cli.main(["--mission", str(_mission_file(tmp_path)), "--flights", flights, "--runner", "dask",
                         "--dask-address", nobody, "--dask-timeout", "1", "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and f"--dask-address: no Dask scheduler answered at {nobody}" in err, err
        assert time.monotonic() - t0 < 30  # the connect timeout bounds it
        assert not (tmp_path / "sub").exists()
    for extra, msg in ((["--dask-address", nobody], "--dask-address: needs --runner dask"),
                       (["--runner", "dask", "--dask-address", "127.0.0.1:8786"], "expected tcp://HOST:PORT")):
        with pytest.raises(SystemExit) as e:
            cli.main(["--mission", str(_mission_file(tmp_path)), "--flights", "2", *extra,
                      "--out", str(tmp_path / "sub")])
        err = capsys.readouterr().err
        assert e.value.code == 2 and err.count("\n") == 1 and msg in err, err
        assert not (tmp_path / "sub").exists()


def test_a_flight_job_is_a_task_per_flight():
    job = FlightJob(tuple(CONFIGS))
    assert [job.task_size(k) for k in range(3)] == [300, 300, 300]  # 6 s at 50 Hz
    assert set(job.worker_fingerprint()) == {"aircraft file sha256 (maraal)"}
    with pytest.raises(ValueError, match="share a flight_id"):
        FlightJob((CONFIGS[0], CONFIGS[0]))
