"""estimate_wind end to end on short simulated flights (and train_flight_cnn on them):
outputs, schema, the baselines' accuracy where it is known, and one-line errors."""

import json

import numpy as np
import polars as pl
import pytest

from evaluation.estimate_wind import main as estimate_main
from evaluation.train_windowed import main as train_main
from wind_factory.flight.fleet import Randomize, flight_config, fly_many
from wind_factory.flight.mission import build_mission
from wind_factory.flight.simulate import FlightConfig

MISSION = build_mission([{"track_deg": 0, "airspeed_mps": 25, "altitude_m": 150, "duration_s": 45},
                         {"track_deg": 110, "airspeed_mps": 25, "duration_s": 55}])


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("flights")
    base = FlightConfig(mission=MISSION, seed=4)
    rnd = Randomize(wind_h_max_mps=6.0, wind_v_max_mps=0.5, rotate_mission=True)
    fly_many([flight_config(base, k, rnd) for k in range(4)], d, workers=1)
    return d


@pytest.fixture(scope="module")
def unseen_logs(tmp_path_factory):
    """Two flights of another seed: no model in these tests is trained on them."""
    d = tmp_path_factory.mktemp("unseen")
    base = FlightConfig(mission=MISSION, seed=9)
    rnd = Randomize(wind_h_max_mps=6.0, wind_v_max_mps=0.5, rotate_mission=True)
    fly_many([flight_config(base, k, rnd) for k in range(2)], d, workers=1)
    return d


@pytest.mark.slow
def test_baselines_calm_noise_free(logs, tmp_path):
    """Calm air, no noise: the pieces' total wind is the steady wind; the wind triangle's
    horizontal error is V (1 - cos alpha) plus the small sideslip of a coordinated flight
    (< 0.1 m/s), its vertical error V sin alpha (Maraal at 25 m/s: |alpha| < 1 deg, < 0.45 m/s);
    the EKFs converge within the flight (< 0.5 m/s)."""
    out = tmp_path / "rep"
    assert estimate_main(["--log", str(logs), "--noise", "none", "--segment-s", "15", "--out", str(out)]) == 0
    seg = pl.read_parquet(out / "segments.parquet")
    for c in ("flight_id", "t_start_s", "t_end_s", "wind_n_mps_wind_triangle", "wind_d_mps_ekf_px4_3d",
              "true_wind_n_mps", "true_wind_steady_d_mps"):
        assert c in seg.columns
    assert seg.height >= 8 and (seg["t_end_s"] - seg["t_start_s"]).min() == pytest.approx(15.0)
    e = seg.select((pl.col(f"wind_{c}_mps_wind_triangle") - pl.col(f"true_wind_steady_{c}_mps")).abs().max()
                   for c in "ned").row(0)
    assert e[0] < 0.1 and e[1] < 0.1 and e[2] < 0.45
    ekf = seg.select((pl.col(f"wind_{c}_mps_ekf_px4") - pl.col(f"true_wind_steady_{c}_mps")).abs().max()
                     for c in "ne").row(0)
    assert max(ekf) < 0.5
    rep = json.loads((out / "report.json").read_text())
    assert rep["info"]["detection"]["precision"] > 0.95
    assert {s["method"] for s in rep["scores"]} >= {"wind_triangle", "ekf_px4", "ekf_ardupilot", "ekf_px4_3d"}
    assert (out / "report.md").read_text().startswith("# Wind per steady segment")
    assert (out / "wind.png").stat().st_size > 10_000


@pytest.mark.slow
def test_train_and_use_a_windowed_model(logs, unseen_logs, tmp_path):
    run = tmp_path / "run"
    assert train_main(["--flights", str(logs), "--out", str(run), "--epochs", "2", "--val-fraction", "0.25",
                       "--noise", "typical"]) == 0
    m = json.loads((run / "metrics.json").read_text())
    assert set(m["train_flights"]).isdisjoint(m["val_flights"])
    out = tmp_path / "rep"
    assert estimate_main(["--log", str(logs), "--model", str(run / "model.onnx"), "--segment-s", "20",
                          "--out", str(out)]) == 0
    seg = pl.read_parquet(out / "segments.parquet")
    assert np.isfinite(seg["wind_d_mps_windowed_cnn"].to_numpy()).all()
    # all three components corrected: its north is not the wind triangle's on the same samples
    # (that it learns a horizontal correction is tests/test_windowed_cnn.py's pitot test)
    assert not np.allclose(seg["wind_n_mps_windowed_cnn"], seg["wind_n_mps_wind_triangle"], atol=2e-3)
    # scored on flights it was not trained on
    held = tmp_path / "held"
    assert estimate_main(["--log", str(unseen_logs), "--model", str(run / "model.onnx"), "--segment-s", "20",
                          "--out", str(held)]) == 0
    h = pl.read_parquet(held / "segments.parquet")
    truth = h.select(f"true_wind_steady_{c}_mps" for c in "ned").to_numpy()
    cnn = h.select(f"wind_{c}_mps_windowed_cnn" for c in "ned").to_numpy()
    assert h.height >= 4 and _learns(cnn, truth)
    assert not _learns(np.zeros_like(truth), truth)     # the check rejects knowing nothing


