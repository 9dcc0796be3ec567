"""The windowed CNN module (cnn/windowed.py): shapes, the wind-triangle prior it corrects,
heading equivariance by construction, and the ONNX export against eager."""

import math

import numpy as np
import pytest
import torch

from cnn.windowed import WINDOW_COLUMNS, WindowedCNN, WindowedCNNConfig
from wind_factory.estimation import wind_triangle

COL = {c: i for i, c in enumerate(WINDOW_COLUMNS)}
DEFAULT_CONFIG = WindowedCNNConfig()


def random_windows(n=6, T=100, seed=0):
    """Straight-flight-like windows: heading, airspeed, velocities, attitude with jitter."""
    g = np.random.default_rng(seed)
    x = np.zeros((n, len(WINDOW_COLUMNS), T), np.float32)
    psi = g.uniform(-math.pi, math.pi, (n, 1)) + 0.02 * g.standard_normal((n, T))
    V = 25 + 0.5 * g.standard_normal((n, T))
    theta = 0.03 + 0.01 * g.standard_normal((n, T))
    wind = g.uniform(-6, 6, (n, 1, 3)) * np.array([1, 1, 0.2])
    x[:, COL["airspeed_mps"]] = V
    x[:, COL["psi_rad"]] = psi
    x[:, COL["theta_rad"]] = theta
    x[:, COL["phi_rad"]] = 0.02 * g.standard_normal((n, T))
    x[:, COL["v_n_mps"]] = V * np.cos(theta) * np.cos(psi) + wind[..., 0]
    x[:, COL["v_e_mps"]] = V * np.cos(theta) * np.sin(psi) + wind[..., 1]
    x[:, COL["v_d_mps"]] = -V * np.sin(theta) + wind[..., 2]
    x[:, COL["altitude_m"]] = 150 + g.standard_normal((n, T))
    x[:, COL["throttle"]] = 0.6
    x[:, COL["elevator_rad"]] = -0.05
    return x


def trained_like(cfg=DEFAULT_CONFIG):
    torch.manual_seed(0)
    m = WindowedCNN(cfg)
    with torch.no_grad():
        m.output_std.copy_(torch.tensor([0.3, 0.3, 0.4]))
    return m.eval()


def test_shapes_and_config_checks():
    m = trained_like()
    assert m(torch.from_numpy(random_windows())).shape == (6, 3)
    with pytest.raises(ValueError):
        WindowedCNNConfig(window=8)


def test_prior_is_the_wind_triangle():
    """With the correction switched off (last layer zero) the module returns the window mean
    of the estimation issue's wind triangle (an independent implementation) to float32."""
    x = random_windows()
    m = trained_like()
    with torch.no_grad():
        m.dense[-1].weight.zero_()
        m.dense[-1].bias.zero_()
        out = m(torch.from_numpy(x)).numpy()
    c = {k: x[:, i].astype(float) for k, i in COL.items()}
    ref = wind_triangle(c["airspeed_mps"], c["v_n_mps"], c["v_e_mps"], c["v_d_mps"], c["phi_rad"],
                        c["theta_rad"], c["psi_rad"]).mean(1)
    assert np.abs(out - ref).max() < 2e-4


def pitot_windows(n, seed, scale=1.08, T=30):
    """Windows whose airspeed reads ``scale`` x the true one (a mis-scaled pitot), with the
    true wind as target: the wind triangle is then wrong by (scale - 1) V along the nose."""
    g = np.random.default_rng(seed)
    x = random_windows(n=n, T=T, seed=seed)
    V = g.uniform(20, 30, (n, 1)) + 0.3 * g.standard_normal((n, T))
    psi, theta = x[:, COL["psi_rad"]], x[:, COL["theta_rad"]]
    wind = g.uniform(-6, 6, (n, 3)) * np.array([1, 1, 0.2])
    x[:, COL["v_n_mps"]] = V * np.cos(theta) * np.cos(psi) + wind[:, :1]
    x[:, COL["v_e_mps"]] = V * np.cos(theta) * np.sin(psi) + wind[:, 1:2]
    x[:, COL["v_d_mps"]] = -V * np.sin(theta) + wind[:, 2:]
    x[:, COL["airspeed_mps"]] = scale * V
    return x.astype(np.float32), wind.astype(np.float32)


