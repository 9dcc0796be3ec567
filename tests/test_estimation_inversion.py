"""Model inversion and the error-propagation floor (wind_factory.estimation).

References: noise-free in-house trims (the inversion must return their wind to 1e-6 m/s:
the truth is an exact solution of the fit, and Gauss-Newton converges quadratically to
it); `dynamics.derivatives` at earth-relative states in wind (the inversion's residual is a
second, wind-free route to the same accelerations: 1e-9); the Monte-Carlo RMSE of the
inversion itself under small noise (the floor is its first-order covariance, computed by
null-space algebra instead: 1500 rows give a 2 % standard error on an RMSE, so 10 %).
"""

import numpy as np
import polars as pl
import pytest

from wind_factory import dataset as ds
from wind_factory.estimation import error_covariance, floor_rmse, model_inversion, wind_triangle_frame
from wind_factory.estimation.inversion import UNKNOWNS, trim_residual
from wind_factory.factory.sampling import SamplingConfig, sample_specs
from wind_factory.model.airframe import load_airframe
from wind_factory.model.dynamics import derivatives
from wind_factory.model.frames import ned_to_body
from wind_factory.sensors import apply_noise, load_profile
from wind_factory.trim import make_solver

WIND = ["wind_n_mps", "wind_e_mps", "wind_d_mps"]


@pytest.fixture(scope="module")
def trims():
    rows = []
    for k, lateral in enumerate(("sideslip", "crab")):
        specs = sample_specs(SamplingConfig(track_mode="uniform", lateral=lateral), 1, range(1000))
        for i, r in enumerate(make_solver(backend="inhouse", method="batched").solve_many(specs)):
            row = r.as_row()
            row.update(sample_id=k * 1000 + i, aircraft="maraal", backend="inhouse", fidelity="paper")
            rows.append(row)
    return ds.frame_from_rows(rows).filter(pl.col("converged"))


@pytest.mark.parametrize("drop", [None, "airspeed_mps"])
def test_inversion_is_exact_on_noise_free_trims(trims, drop):
    f = trims if drop is None else trims.drop(drop)
    r = model_inversion(f, load_profile("typical"))
    assert r.converged.all()
    assert np.max(np.abs(r.wind - trims.select(WIND).to_numpy())) < 1e-6
    assert np.max(np.abs(r.state[:, 1] - trims["alpha_rad"].to_numpy())) < 1e-8
    assert np.max(np.abs(r.state[:, 2] - trims["beta_rad"].to_numpy())) < 1e-8


def test_trim_residual_is_the_dynamics_in_wind():
    """At random (non-trim) air-relative states, with a random wind and heading, the
    earth-relative body velocity v_b = v_air_b + C_bn w fed to `dynamics.derivatives`
    gives the same six accelerations as the wind-free residual of the inversion."""
    rng = np.random.default_rng(0)
    n = 200
    s = np.stack([rng.uniform(18, 36, n), rng.uniform(-0.1, 0.15, n), rng.uniform(-0.3, 0.3, n),
                  rng.uniform(-0.5, 0.5, n), rng.uniform(-0.2, 0.3, n), rng.uniform(100, 2000, n),
                  rng.uniform(-0.3, 0.3, n), rng.uniform(-0.2, 0.2, n), rng.uniform(-0.3, 0.3, n),
                  rng.uniform(0, 1, n)], 1)
    psi = rng.uniform(-np.pi, np.pi, n)
    wind = rng.normal(0, 5, (n, 3))
    V, a, b = s[:, 0], s[:, 1], s[:, 2]
    v_air = np.stack([V * np.cos(a) * np.cos(b), V * np.sin(b), V * np.sin(a) * np.cos(b)], 1)
    v_b = v_air + ned_to_body(wind, s[:, 3], s[:, 4], psi)
    state = np.zeros((n, 12))
    state[:, :3], state[:, 6], state[:, 7], state[:, 8], state[:, 11] = v_b, s[:, 3], s[:, 4], psi, -s[:, 5]
    af = load_airframe("maraal")
    ref = derivatives(state, s[:, 6:10], wind, af, alphadot_iterations=0)[:, :6]
    assert np.max(np.abs(trim_residual(af, s) - ref)) < 1e-9
    assert list(UNKNOWNS[:3]) == ["airspeed_mps", "alpha_rad", "beta_rad"]


def test_floor_is_the_first_order_rmse_of_the_inversion(trims):
    f = trims.head(1500)
    truth = f.select(WIND).to_numpy()
    prof = load_profile("typical").scaled(0.5)
    floor = floor_rmse(error_covariance(f, prof))
    r = model_inversion(apply_noise(f, "typical", seed=9, scale=0.5), prof)
    rmse = np.sqrt(np.mean((r.wind - truth) ** 2, axis=0))
    for i, c in enumerate(("north", "east", "down")):
        assert rmse[i] == pytest.approx(floor[c], rel=0.10), c
    # and the triangle, which ignores the flow angles, is far above it in the vertical
    tri = wind_triangle_frame(apply_noise(f, "typical", seed=9, scale=0.5)) - truth
    assert np.sqrt(np.mean(tri[:, 2] ** 2)) > 3 * floor["down"]


