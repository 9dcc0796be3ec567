"""simulate_flight's command line: one flight, many flights, and bad input as one line with
exit code 2 that leaves existing files alone."""

import subprocess
import sys
from pathlib import Path

import pytest

from wind_factory.flight import log as flog
from wind_factory.flight.cli import main

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "simulate_flight.py"


def write_mission(path: Path, text: str = None) -> Path:
    path.write_text(text or "[[leg]]\ntrack_deg = 10\nairspeed_mps = 25\naltitude_m = 150\nduration_s = 4\n")
    return path


def test_one_flight(tmp_path, capsys):
    m = write_mission(tmp_path / "m.toml")
    out = tmp_path / "f.parquet"
    assert main(["--mission", str(m), "--wind", "2", "-1", "0.2", "--turbulence", "light",
                 "--noise", "typical", "--out", str(out)]) == 0
    assert "real time" in capsys.readouterr().out
    df = flog.read_log(out)
    assert df.height == 200 and flog.read_log_metadata(out)["noise"] == "typical"


def test_many_flights(tmp_path):
    m = write_mission(tmp_path / "m.toml")
    out = tmp_path / "many"
    assert main(["--mission", str(m), "--flights", "3", "--first-flight", "5", "--wind-random", "5", "0.5",
                 "--out", str(out)]) == 0
    assert sorted(p.name for p in out.glob("*.parquet")) == [f"flight_0000{k}.parquet" for k in (5, 6, 7)]
    assert sorted(flog.read_log(out)["flight_id"].unique().to_list()) == [5, 6, 7]


@pytest.mark.parametrize("extra, needle", [
    (["--wind", "40", "0", "0"], "too strong"),
    (["--aircraft", "not_a_plane"], "unknown aircraft"),
    (["--noise", "loud"], "unknown noise profile"),
    (["--turbulence", "storm"], "invalid choice"),
    (["--rate-hz", "-5"], "must be > 0"),
])
def test_bad_input_one_line_exit_2(tmp_path, extra, needle):
    m = write_mission(tmp_path / "m.toml")
    r = subprocess.run([sys.executable, str(SCRIPT), "--mission", str(m),
                        "--out", str(tmp_path / "x.parquet"), *extra],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert needle in r.stderr and r.stderr.count("\n") == 1
    assert not (tmp_path / "x.parquet").exists()


def test_bad_mission_file_exit_2(tmp_path, capsys):
    m = write_mission(tmp_path / "m.toml", "[[leg]]\ntrack_deg = 0\nairspeed_mps = 25\n")
    assert main(["--mission", str(m), "--out", str(tmp_path / "x.parquet")]) == 2
    err = capsys.readouterr().err
    assert "missing duration_s" in err and err.count("\n") == 1


def test_existing_output_is_kept(tmp_path, capsys):
    m = write_mission(tmp_path / "m.toml")
    out = tmp_path / "f.parquet"
    out.write_bytes(b"precious")
    with pytest.raises(SystemExit) as e:
        main(["--mission", str(m), "--out", str(out)])
    assert e.value.code == 2 and "--overwrite" in capsys.readouterr().err
    assert out.read_bytes() == b"precious"


def test_flight_that_fails_while_flown_is_exit_1_and_keeps_files(tmp_path, capsys):
    """A well-formed mission whose first leg cannot trim (at 8 m/s and 150 m Maraal needs more
    up-elevator than its -25 deg stop; the lowest level trim at full fidelity is 12 m/s, run
    1 m/s apart) fails while being flown: one
    line, exit 1, the same code as a flight that fails in a worker (BuildFailed), not the bad-input
    2; an existing file under --out is left as it was."""
    m = write_mission(tmp_path / "m.toml", "[[leg]]\ntrack_deg = 0\nairspeed_mps = 8\naltitude_m = 150\n"
                                           "duration_s = 2\n")
    out = tmp_path / "f.parquet"
    out.write_bytes(b"keep me")
    assert main(["--mission", str(m), "--out", str(out), "--overwrite"]) == 1
    err = capsys.readouterr().err
    assert "the first leg does not trim" in err and err.count("\n") == 1
    assert out.read_bytes() == b"keep me"


def test_resume_flies_only_the_missing_flights_and_refuses_another_runs_file(tmp_path, capsys):
    """--resume after a run cut short: the files there are kept byte for byte (not flown
    again), the missing ones are flown and equal an uninterrupted run's; a file of another run
    (another seed, so another config hash) is one line, exit 2, and is left as it was."""
    m = write_mission(tmp_path / "m.toml")
    args = ["--mission", str(m), "--flights", "3", "--wind-random", "4", "0.3"]
    full, part = tmp_path / "full", tmp_path / "part"
    assert main([*args, "--out", str(full)]) == 0
    names = sorted(p.name for p in full.glob("*.parquet"))
    part.mkdir()
    (part / names[1]).write_bytes((full / names[1]).read_bytes())  # flight 1 done, 0 and 2 missing
    stamp = (part / names[1]).stat().st_mtime_ns
    capsys.readouterr()
    assert main([*args, "--out", str(part), "--resume"]) == 0
    assert "1 already there, kept" in capsys.readouterr().out
    assert (part / names[1]).stat().st_mtime_ns == stamp
    for n in names:
        assert (part / n).read_bytes() == (full / n).read_bytes()
    assert main([*args, "--out", str(part), "--resume"]) == 0
    assert "nothing to fly" in capsys.readouterr().out
    before = {n: (part / n).read_bytes() for n in names}
    assert main([*args, "--seed", "1", "--out", str(part), "--resume"]) == 2
    err = capsys.readouterr().err
    assert "holds another flight" in err and err.count("\n") == 1
    assert {n: (part / n).read_bytes() for n in names} == before
    with pytest.raises(SystemExit) as e:
        main([*args, "--out", str(part), "--resume", "--overwrite"])
    assert e.value.code == 2
