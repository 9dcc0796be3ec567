"""Logs as they come (issue 20, items 1-2 and the small goal): a user's CSV without controls,
methods that the log cannot feed listed with what they lack, a log feeding none refused, and
a log's own noise never doubled. One short simulated flight (two straight legs in a steady
wind, no turbulence, no noise) is the source of every log here."""

import json
import math

import numpy as np
import polars as pl
import pytest

from evaluation.estimate_wind import main as estimate_main
from wind_factory.estimation import wind_triangle_frame
from wind_factory.flight import log as flog
from wind_factory.flight.fleet import Randomize, flight_config, fly_many
from wind_factory.flight.mission import build_mission
from wind_factory.flight.noise import apply_noise
from wind_factory.flight.simulate import FlightConfig

MISSION = build_mission([{"track_deg": 0, "airspeed_mps": 25, "altitude_m": 150, "duration_s": 45},
                         {"track_deg": 110, "airspeed_mps": 25, "duration_s": 55}])
WIND = (4.0, -3.0, 0.0)
USER_COLUMNS = ["time_s", "airspeed_mps", "v_n_mps", "v_e_mps", "v_d_mps", "phi_rad", "theta_rad", "psi_rad",
                "altitude_m", "p_radps", "q_radps", "r_radps"]


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    """(noise-free simulated log, the same flight with typical noise, as simulate_flight.py
    --noise typical writes it: noise applied, profile and seed in the metadata)."""
    d = tmp_path_factory.mktemp("src")
    base = FlightConfig(mission=MISSION, seed=4, wind_ned_mps=WIND)
    (clean,) = fly_many([flight_config(base, 0, Randomize())], d / "clean", workers=1)
    meta = flog.read_log_metadata(clean)
    df = flog.read_log(clean)
    noisy = d / "noisy.parquet"
    flog.write_log(apply_noise(df, "typical", seed=3), noisy, {**meta, "noise": "typical", "seed": 3})
    return clean, noisy


@pytest.fixture(scope="module")
def user_csv(flown, tmp_path_factory):
    """The noise-free flight at 10 Hz with only the columns a small autopilot logs."""
    p = tmp_path_factory.mktemp("csv") / "user.csv"
    flog.read_log(flown[0])[::5].select(USER_COLUMNS).write_csv(p)
    return p


def _run(capsys, *argv):
    rc = estimate_main([str(a) for a in argv])
    return rc, capsys.readouterr().err


def test_a_user_csv_without_controls_runs_end_to_end(user_csv, tmp_path, capsys):
    """The goal's 10-Hz CSV: no mapping, no controls, no flight_id, no truth. It runs, finds
    pieces, and every method that needs no controls runs on it. Reference: the steady wind the
    flight was flown in. Noise-free calm air: the triangle's error is V (1 - cos alpha) plus
    the sideslip along, V sin alpha down (< 0.1 / < 0.45 m/s, as in test_estimate_wind); the
    10-Hz rows are the 50-Hz rows thinned, so nothing else moves."""
    out = tmp_path / "rep"
    rc, err = _run(capsys, "--log", user_csv, "--segment-s", "15", "--out", out)
    assert rc == 0, err
    rep = json.loads((out / "report.json").read_text())
    assert rep["unavailable"] == []
    assert set(rep["methods"]) >= {"wind_triangle", "ekf_px4", "ekf_ardupilot", "ekf_px4_3d"}
    seg = pl.read_parquet(out / "segments.parquet")
    assert seg.height >= 2 and (seg["t_end_s"] - seg["t_start_s"]).min() == pytest.approx(15.0)
    for c, w, tol in zip("ned", WIND, (0.1, 0.1, 0.45), strict=True):
        assert np.abs(seg[f"wind_{c}_mps_wind_triangle"].to_numpy() - w).max() < tol
    assert rep["info"]["reader"] == "real/generic"
    # one estimate for the whole flight (the mean of its pieces), per method
    tri = next(w for w in rep["flight_wind"] if w["method"] == "wind_triangle")
    assert tri["pieces"] == seg.height
    assert tri["wind_mps"]["north"] == pytest.approx(seg["wind_n_mps_wind_triangle"].mean(), abs=1e-12)
    assert abs(tri["wind_mps"]["north"] - WIND[0]) < 0.1 and abs(tri["wind_mps"]["east"] - WIND[1]) < 0.1
    assert tri["from_deg"] == pytest.approx(math.degrees(math.atan2(3.0, -4.0)) % 360, abs=2.0)   # from SE
    assert "## The flight's wind" in (out / "report.md").read_text()
    assert (out / "pieces.png").stat().st_size > 10_000