def test_north_east_are_learnt_not_the_triangles():
    """Trained (evaluation.train_windowed.fit, the training code itself) on windows whose
    pitot reads 8 % high, the network corrects the horizontal too: on other windows of the
    same kind its north/east RMSE is under half the wind triangle's (which is off by
    0.08 V ~ 2 m/s along the nose) and its output differs from the triangle's by > 1 m/s.
    A network whose north/east were the triangle's (the old down-only mask) fails both."""
    from evaluation.train_windowed import fit
    torch.set_num_threads(1)
    cfg = WindowedCNNConfig(window=30)
    Xt, yt = pitot_windows(800, seed=1)
    Xv, yv = pitot_windows(300, seed=2)
    Xs, ys = pitot_windows(300, seed=3)
    model, _ = fit(lambda epoch: (Xt, yt), (Xv, yv), config=cfg, epochs=12, batch_size=64, lr=3e-3,
                   weight_decay=0.0, seed=0, log=lambda *_: None)
    with torch.no_grad():
        out = model(torch.from_numpy(Xs)).numpy()
        feats, prior, c, s = model.frame(torch.from_numpy(Xs))
    c, s = c[:, 0].numpy(), s[:, 0].numpy()
    tri = np.stack([c * prior[:, 0].numpy() - s * prior[:, 1].numpy(),
                    s * prior[:, 0].numpy() + c * prior[:, 1].numpy()], 1)
    rm_cnn = np.sqrt(np.mean((out[:, :2] - ys[:, :2]) ** 2, 0))
    rm_tri = np.sqrt(np.mean((tri - ys[:, :2]) ** 2, 0))
    assert rm_tri.min() > 0.8                          # the triangle is wrong here
    assert (rm_cnn < 0.5 * rm_tri).all(), (rm_cnn, rm_tri)
    assert np.sqrt(np.mean((out[:, :2] - tri) ** 2)) > 1.0


def test_heading_equivariance():
    """Turning the whole window (heading, ground velocity and so the wind) by 70 deg turns
    the estimate by 70 deg and leaves down alone: by construction, for any weights."""
    x = random_windows()
    m = trained_like()
    d = math.radians(70)
    y = x.copy()
    y[:, COL["psi_rad"]] = x[:, COL["psi_rad"]] + d
    vn, ve = x[:, COL["v_n_mps"]], x[:, COL["v_e_mps"]]
    y[:, COL["v_n_mps"]] = math.cos(d) * vn - math.sin(d) * ve
    y[:, COL["v_e_mps"]] = math.sin(d) * vn + math.cos(d) * ve
    with torch.no_grad():
        a, b = m(torch.from_numpy(x)).numpy(), m(torch.from_numpy(y)).numpy()
    rot = np.stack([math.cos(d) * a[:, 0] - math.sin(d) * a[:, 1],
                    math.sin(d) * a[:, 0] + math.cos(d) * a[:, 1], a[:, 2]], 1)
    assert np.abs(b - rot).max() < 1e-4
    # and it is not trivially so: a plain rotation of the input without the output differs
    assert np.abs(b - a).max() > 0.5


def test_onnx_export_matches_eager(tmp_path):
    import onnxruntime as ort

    from evaluation.train_windowed import export_onnx, model_metadata
    m = trained_like()
    p = export_onnx(m, tmp_path / "m.onnx", model_metadata(m))
    sess = ort.InferenceSession(str(p), providers=["CPUExecutionProvider"])
    x = random_windows(n=9)
    out = sess.run(None, {"inputs_si": x})[0]
    with torch.no_grad():
        ref = m(torch.from_numpy(x)).numpy()
    assert np.abs(out - ref).max() < 1e-4
    import json
    meta = json.loads(sess.get_modelmeta().custom_metadata_map["wind_factory"])
    assert meta["kind"] == "windowed" and meta["input_columns"] == list(WINDOW_COLUMNS)
