"""One local worker: a pool process by default, `wind_factory.runner.InProcessRunner` when a
caller asks for it; the command line's signal handling and --resume hold with one worker as
they do for two (tests/test_factory_cli.py checks them with 2 workers)."""

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from wind_factory import dataset as ds
from wind_factory.factory.aircraft import REPO_ROOT
from wind_factory.runner import InProcessRunner, PoolRunner, make_runner

TESTS = Path(__file__).resolve().parent
PART = re.compile(r"^part-\d{6}\.parquet$")
ARGS = ["--samples", "120", "--chunk-size", "6", "--workers", "1", "--no-progress",
        "--solver-factory", "test_factory_fakes:make_fake_solver"]


def _env(**extra):
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(TESTS), str(REPO_ROOT), env.get("PYTHONPATH", "")])
    env.update({k: str(v) for k, v in extra.items()})
    return env


def _cli(args, cwd):
    return subprocess.run([sys.executable, str(REPO_ROOT / "scripts" / "build_dataset.py"), *args],
                          cwd=cwd, env=_env(), capture_output=True, text=True, timeout=120)


def test_one_local_worker_is_a_pool_process_unless_asked():
    """One worker is a fresh process by default (the same bits as any pool: see make_runner);
    InProcessRunner only when a caller passes it."""
    assert isinstance(make_runner("multiprocessing", workers=1), PoolRunner)
    assert isinstance(make_runner("multiprocessing", workers=2), PoolRunner)
    assert isinstance(InProcessRunner(), InProcessRunner)


@pytest.mark.slow
def test_sigterm_to_a_one_worker_build_keeps_parts_and_resumes_to_the_same_dataset(tmp_path):
    ref = _cli([*ARGS, "--out", "ref.parquet"], tmp_path)
    assert ref.returncode == 0, ref.stderr
    out, parts = tmp_path / "run.parquet", tmp_path / "run.parquet.parts"
    proc = subprocess.Popen([sys.executable, str(REPO_ROOT / "scripts" / "build_dataset.py"), *ARGS,
                             "--out", str(out)], cwd=tmp_path, env=_env(WF_FAKE_DELAY_S=0.02),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.time()
    while not (parts.is_dir() and any(PART.match(p.name) for p in parts.iterdir())):
        assert proc.poll() is None, proc.communicate()
        assert time.time() - t0 < 120, "no part appeared"
        time.sleep(0.02)
    proc.send_signal(signal.SIGTERM)
    try:
        _, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:  # hung after the signal: stop it, do not leave it running
        proc.kill()
        proc.communicate()
        pytest.fail("build_dataset did not exit within 60 s of SIGTERM")
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "--resume" in err and "Traceback" not in err and not out.exists()
    done = [p for p in parts.iterdir() if PART.match(p.name)]
    assert 1 <= len(done) < 20
    r = _cli([*ARGS, "--out", str(out), "--resume"], tmp_path)
    assert r.returncode == 0, r.stderr
    a, b = ds.read_dataset(out), ds.read_dataset(tmp_path / "ref.parquet")
    assert ds.comparable(a).equals(ds.comparable(b))
