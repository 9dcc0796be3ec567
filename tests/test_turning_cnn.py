"""The CNNs for flights that turn: the ``autopilot_turning`` input set (`cnn.inputs`) and the
windowed CNN's training windows from every detected piece (`evaluation.flight_windows`,
``pieces='all'``).

References: the body rates p, q, r are body-axis quantities, so turning a whole scenario
about the vertical (heading and ground velocity by the same angle, the rates unchanged) must
turn a heading-frame estimator's output by that angle (to float32 round-off, 2e-4 m/s as
for the autopilot set), and a network that takes the rates must respond to them (an untrained
network's output moves by far more than round-off when r changes by 0.3 rad/s; the check
fails on the plain autopilot set, which has no rates). Windows: a synthetic coordinated orbit
(heading rate g tan(phi) / V, the detector's reference kinematics) has no straight segment,
so the straight-only windows are refused while every piece gives the windows that tile the
orbit piece, each with the mean of its samples' known total wind as target (1e-5 m/s:
float32 targets of a 10-s block mean).
"""
from __future__ import annotations

import math

import numpy as np
import polars as pl
import pytest
import torch

from cnn.framing import build_estimator, features_np
from cnn.inputs import feature_names, get_input_set
from cnn.model import build_model
from cnn.windowed import WINDOW_COLUMNS
from evaluation.flight_windows import dataset
from evaluation.train_windowed import build_parser
from wind_factory import dataset as ds
from wind_factory.flight.segments import detect_kinds

G = 9.80665
RATE = 50.0


def _scenarios(columns, n=400, seed=0):
    rng = np.random.default_rng(seed)
    d = {c: rng.uniform(-0.1, 0.1, n) for c in columns}
    d.update(airspeed_mps=rng.uniform(20, 35, n), v_n_mps=rng.uniform(-30, 30, n),
             v_e_mps=rng.uniform(-30, 30, n), v_d_mps=rng.uniform(-3, 3, n),
             psi_rad=rng.uniform(-math.pi, math.pi, n), altitude_m=rng.uniform(100, 2000, n),
             throttle=rng.uniform(0.2, 0.8, n))
    for c in ("p_radps", "q_radps", "r_radps"):
        if c in columns:
            d[c] = rng.uniform(-0.35, 0.35, n)
    return np.stack([d[c] for c in columns], 1)


def _model(columns):
    torch.manual_seed(0)
    feats = feature_names(columns, "heading")
    net = build_model("cnn", outputs="joint", n_inputs=len(feats), conv1_kernel=len(feats))
    model = build_estimator(columns, "heading", net)
    f = features_np(model, _scenarios(columns, 2000, seed=1))
    net.set_standardization(f.mean(0), f.std(0), [0.5, -1.0, 0.2], [4.0, 4.0, 1.0])
    return model.eval()


def _predict(model, x):
    with torch.no_grad():
        return model(torch.from_numpy(x.astype(np.float32))).double().numpy()


def test_autopilot_turning_is_autopilot_plus_body_rates_in_the_heading_frame():
    ap, turning = get_input_set("autopilot"), get_input_set("autopilot_turning")
    assert turning.columns == ap.columns + ("p_radps", "q_radps", "r_radps")
    assert set(turning.columns) <= set(ds.SCHEMA) and turning.frame == "heading"
    feats = feature_names(turning.columns, "heading")
    assert {"p_radps", "q_radps", "r_radps"} <= set(feats) and len(feats) == len(turning.columns) - 1
    cols = turning.columns
    model = _model(cols)
    x = _scenarios(cols)
    y = _predict(model, x)
    i_n, i_e, i_p = cols.index("v_n_mps"), cols.index("v_e_mps"), cols.index("psi_rad")
    for delta in (0.7, -2.3):
        xr = x.copy()
        c, s = math.cos(delta), math.sin(delta)
        xr[:, i_n], xr[:, i_e] = c * x[:, i_n] - s * x[:, i_e], s * x[:, i_n] + c * x[:, i_e]
        xr[:, i_p] = x[:, i_p] + delta                          # the rates are body axes: unchanged
        expect = np.stack([c * y[:, 0] - s * y[:, 1], s * y[:, 0] + c * y[:, 1], y[:, 2]], 1)
        assert np.abs(_predict(model, xr) - expect).max() < 2e-4