def test_inversion_needs_the_ground_velocity_and_heading(trims):
    with pytest.raises(ValueError, match="psi_rad"):
        model_inversion(trims.drop("psi_rad"), load_profile("typical"))


def test_throttle_is_left_out_on_other_physics_levels(trims):
    """Rows of another fidelity (JSBSim's full level: a propeller) would bend the fit through
    the in-house thrust map; the throttle is then left out and the trim equations determine
    it: still exact on these (in-house) rows."""
    from wind_factory.estimation.inversion import trusted_columns

    assert "throttle" in trusted_columns(trims)[0] and trusted_columns(trims)[1] is None
    full = trims.with_columns(pl.lit("full").alias("fidelity"))
    cols, note = trusted_columns(full)
    assert "throttle" not in cols and "thrust" in note
    r = model_inversion(full, load_profile("typical"), airframe=load_airframe("maraal"))
    assert r.columns == cols and r.note == note
    assert np.max(np.abs(r.wind - trims.select(WIND).to_numpy())) < 1e-6
    assert np.max(np.abs(r.state[:, 9] - trims["throttle"].to_numpy())) < 1e-8


def test_full_level_rows_are_inverted_with_the_full_levels_thrust_law(trims):
    """By name, full-level rows get the in-house airframe with the propeller of the thrust
    family (`airframe_for_rows`), and then the throttle is a measurement again."""
    from wind_factory.estimation.inversion import airframe_for_rows, trusted_columns

    full = trims.with_columns(pl.lit("full").alias("fidelity"))
    af = airframe_for_rows("maraal", full)
    assert af.thrust.propeller_fraction == 1.0
    assert airframe_for_rows("maraal", trims).thrust.propeller_fraction == 0.0
    assert "throttle" in trusted_columns(full, None, af)[0]
    assert "throttle" not in trusted_columns(full, None, load_airframe("maraal"))[0]


@pytest.fixture(scope="module")
def propeller_trims():
    """In-house trims flown with the full level's propeller thrust law and labelled
    'full': rows whose thrust law the full level has, with the inversion exact on them."""
    from dataclasses import replace

    solver = make_solver(backend="inhouse", method="batched")
    solver.airframe = replace(load_airframe("maraal", fidelity="paper"),
                              thrust=load_airframe("maraal", fidelity="full").thrust)
    specs = sample_specs(SamplingConfig(track_mode="uniform", lateral="sideslip"), 3, range(1500))
    rows = []
    for i, r in enumerate(solver.solve_many(specs)):
        row = r.as_row()
        row.update(sample_id=i, aircraft="maraal", backend="inhouse", fidelity="full")
        rows.append(row)
    return ds.frame_from_rows(rows).filter(pl.col("converged"))


def test_floor_and_inversion_share_the_model_per_fidelity(trims, propeller_trims):
    """One choice (`model_for_rows`) for both: paper rows get the paper thrust law with the
    throttle, full rows the propeller with the throttle; the inversion reports the columns
    the choice made."""
    from wind_factory.estimation.inversion import model_for_rows

    for frame, fraction in ((trims, 0.0), (propeller_trims, 1.0)):
        chosen = model_for_rows(frame)
        assert chosen.airframe.thrust.propeller_fraction == fraction and "throttle" in chosen.columns
        r = model_inversion(frame.head(50), load_profile("typical"))
        assert r.columns == chosen.columns
        assert np.max(np.abs(r.wind - frame.head(50).select(WIND).to_numpy())) < 1e-6


def test_floor_on_full_level_rows_is_the_inversions_rmse(propeller_trims):
    """On full-level rows the floor is the first-order RMSE of the inversion that runs there
    (Monte-Carlo, 1500 rows, 10 % as above; measured at this commit N/E/D floor
    0.192/0.187/0.097, inversion 0.195/0.182/0.094 m/s). The floor of the paper airframe
    without the throttle (the choice before) misses the down component by more than 10 %
    (0.110), so the check tells the two apart."""
    f = propeller_trims
    truth = f.select(WIND).to_numpy()
    prof = load_profile("typical").scaled(0.5)
    r = model_inversion(apply_noise(f, "typical", seed=9, scale=0.5), prof)
    assert r.converged.all()
    rmse = np.sqrt(np.mean((r.wind - truth) ** 2, axis=0))
    floor = floor_rmse(error_covariance(f, prof))
    for i, c in enumerate(("north", "east", "down")):
        assert rmse[i] == pytest.approx(floor[c], rel=0.10), c
    before = floor_rmse(error_covariance(f, prof, airframe=load_airframe("maraal", fidelity="paper")))
    assert before["down"] != pytest.approx(rmse[2], rel=0.10)
