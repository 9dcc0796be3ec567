"""``wf-predict-wind``: predictions from .onnx and .pt for Parquet and CSV, and its
one-line errors (exit code 2)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import polars as pl
import pytest

from cnn.checkpoint import load_checkpoint
from cnn.columns import INPUT_COLUMNS, PREDICTION_COLUMNS
from cnn.predict import main
from cnn.synthetic import make_synthetic_trims
from cnn.train import main as train_main
from cnn.train import predict_mps

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    root = tmp_path_factory.mktemp("cnn_predict")
    data = root / "trims.parquet"
    make_synthetic_trims(400, seed=11, failed_fraction=0.1).write_parquet(data)
    out = root / "run"
    assert train_main(["--data", str(data), "--out", str(out), "--epochs", "1", "--no-progress",
                       "--no-figures", "--outputs", "joint"]) == 0
    return data, out


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "Traceback" not in err[0]
    return err[0]


@pytest.mark.parametrize("model_name", ["model.onnx", "model.pt"])
@pytest.mark.parametrize("out_name", ["pred.parquet", "pred.csv"])
def test_predict_matches_checkpoint(run, tmp_path, model_name, out_name):
    data, run_dir = run
    out = tmp_path / out_name
    assert main(["--model", str(run_dir / model_name), "--data", str(data), "--out", str(out)]) == 0
    pred = pl.read_csv(out) if out.suffix == ".csv" else pl.read_parquet(out)
    src = pl.read_parquet(data)
    assert pred.columns == ["sample_id", *PREDICTION_COLUMNS]
    assert pred.height == src.height
    assert pred["sample_id"].to_list() == src["sample_id"].to_list()
    model, _ = load_checkpoint(run_dir / "ckpt.pt")
    x = src.select(INPUT_COLUMNS).to_numpy()
    ok = np.isfinite(x).all(axis=1)
    ref = predict_mps(model, x[ok])
    got = pred.select(PREDICTION_COLUMNS).to_numpy()
    assert np.abs(got[ok] - ref).max() <= 1e-5
    assert np.isnan(got[~ok]).all()  # failed trims have NaN controls -> NaN predictions


def test_csv_input_without_sample_id(run, tmp_path):
    data, run_dir = run
    csv = tmp_path / "inputs.csv"
    pl.read_parquet(data).filter(pl.col("converged")).select(INPUT_COLUMNS).write_csv(csv)
    out = tmp_path / "pred.parquet"
    assert main(["--model", str(run_dir / "model.onnx"), "--data", str(csv), "--out", str(out)]) == 0
    pred = pl.read_parquet(out)
    assert pred.columns == list(PREDICTION_COLUMNS)
    assert np.isfinite(pred.to_numpy()).all()


def test_integer_columns_are_accepted(run, tmp_path):
    data, run_dir = run
    df = pl.read_parquet(data).filter(pl.col("converged")).with_columns(
        pl.col("altitude_m").round(0).cast(pl.Int64))
    p = tmp_path / "int.parquet"
    df.write_parquet(p)
    assert main(["--model", str(run_dir / "model.onnx"), "--data", str(p),
                 "--out", str(tmp_path / "o.parquet")]) == 0


def test_missing_columns_named(run, tmp_path, capsys):
    data, run_dir = run
    bad = tmp_path / "bad.parquet"
    pl.read_parquet(data).drop("throttle", "gamma_rad").write_parquet(bad)
    assert main(["--model", str(run_dir / "model.onnx"), "--data", str(bad),
                 "--out", str(tmp_path / "o.parquet")]) == 2
    line = _one_line_error(capsys)
    assert "missing columns" in line and "throttle" in line and "gamma_rad" in line
    assert not (tmp_path / "o.parquet").exists()


def test_wrong_dtypes_named(run, tmp_path, capsys):
    data, run_dir = run
    bad = tmp_path / "bad.parquet"
    pl.read_parquet(data).with_columns(pl.col("airspeed_mps").cast(pl.String),
                                       pl.col("rudder_rad").is_nan().alias("rudder_rad")).write_parquet(bad)
    assert main(["--model", str(run_dir / "model.pt"), "--data", str(bad),
                 "--out", str(tmp_path / "o.csv")]) == 2
    line = _one_line_error(capsys)
    assert "wrong dtypes" in line and "airspeed_mps" in line and "rudder_rad" in line


def test_missing_data_file(run, tmp_path, capsys):
    _, run_dir = run
    assert main(["--model", str(run_dir / "model.onnx"), "--data", str(tmp_path / "none.parquet"),
                 "--out", str(tmp_path / "o.parquet")]) == 2
    assert "no such file" in _one_line_error(capsys)


def test_missing_or_unknown_model(run, tmp_path, capsys):
    data, _ = run
    assert main(["--model", str(tmp_path / "none.onnx"), "--data", str(data),
                 "--out", str(tmp_path / "o.parquet")]) == 2
    assert "no such model" in _one_line_error(capsys)
    weird = tmp_path / "model.h5"
    weird.write_bytes(b"x")
    assert main(["--model", str(weird), "--data", str(data), "--out", str(tmp_path / "o.parquet")]) == 2
    assert "unsupported model type" in _one_line_error(capsys)
    broken = tmp_path / "broken.onnx"
    broken.write_bytes(b"not onnx")
    assert main(["--model", str(broken), "--data", str(data), "--out", str(tmp_path / "o.parquet")]) == 2
    assert "cannot load model" in _one_line_error(capsys)


def test_bad_output_suffix(run, tmp_path, capsys):
    data, run_dir = run
    assert main(["--model", str(run_dir / "model.onnx"), "--data", str(data),
                 "--out", str(tmp_path / "o.txt")]) == 2
    _one_line_error(capsys)


def test_script_wrapper(run, tmp_path):
    data, run_dir = run
    bad = tmp_path / "bad.csv"
    pl.read_parquet(data).drop("u_b_mps").write_csv(bad)
    proc = subprocess.run([sys.executable, str(REPO / "scripts" / "predict_wind.py"), "--model",
                           str(run_dir / "model.onnx"), "--data", str(bad),
                           "--out", str(tmp_path / "o.parquet")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "u_b_mps" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
