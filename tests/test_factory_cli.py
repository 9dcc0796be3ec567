"""The command line: options, bad input (exit 2, one line, nothing written), SIGTERM + --resume."""

import hashlib
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from wind_factory import dataset as ds
from wind_factory.factory import cli
from wind_factory.factory.aircraft import REPO_ROOT

TESTS = Path(__file__).resolve().parent
FAKE = ["--solver-factory", "test_factory_fakes:make_fake_solver"]
PART = re.compile(r"^part-\d{6}\.parquet$")
SMALL = ["--samples", "40", "--chunk-size", "8", "--no-progress", *FAKE]


def _listing(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def _env(**extra):
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(TESTS), str(REPO_ROOT), env.get("PYTHONPATH", "")])
    env.update({k: str(v) for k, v in extra.items()})
    return env


def _cli(args, cwd, **env):
    return subprocess.run([sys.executable, str(REPO_ROOT / "scripts" / "build_dataset.py"), *args],
                          cwd=cwd, env=_env(**env), capture_output=True, text=True, timeout=120)


def test_help_documents_every_option_with_units_and_defaults(capsys):
    assert cli.main(["--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    for opt in ("--samples", "--workers", "--seed", "--backend", "--fidelity", "--aircraft",
                "--lateral", "--out", "--resume", "--overwrite", "--config", "--airspeed-range",
                "--altitude-range", "--gamma-range", "--wind-h-max", "--wind-v-max",
                "--track-mode", "--latitude", "--longitude", "--chunk-size"):
        assert opt in text
    for bit in ("(default 25000)", "(default 2)", "[m/s] (default 20 35)", "[m] (default 100 2000)",
                "(default -10 10)", "(default 10)", "(default 52.07", "(default jsbsim)",
                "(default: full for jsbsim; paper for inhouse", "(default maraal)",
                "data/<aircraft>_<backend>"):
        assert bit in text, bit


def test_schema_and_list_aircraft(capsys):
    assert cli.main(["--schema"]) == 0
    out = capsys.readouterr().out
    assert "airspeed_mps" in out and "[m/s]" in out and "fail_reason" in out
    assert cli.main(["--list-aircraft"]) == 0
    out = capsys.readouterr().out
    assert "repo: " in out and "maraal" in out and "c172x" in out


def test_cli_builds_and_summarises(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    rc = cli.main([*SMALL, "--workers", "2", "--backend", "inhouse", "--fidelity", "paper",
                   "--lateral", "crab", "--track-mode", "uniform", "--wind-h-max", "6"])
    out = capsys.readouterr().out
    assert rc == 0
    path = tmp_path / "data" / "maraal_inhouse_paper_crab_s0_n40.parquet"
    df = ds.read_dataset(path)
    assert df.height == 40 and set(df["lateral_mode"]) == {"crab"}
    assert set(df["backend"]) == {"inhouse"} and set(df["fidelity"]) == {"paper"}
    m = ds.read_metadata(path)
    assert m["sampling"]["wind_h_max_mps"] == 6.0 and m["sampling"]["track_mode"] == "uniform"
    paper = REPO_ROOT / "aircraft" / "maraal_paper" / "maraal_paper.xml"   # tracked: it must exist
    assert m["aircraft"]["paper_variant"] == "maraal_paper"
    assert m["aircraft"]["paper_variant_sha256"] == hashlib.sha256(paper.read_bytes()).hexdigest()
    assert str(path.relative_to(tmp_path)) in out and "trims/s" in out and "converged" in out
    assert "[  4.0,   6.0)" in out


def test_config_file_and_cli_precedence(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    cfg = tmp_path / "s.toml"
    cfg.write_text("[sampling]\nairspeed_range_mps = [22, 24]\naltitude_range_m = [300, 400]\n")
    rc = cli.main([*SMALL, "--workers", "1", "--config", str(cfg), "--altitude-range", "500", "600",
                   "--out", "x.parquet"])
    assert rc == 0, capsys.readouterr().err
    df = ds.read_dataset(tmp_path / "x.parquet")
    assert df["airspeed_mps"].min() >= 22 and df["airspeed_mps"].max() <= 24
    assert df["altitude_m"].min() >= 500 and df["altitude_m"].max() <= 600
    assert ds.read_metadata(tmp_path / "x.parquet")["sampling"]["altitude_range_m"] == [500, 600]


def _junk_aircraft(tmp_path):
    p = tmp_path / "inputs" / "aircraft" / "junk" / "junk.xml"
    p.parent.mkdir(parents=True)
    p.write_text("<?xml version='1.0'?><fdm_config name='junk' version='2.0'><oops/></fdm_config>")
    return p


BAD = [
    (["--samples", "0"], "--samples"),
    (["--samples", "-3"], "--samples"),
    (["--workers", "0"], "--workers"),
    (["--samples", "abc"], "invalid int"),
    (["--airspeed-range", "35", "20"], "inverted range"),
    (["--altitude-range", "100", "inf"], "finite"),
    (["--gamma-range", "nan", "5"], "finite"),
    (["--wind-h-max", "-1"], "inverted range"),
    (["--aircraft", "no_such_plane"], "available: repo: maraal"),
    (["--aircraft", "JUNK"], "JSBSim cannot load junk.xml"),
    (["--out", "blocker/sub/x.parquet"], "cannot write output folder"),
    (["--config", "bad.toml"], "inverted range"),
    (["--solver-factory", "test_factory_fakes:make_unloadable"], "JSBSim could not load"),
    (["--turn-rate-range", "-10", "10"], "turns need lateral 'coordinated'"),
    (["--lateral", "coordinated", "--turn-rate-range", "-60", "10"], "turn_rate_range_degps: must lie in"),
]


@pytest.mark.parametrize("args, msg", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, monkeypatch, capsys, args, msg):
    monkeypatch.chdir(tmp_path)
    junk = _junk_aircraft(tmp_path)
    (tmp_path / "blocker").write_text("a file, not a folder")
    (tmp_path / "bad.toml").write_text("wind_v_max_mps = -2\n")
    args = [str(junk) if a == "JUNK" else a for a in args]
    before = _listing(tmp_path)
    rc = cli.main([*SMALL, *args])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and err.startswith("wf-build-dataset: error:") and msg in err, err
    assert "Traceback" not in err
    assert _listing(tmp_path) == before


def test_bad_input_in_a_real_process_has_no_traceback(tmp_path):
    r = _cli(["--aircraft", "no_such_plane"], tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert "unknown aircraft 'no_such_plane'" in r.stderr and "c172x" in r.stderr
    assert list(tmp_path.iterdir()) == []


def test_existing_output_and_leftover_parts(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "o.parquet").write_text("keep me")
    assert cli.main([*SMALL, "--out", "o.parquet"]) == 2
    assert "--overwrite" in capsys.readouterr().err
    assert (tmp_path / "o.parquet").read_text() == "keep me"
    assert cli.main([*SMALL, "--out", "o.parquet", "--overwrite", "--workers", "1"]) == 0
    assert ds.read_dataset(tmp_path / "o.parquet").height == 40


def _wait_for_part(parts: Path, proc: subprocess.Popen, timeout=60.0):
    t0 = time.time()
    while time.time() - t0 < timeout:
        if parts.is_dir() and any(PART.match(p.name) for p in parts.iterdir()):
            return
        if proc.poll() is not None:
            raise AssertionError(f"build ended before a part appeared: {proc.communicate()}")
        time.sleep(0.02)
    raise AssertionError("no part appeared")


SIGNALLED = ["--samples", "120", "--chunk-size", "6", "--workers", "2", "--no-progress", *FAKE]


@pytest.fixture(scope="module")
def undisturbed(tmp_path_factory):
    """The undisturbed run of SIGNALLED, the reference of both signals' resumed runs (the
    same command line: one run)."""
    d = tmp_path_factory.mktemp("undisturbed")
    ref = _cli([*SIGNALLED, "--out", "ref.parquet"], d)
    assert ref.returncode == 0, ref.stderr
    return ds.read_dataset(d / "ref.parquet")


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_signal_then_resume_equals_an_undisturbed_run(tmp_path, sig, undisturbed):
    args = SIGNALLED
    out = tmp_path / "run.parquet"
    parts = tmp_path / "run.parquet.parts"
    proc = subprocess.Popen([sys.executable, str(REPO_ROOT / "scripts" / "build_dataset.py"), *args,
                             "--out", str(out)], cwd=tmp_path, env=_env(WF_FAKE_DELAY_S=0.02),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _wait_for_part(parts, proc)
    proc.send_signal(sig)
    try:
        _, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:  # hung after the signal: stop it, do not leave it running
        proc.kill()
        proc.communicate()
        pytest.fail(f"build_dataset did not exit within 60 s of signal {sig}")
    assert proc.returncode == 128 + sig, err
    assert "--resume" in err and "Traceback" not in err
    assert not out.exists()
    done = [p for p in parts.iterdir() if PART.match(p.name)]
    assert 1 <= len(done) < 20

    # resuming with another config is refused, and touches nothing
    before = _listing(tmp_path)
    r = _cli([*args, "--out", str(out), "--resume", "--seed", "7"], tmp_path)
    assert r.returncode == 2 and "different config" in r.stderr and "seed" in r.stderr
    assert _listing(tmp_path) == before

    r = _cli([*args, "--out", str(out), "--resume"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert "reused" in r.stdout
    assert not parts.exists()
    assert ds.comparable(ds.read_dataset(out)).equals(ds.comparable(undisturbed))


@pytest.mark.slow
def test_worker_kill_via_cli_equals_undisturbed_run(tmp_path):
    args = ["--samples", "48", "--chunk-size", "6", "--workers", "2", "--no-progress", *FAKE]
    ref = _cli([*args, "--out", "ref.parquet"], tmp_path)
    r = _cli([*args, "--out", "k.parquet"], tmp_path, WIND_FACTORY_FAULT_KILL_CHUNK=3)
    assert ref.returncode == 0 and r.returncode == 0, r.stderr
    assert "worker process died" in r.stderr and "restarts: 1" in r.stdout
    a, b = ds.read_dataset(tmp_path / "k.parquet"), ds.read_dataset(tmp_path / "ref.parquet")
    assert ds.comparable(a).equals(ds.comparable(b))
