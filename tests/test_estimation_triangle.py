"""The wind triangle (wind_factory.estimation.triangle).

References: hand cases with the analytic errors of alpha = beta = 0 in still air
(anchors note: along the nose V (1 - cos alpha), vertical V sin alpha, lateral V sin beta),
and noise-free in-house trims, on which the ideal triangle must return the trimmed wind to
1e-9 m/s (the trim's kinematics are exact by construction: airspeed, ground velocity and
attitude are consistent to round-off, so any larger error is a frame or sign mistake).
"""

import math

import numpy as np
import polars as pl
import pytest

from wind_factory import dataset as ds
from wind_factory.estimation import (
    wind_triangle,
    wind_triangle_frame,
    wind_triangle_ideal,
    wind_triangle_ideal_frame,
)
from wind_factory.factory.sampling import SamplingConfig, sample_specs
from wind_factory.trim import make_solver


def test_still_air_level_flight_hand_case():
    """Still air, wings level, heading north, nose up by alpha (theta = alpha, gamma = 0):
    the ground velocity is (V, 0, 0) and the triangle's wind is the error itself."""
    V, a = 25.0, math.radians(5.0)
    w = wind_triangle(V, V, 0.0, 0.0, 0.0, a, 0.0)
    assert w == pytest.approx([V * (1 - math.cos(a)), 0.0, V * math.sin(a)], abs=1e-12)
    assert w[2] == pytest.approx(2.1789, abs=1e-4)          # a spurious 2.2 m/s sink at 5 deg
    assert np.allclose(wind_triangle_ideal(V, a, 0.0, V, 0.0, 0.0, 0.0, a, 0.0), 0.0, atol=1e-12)


def test_sideslip_and_heading_hand_case():
    """Still air, beta = 2 deg, alpha = 0, level, heading east: the air (= ground) velocity
    is V (cos b, sin b) in heading axes; the triangle errs by V sin b to the right of the
    nose (south) and by -V (1 - cos b) along it (east)."""
    V, b, psi = 30.0, math.radians(2.0), math.pi / 2
    vn, ve = -V * math.sin(b), V * math.cos(b)   # right of east is south
    w = wind_triangle(V, vn, ve, 0.0, 0.3, 0.0, psi)          # roll does not enter
    assert w == pytest.approx([-V * math.sin(b), -V * (1 - math.cos(b)), 0.0], abs=1e-12)
    assert abs(w[0]) == pytest.approx(1.047, abs=1e-3)        # 1 deg ~ 0.52 m/s at 30 m/s
    assert np.allclose(wind_triangle_ideal(V, 0.0, b, vn, ve, 0.0, 0.0, 0.0, psi), 0.0, atol=1e-12)


@pytest.fixture(scope="module")
def inhouse_trims():
    rows = []
    for lateral in ("sideslip", "crab"):
        cfg = SamplingConfig(track_mode="uniform", lateral=lateral)
        specs = sample_specs(cfg, 0, range(400))
        for i, r in enumerate(make_solver(backend="inhouse", method="batched").solve_many(specs)):
            row = r.as_row()
            row.update(sample_id=i, aircraft="maraal", backend="inhouse", fidelity="paper")
            rows.append(row)
    return ds.frame_from_rows(rows).filter(pl.col("converged"))


def test_ideal_triangle_is_exact_on_noise_free_inhouse_trims(inhouse_trims):
    f = inhouse_trims
    assert f.height > 600 and set(f["lateral_mode"].unique()) == {"sideslip", "crab"}
    truth = f.select("wind_n_mps", "wind_e_mps", "wind_d_mps").to_numpy()
    assert np.max(np.abs(wind_triangle_ideal_frame(f) - truth)) < 1e-9
    # alpha = beta = 0 is not exact: its error is the flow-angle part of the air velocity
    err = wind_triangle_frame(f) - truth
    crab = (f["lateral_mode"] == "crab").to_numpy()
    assert np.sqrt(np.mean(err[:, 2] ** 2)) > 0.1                  # vertical: V sin alpha
    assert np.sqrt(np.mean(err[~crab, :2] ** 2)) > 1.0             # sideslip: V sin beta
    V = f["airspeed_mps"].to_numpy()
    a, b = f["alpha_rad"].to_numpy(), f["beta_rad"].to_numpy()
    horizontal = np.hypot(err[:, 0], err[:, 1])
    # in a crab (beta = 0) the horizontal error is the nose-axis term only, V (1 - cos alpha)
    # rotated by pitch: bounded by V (1 - cos alpha) + V |sin alpha sin theta|
    th = f["theta_rad"].to_numpy()
    bound = V * (1 - np.cos(a)) + V * np.abs(np.sin(a) * np.sin(th)) + 1e-9
    assert np.all(horizontal[crab] <= bound[crab])
    assert np.all(np.abs(b[crab]) < 1e-9)


def test_frame_forms_name_missing_columns():
    with pytest.raises(ValueError, match="v_d_mps"):
        wind_triangle_frame(pl.DataFrame({"airspeed_mps": [1.0], "v_n_mps": [1.0], "v_e_mps": [0.0]}))


def test_triangle_holds_at_bank_30_deg():
    """A banked, pitched, sideslipping state (phi 30, theta 6, psi 120 deg; alpha 4, beta 1
    deg; 25 m/s) in wind (4, -6, 1): the air velocity is rotated body->NED by scipy's
    independent ZYX Euler rotation, the ground velocity is air + wind. The ideal triangle
    returns the wind to 1e-12 (it uses the full rotation, roll included); the alpha = beta =
    0 triangle errs by exactly V ((cos a - 1) x_b + sin a z_b) for beta = 0, whose horizontal
    part at bank phi is V sin a sin phi across the nose (0.87 m/s here at a = 4 deg): in a
    turn alpha shows up as a lateral wind error, which averages out over an orbit. Dropping
    the roll from the rotation breaks the ideal triangle by that much: the check can fail."""
    from scipy.spatial.transform import Rotation

    V, a, b = 25.0, math.radians(4.0), math.radians(1.0)
    phi, theta, psi = math.radians(30.0), math.radians(6.0), math.radians(120.0)
    wind = np.array([4.0, -6.0, 1.0])
    R = Rotation.from_euler("ZYX", [psi, theta, phi]).as_matrix()          # body -> NED
    air_b = V * np.array([math.cos(a) * math.cos(b), math.sin(b), math.sin(a) * math.cos(b)])
    vg = R @ air_b + wind
    w = wind_triangle_ideal(V, a, b, *vg, phi, theta, psi)
    assert w == pytest.approx(wind, abs=1e-12)
    # alpha = beta = 0 at beta = 0: the error is the air velocity's part off the body x axis
    air_b0 = V * np.array([math.cos(a), 0.0, math.sin(a)])
    vg0 = R @ air_b0 + wind
    err = wind_triangle(V, *vg0, phi, theta, psi) - wind
    expected = R @ (V * np.array([math.cos(a) - 1.0, 0.0, math.sin(a)]))
    assert err == pytest.approx(expected, abs=1e-12)
    y_h = R[:2, 1] / np.linalg.norm(R[:2, 1])                               # the wing's horizontal direction
    assert abs(err[:2] @ y_h) == pytest.approx(V * math.sin(a) * math.sin(phi), rel=0.02)
    assert abs(err[:2] @ y_h) == pytest.approx(0.872, abs=0.02)
    assert np.abs(wind_triangle_ideal(V, a, b, *vg, 0.0, theta, psi) - wind).max() > 0.8