def test_unavailable_names_the_trim_cnn_when_controls_are_missing(user_csv, tmp_path, capsys):
    """An exported trim CNN (the paper's network, untrained: only its declared input_columns
    matter) takes the control deflections and the throttle, which the CSV lacks: it is listed
    under `unavailable` with exactly those columns, and the other methods still run."""
    from cnn.export import export_onnx
    from cnn.model import build_model
    path = export_onnx(build_model("cnn", outputs="joint").eval(), tmp_path / "trim.onnx")
    out = tmp_path / "rep"
    rc, err = _run(capsys, "--log", user_csv, "--model", path, "--segment-s", "15", "--out", out)
    assert rc == 0, err
    rep = json.loads((out / "report.json").read_text())
    assert rep["unavailable"] == [{"method": "trim_cnn",
                                   "missing": ["elevator_rad", "aileron_rad", "rudder_rad", "throttle"]}]
    assert "trim_cnn" not in rep["methods"] and "wind_triangle" in rep["methods"]
    assert "trim_cnn: not run, the log lacks elevator_rad" in (out / "report.md").read_text()


def test_a_log_feeding_no_method_is_refused(flown, tmp_path, capsys):
    """Time, airspeed and north/down GNSS velocity feed no method (the triangle and the EKFs
    lack the east velocity and the attitude, the orbit fit the east velocity; GNSS velocity
    and time alone would feed the orbit fit): one line naming what each lacked, exit 2,
    nothing written."""
    p = tmp_path / "gnss.csv"
    flog.read_log(flown[0]).select(["time_s", "airspeed_mps", "v_n_mps", "v_d_mps"]).write_csv(p)
    rc, err = _run(capsys, "--log", p, "--out", tmp_path / "o")
    assert rc == 2 and err.count("\n") == 1
    assert "feeds no method" in err and "wind_triangle lacks v_e_mps, phi_rad, theta_rad, psi_rad" in err
    assert "orbit_fit lacks v_e_mps" in err
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_the_logs_own_noise_is_never_doubled(flown, user_csv, tmp_path, capsys):
    """A log written with typical noise (metadata: noise 'typical', seed 3) is used as it is:
    each piece's triangle wind is the mean of the triangle on the file's own rows (computed here
    independently, to 1e-9); asking --noise of it, or of a real log, is one line, exit 2,
    nothing written; a noise-free simulated log does get --noise (its pieces then differ from
    the noise-free ones by more than 1 mm/s). The check that fails: the old default
    (--noise typical on every simulated log) would move the noisy log's pieces off its rows."""
    clean, noisy = flown
    out = tmp_path / "asis"
    rc, err = _run(capsys, "--log", noisy, "--segment-s", "15", "--out", out)
    assert rc == 0, err
    seg = pl.read_parquet(out / "segments.parquet")
    f = flog.read_log(noisy).sort("time_s")
    w = wind_triangle_frame(f)
    t = f["time_s"].to_numpy()
    for row in seg.iter_rows(named=True):
        sel = (t >= row["t_start_s"] - 1e-9) & (t < row["t_end_s"] - 1e-9)
        assert sel.sum() == 750
        assert row["wind_n_mps_wind_triangle"] == pytest.approx(w[sel, 0].mean(), abs=1e-9)
        assert row["wind_d_mps_wind_triangle"] == pytest.approx(w[sel, 2].mean(), abs=1e-9)
    info = json.loads((out / "report.json").read_text())["info"]
    assert info["noise"] == "typical" and info["noise_seed"] is None
    assert info["log_noise"] == [{"file": str(noisy), "profile": "typical", "seed": 3}]

    for log in (noisy, user_csv):
        rc, err = _run(capsys, "--log", log, "--noise", "typical", "--out", tmp_path / "o")
        assert rc == 2 and err.count("\n") == 1, err
        assert ("never doubled" in err) if log == noisy else ("is a real log" in err)
    assert not (tmp_path / "o").exists()

    rc, err = _run(capsys, "--log", clean, "--noise", "typical", "--segment-s", "15",
                   "--out", tmp_path / "added")
    assert rc == 0, err
    added = pl.read_parquet(tmp_path / "added" / "segments.parquet")
    rc, _ = _run(capsys, "--log", clean, "--segment-s", "15", "--out", tmp_path / "clean")
    base = pl.read_parquet(tmp_path / "clean" / "segments.parquet")
    assert added.height == base.height
    d = np.abs(added["wind_n_mps_wind_triangle"].to_numpy() - base["wind_n_mps_wind_triangle"].to_numpy())
    assert d.max() > 1e-3 and math.isfinite(d.max())
    assert json.loads((tmp_path / "added" / "report.json").read_text())["info"]["noise"] == "typical"