def _learns(estimate: np.ndarray, truth: np.ndarray) -> bool:
    """An estimator that has learnt the wind does clearly better on flights it has not seen
    than the estimate that knows nothing (zero wind): pooled RMSE below 0.75 x the zero
    estimate's. (Measured at this commit on the two unseen flights, 6 pieces: 0.22 against
    0.43 m/s; the wind triangle under the same noise 0.22.)"""
    return float(np.sqrt(np.mean((estimate - truth) ** 2))) < 0.75 * float(np.sqrt(np.mean(truth ** 2)))


def test_bad_input_is_one_line_exit_2(logs, tmp_path, capsys):
    assert estimate_main(["--log", str(tmp_path / "nothing"), "--out", str(tmp_path / "o")]) == 2
    assert "no such log file" in capsys.readouterr().err
    bad = tmp_path / "bad.onnx"
    bad.write_bytes(b"xx")
    assert estimate_main(["--log", str(logs), "--model", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "not an ONNX model" in err and err.count("\n") == 1
    assert estimate_main(["--log", str(logs), "--noise", "loud", "--out", str(tmp_path / "o")]) == 2
    assert "unknown noise profile" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_a_real_ground_log_has_no_steady_segment(tmp_path, capsys):
    """pyulog's sample log is a VTOL on the ground for 6.5 s: shorter than a 30-s piece, and
    with 5-s pieces nothing steady to estimate; each said in one line."""
    from pathlib import Path
    ulg = Path(__file__).parent / "data" / "pyulog" / "sample_log_small.ulg"
    assert estimate_main(["--log", str(ulg), "--out", str(tmp_path / "o")]) == 2
    assert "shorter than one piece (30 s)" in capsys.readouterr().err
    assert estimate_main(["--log", str(ulg), "--segment-s", "5", "--out", str(tmp_path / "o")]) == 2
    assert "no steady segment" in capsys.readouterr().err


@pytest.mark.slow
def test_a_trim_model_is_fed_its_columns_by_name(logs, tmp_path):
    """Any exported trim model (here the paper's Table 2 network, untrained: what matters is
    the plumbing) gets its metadata's input_columns from the log per sample; the method
    column is the mean of its per-sample predictions over the piece."""
    import onnxruntime as ort

    from cnn.export import export_onnx
    from cnn.model import build_model
    from wind_factory.flight.log import read_log
    m = build_model("cnn", outputs="joint").eval()
    path = export_onnx(m, tmp_path / "trim.onnx")
    out = tmp_path / "rep"
    assert estimate_main(["--log", str(logs), "--model", str(path), "--noise", "none", "--segment-s", "20",
                          "--out", str(out)]) == 0
    seg = pl.read_parquet(out / "segments.parquet").sort("flight_id", "t_start_s")
    row = seg.row(0, named=True)
    f = read_log(logs).filter(pl.col("flight_id") == row["flight_id"]).sort("time_s")
    meta = ort.InferenceSession(str(path)).get_modelmeta().custom_metadata_map
    cols = json.loads(meta["wind_factory"])["input_columns"]
    piece = f.filter((pl.col("time_s") >= row["t_start_s"] - 1e-9)
                     & (pl.col("time_s") < row["t_end_s"] - 1e-9))
    sess = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    pred = sess.run(None, {sess.get_inputs()[0].name: piece.select(cols).to_numpy().astype(np.float32)})[0]
    assert piece.height == 1000
    assert row["wind_n_mps_trim_cnn"] == pytest.approx(float(pred[:, 0].mean()), rel=1e-5, abs=1e-5)