@pytest.mark.parametrize("name, responds", [("autopilot_turning", True), ("autopilot", False)])
def test_the_rates_reach_the_network_and_the_check_fails_without_them(name, responds):
    cols = get_input_set(name).columns
    model = _model(cols)
    x = _scenarios(get_input_set("autopilot_turning").columns)
    full = get_input_set("autopilot_turning").columns
    sel = [full.index(c) for c in cols]
    y = _predict(model, x[:, sel])
    x2 = x.copy()
    x2[:, full.index("r_radps")] += 0.3
    moved = np.abs(_predict(model, x2[:, sel]) - y).max()
    assert bool(moved > 1e-3) == responds, moved


def _orbit_log(duration_s=110.0, bank_deg=20.0, V=25.0, wind=(5.0, -3.0, 0.4)):
    """A coordinated orbit from the first sample (no straight leg), a total wind = steady +
    a 0.8 m/s north gust of period 13 s (known per sample)."""
    n = int(round(duration_s * RATE))
    t = np.arange(1, n + 1) / RATE
    phi = np.full(n, math.radians(bank_deg))
    psi = 0.3 + np.cumsum(G * np.tan(phi) / V) / RATE
    gust = 0.8 * np.sin(2 * math.pi * t / 13.0)
    d = {c: np.zeros(n) for c in WINDOW_COLUMNS}
    d.update(airspeed_mps=np.full(n, V), v_n_mps=wind[0] + V * np.cos(psi), v_e_mps=wind[1] + V * np.sin(psi),
             v_d_mps=np.full(n, wind[2]), phi_rad=phi, theta_rad=np.full(n, 0.05),
             psi_rad=(psi + math.pi) % (2 * math.pi) - math.pi, altitude_m=np.full(n, 150.0),
             throttle=np.full(n, 0.5))
    d.update(flight_id=np.zeros(n, dtype=np.int64), time_s=t, true_wind_n_mps=wind[0] + gust,
             true_wind_e_mps=np.full(n, wind[1]), true_wind_d_mps=np.full(n, wind[2]))
    return pl.DataFrame(d), wind[0] + gust


def test_windows_from_every_piece_tile_an_orbit_with_the_mean_total_wind():
    log, wind_n = _orbit_log()
    with pytest.raises(ValueError, match="no window fits in the detected segments"):
        dataset(log, 10.0, 100, 10)                                 # straight only: none in an orbit
    pieces = detect_kinds(log)[0]
    assert [p.kind for p in pieces] == ["orbit"]
    X, y, fid = dataset(log, 10.0, 100, 10, pieces="all")
    a, b = round(pieces[0].i_start / 5), round(pieces[0].i_end / 5)    # model-rate span (10 Hz)
    starts = list(range(a, b - 100 + 1, 10))
    assert X.shape == (len(starts), len(WINDOW_COLUMNS), 100) and (fid == 0).all()
    expect = np.array([wind_n[5 * s:5 * (s + 100)].mean() for s in starts])
    assert np.abs(y[:, 0] - expect).max() < 1e-5
    assert np.abs(y[:, 1:] - np.array([-3.0, 0.4])).max() < 1e-5
    with pytest.raises(ValueError, match="unknown pieces 'orbits'"):
        dataset(log, 10.0, 100, 10, pieces="orbits")


def test_train_flight_cnn_takes_pieces():
    p = build_parser()
    assert p.parse_args(["--flights", "F", "--out", "O"]).pieces == "straight"
    assert p.parse_args(["--flights", "F", "--out", "O", "--pieces", "all"]).pieces == "all"
