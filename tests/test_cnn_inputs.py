"""Named input sets, the estimator's frame (cnn.framing), its folded export (cnn.fused),
the exported metadata, and the training CLI's new options.

References: rotating a whole scenario about the vertical (heading, ground velocity and wind
turned by the same angle) must turn the heading- and track-frame estimators' output by that
angle (equivariance by construction, to float32 round-off), while a network in the ned
frame is not equivariant (the check fails when it should); the exported graphs must compute
what the eager module computes (the folded form reorders float32 arithmetic: 5e-5 m/s).
"""
from __future__ import annotations

import json
import math

import numpy as np
import polars as pl
import pytest
import torch

from cnn.columns import INPUT_COLUMNS, OUTPUT_COLUMNS
from cnn.export import export_onnx, export_torchscript, load_exported
from cnn.framing import build_estimator, features_np, from_frame_np, to_frame_np
from cnn.inputs import INPUT_SETS, InputSetError, feature_names, get_input_set, resolve_frame
from cnn.model import build_model
from cnn.predict import main as predict_main
from cnn.synthetic import make_synthetic_trims
from cnn.train import main as train_main
from wind_factory import dataset as ds

AP = get_input_set("autopilot").columns


def _scenarios(n=400, seed=0):
    rng = np.random.default_rng(seed)
    d = {c: rng.uniform(-0.1, 0.1, n) for c in AP}
    d.update(airspeed_mps=rng.uniform(20, 35, n), v_n_mps=rng.uniform(-30, 30, n),
             v_e_mps=rng.uniform(-30, 30, n), v_d_mps=rng.uniform(-3, 3, n),
             psi_rad=rng.uniform(-math.pi, math.pi, n), altitude_m=rng.uniform(100, 2000, n),
             throttle=rng.uniform(0.2, 0.8, n))
    return np.stack([d[c] for c in AP], 1)


def _rotated(x, delta):
    x = x.copy()
    i_n, i_e, i_p = AP.index("v_n_mps"), AP.index("v_e_mps"), AP.index("psi_rad")
    c, s = math.cos(delta), math.sin(delta)
    vn, ve = x[:, i_n].copy(), x[:, i_e].copy()
    x[:, i_n], x[:, i_e] = c * vn - s * ve, s * vn + c * ve
    x[:, i_p] = x[:, i_p] + delta
    return x


def _model(frame, columns=AP, outputs="joint", seed=0):
    torch.manual_seed(seed)
    feats = feature_names(columns, frame)
    net = build_model("cnn", outputs=outputs, n_inputs=len(feats), conv1_kernel=len(feats))
    model = build_estimator(columns, frame, net)
    x = _scenarios(2000, seed=1)
    f = features_np(model, x)
    net.set_standardization(f.mean(0), f.std(0), [0.5, -1.0, 0.2], [4.0, 4.0, 1.0])
    return model.eval()


def test_input_sets_are_dataset_columns_and_paper_is_unchanged():
    assert get_input_set("paper").columns == tuple(INPUT_COLUMNS)
    for s in INPUT_SETS.values():
        assert set(s.columns) <= set(ds.SCHEMA), s.name
        resolve_frame(s.columns, s.frame)
    assert "psi_rad" in AP and "airspeed_mps" in AP and "v_d_mps" in AP and len(AP) == 12
    assert "airspeed_mps" not in get_input_set("autopilot_no_airspeed").columns
    assert (feature_names(AP, "heading")[-2:] == ["v_fwd_mps", "v_right_mps"]
            and len(feature_names(AP, "heading")) == 11)
    with pytest.raises(InputSetError, match="unknown input set 'pilot'"):
        get_input_set("pilot")
    with pytest.raises(InputSetError, match="needs column"):
        resolve_frame(INPUT_COLUMNS, "heading")


@pytest.mark.parametrize("frame", ["heading", "track"])
def test_heading_and_track_frames_are_equivariant_by_construction(frame):
    model = _model(frame)
    x = _scenarios()
    with torch.no_grad():
        y = model(torch.from_numpy(x.astype(np.float32))).double().numpy()
        for delta in (0.7, 2.5, -1.9):
            yr = model(torch.from_numpy(_rotated(x, delta).astype(np.float32))).double().numpy()
            c, s = math.cos(delta), math.sin(delta)
            expect = np.stack([c * y[:, 0] - s * y[:, 1], s * y[:, 0] + c * y[:, 1], y[:, 2]], 1)
            assert np.abs(yr - expect).max() < 2e-4


def test_ned_frame_is_not_equivariant():
    """The same check on a network that sees the heading as sin/cos fails: the rotation is
    something it would have to learn."""
    model = _model("ned")
    x = _scenarios()
    with torch.no_grad():
        y = model(torch.from_numpy(x.astype(np.float32))).double().numpy()
        yr = model(torch.from_numpy(_rotated(x, 2.5).astype(np.float32))).double().numpy()
    c, s = math.cos(2.5), math.sin(2.5)
    expect = np.stack([c * y[:, 0] - s * y[:, 1], s * y[:, 0] + c * y[:, 1], y[:, 2]], 1)
    assert np.abs(yr - expect).max() > 0.1


def test_frame_round_trip_and_paper_identity():
    model = _model("heading")
    x = _scenarios(50)
    w = np.random.default_rng(2).normal(0, 5, (50, 3))
    assert np.allclose(from_frame_np(model, x, to_frame_np(model, x, w)), w, atol=1e-12)
    psi = x[:, AP.index("psi_rad")]
    wf = to_frame_np(model, x, w)
    assert np.allclose(wf[:, 0], w[:, 0] * np.cos(psi) + w[:, 1] * np.sin(psi))   # along the nose
    net = build_model("cnn")
    assert build_estimator(INPUT_COLUMNS, "ned", net) is net                   # the paper's network as it was


@pytest.mark.parametrize("frame, outputs", [("heading", "joint"), ("ned", "joint"), ("track", "joint"),
                                            ("heading", "per-component")])
def test_export_matches_eager_and_says_its_columns(frame, outputs, tmp_path):
    """Joint networks in the heading / ned frames go out in the folded form (cnn.fused), the
    others as the module itself: both must compute the eager function."""
    model = _model(frame, outputs=outputs)
    x = _scenarios(300, seed=5).astype(np.float32)
    with torch.no_grad():
        ref = model(torch.from_numpy(x)).numpy()
    for fn, name in ((export_onnx, "m.onnx"), (export_torchscript, "m.pt")):
        path = fn(model, tmp_path / name)
        em = load_exported(path)
        assert em.input_columns == list(AP) and em.output_columns == list(OUTPUT_COLUMNS)
        assert em.metadata["frame"] == frame
        assert np.abs(em.predict(x) - ref).max() < 5e-5
        assert np.abs(em.predict(x[:1]) - ref[:1]).max() < 5e-5


@pytest.mark.slow
def test_train_autopilot_noise_then_predict_by_column_name(tmp_path, capsys):
    data = tmp_path / "trims.parquet"
    make_synthetic_trims(600, seed=4, failed_fraction=0.0).write_parquet(data)
    run = tmp_path / "run"
    assert train_main(["--data", str(data), "--out", str(run), "--epochs", "2", "--no-progress",
                       "--no-figures", "--inputs", "autopilot", "--noise", "typical",
                       "--noise-seed", "3"]) == 0
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["inputs"]["name"] == "autopilot" and metrics["inputs"]["frame"] == "heading"
    assert metrics["noise"]["profile"] == "typical" and metrics["noise"]["seed"] == 3
    assert "rmse_mps" in metrics["baselines"]["wind_triangle"]["test"]
    meta = load_exported(run / "model.onnx").metadata
    assert meta["input_columns"] == list(AP) and meta["output_columns"] == list(OUTPUT_COLUMNS)
    # predict_wind feeds the columns by name: reversed column order, extra columns, CSV
    src = pl.read_parquet(data)
    shuffled = tmp_path / "shuffled.csv"
    src.select(list(reversed(src.columns))).write_csv(shuffled)
    for model_file in ("model.onnx", "model.pt"):
        out = tmp_path / f"pred_{model_file}.parquet"
        assert predict_main(["--model", str(run / model_file), "--data", str(shuffled),
                             "--out", str(out)]) == 0
        pred = pl.read_parquet(out).select([f"{c}_pred" for c in OUTPUT_COLUMNS]).to_numpy()
        x = src.select(list(AP)).to_numpy().astype(np.float32)
        ref = load_exported(run / "model.onnx").predict(x)
        assert np.abs(pred - ref).max() < 1e-4
    capsys.readouterr()
    lacking = tmp_path / "lacking.parquet"
    src.drop("psi_rad").write_parquet(lacking)
    assert predict_main(["--model", str(run / "model.onnx"), "--data", str(lacking), "--out",
                         str(tmp_path / "p.parquet")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "psi_rad" in err[0]


@pytest.mark.parametrize("args, needle", [
    (["--noise", "typcal"], "unknown noise profile 'typcal'"),
    (["--inputs", "autopilot", "--frame", "heading"], "v_n_mps"),
])
def test_train_bad_noise_or_inputs_the_data_lacks_is_one_line_exit_2(tmp_path, capsys, args, needle):
    data = tmp_path / "trims.parquet"
    df = make_synthetic_trims(100, seed=0)
    if needle == "v_n_mps":   # no ground velocity and nothing to derive it from
        df = df.drop("v_n_mps", "v_e_mps", "v_d_mps", "u_b_mps", "w_b_mps").with_columns(u_b_mps=pl.lit(1.0))
    df.write_parquet(data)
    assert train_main(["--data", str(data), "--out", str(tmp_path / "run"), "--epochs", "1", "--no-progress",
                       *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0] and "Traceback" not in err[0]
    assert not (tmp_path / "run").exists()


def test_noisy_split_fresh_training_draws_fixed_evaluation_draws():
    from cnn.noisy import NoisySplit

    df = make_synthetic_trims(300, seed=1, failed_fraction=0.0)
    ids = df["sample_id"].to_numpy()
    masks = {"train": ids < 200, "test": ids >= 200}
    parts = NoisySplit.from_frame(df, masks, "typical", seed=4)
    e1, e2 = parts.frame("train", "train", 1), parts.frame("train", "train", 2)
    assert not e1["v_n_mps"].equals(e2["v_n_mps"])                       # augmentation: new each epoch
    assert parts.frame("test")["v_n_mps"].equals(parts.frame("test")["v_n_mps"])   # evaluation: fixed
    assert parts.frame("test", scale=0.0).equals(parts.parts["test"])
    assert NoisySplit.from_frame(df, masks, "none", seed=4).frame("train", "train", 3).equals(
        parts.parts["train"])
