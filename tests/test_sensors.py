"""Sensor noise profiles and their draws (wind_factory.sensors).

References: the profile's own standard deviations (the draws must reproduce them: the
sample standard deviation of 1e5 draws has a relative standard error of 1/sqrt(2e5) =
0.22 %, so the 3 % tolerance of the issue is ~13 standard errors and catches any wrong
factor: a variance used as a sigma, degrees as radians, a missing term), the normal
distribution (Kolmogorov-Smirnov), and the geometry of the derived columns (recomputed
with numpy from the noisy primaries).
"""

import math

import numpy as np
import polars as pl
import pytest
from scipy import stats

from wind_factory.model.frames import ned_to_body_components
from wind_factory.sensors import (
    BUNDLED,
    KINDS,
    PERTURBABLE_COLUMNS,
    NoiseProfileError,
    apply_noise,
    derive_seed,
    load_profile,
    noised_columns,
    profile_from_dict,
    standard_normal,
)

N = 100_000


def _frame(n=N, seed=0):
    rng = np.random.default_rng(seed)
    d = {"sample_id": np.arange(n, dtype=np.int64),
         "airspeed_mps": rng.uniform(20, 35, n), "altitude_m": rng.uniform(100, 2000, n),
         "v_n_mps": rng.uniform(-30, 30, n), "v_e_mps": rng.uniform(-30, 30, n),
         "v_d_mps": rng.uniform(-3, 3, n),
         "phi_rad": rng.uniform(-0.3, 0.3, n), "theta_rad": rng.uniform(-0.2, 0.2, n),
         "psi_rad": rng.uniform(-3.0, 3.0, n),
         "elevator_rad": rng.uniform(-0.2, 0.1, n), "aileron_rad": rng.uniform(-0.1, 0.1, n),
         "rudder_rad": rng.uniform(-0.1, 0.1, n), "throttle": rng.uniform(0.1, 0.9, n)}
    d["elevator_cmd"] = d["elevator_rad"] / 0.436
    d["gamma_rad"] = np.arctan2(-d["v_d_mps"], np.hypot(d["v_n_mps"], d["v_e_mps"]))
    u, v, w = ned_to_body_components(d["v_n_mps"], d["v_e_mps"], d["v_d_mps"], d["phi_rad"], d["theta_rad"],
                                     d["psi_rad"])
    d.update(u_b_mps=u, v_b_mps=v, w_b_mps=w)
    return pl.DataFrame(d)


@pytest.mark.parametrize("name", ["typical", "conservative"])
def test_sample_std_matches_profile_over_1e5_draws(name):
    """Each row is its own flight, so a sample's error has the combined standard deviation
    sqrt(white^2 + offset^2 + (scale x)^2) (`NoiseProfile.total_sigma`)."""
    prof = load_profile(name)
    f = _frame()
    g = apply_noise(f, prof, seed=11)
    for col in prof.columns:
        err = g[col].to_numpy() - f[col].to_numpy()
        if col == "psi_rad":
            err = (err + np.pi) % (2 * np.pi) - np.pi
        x = f[col].to_numpy()
        expected = np.sqrt(np.mean(np.asarray(prof.total_sigma(col, x)) ** 2))
        assert err.std() == pytest.approx(expected, rel=0.03), col
        assert abs(err.mean()) < 5 * expected / math.sqrt(N), col


def test_flight_biases_are_constant_within_a_flight_and_white_noise_is_not():
    """1000 flights x 100 samples of a constant signal: within a flight the heading error
    varies only by the white term; the flight means scatter by the offset term."""
    prof = load_profile("typical")
    n_f, n_s = 1000, 100
    f = pl.DataFrame({"flight_id": np.repeat(np.arange(n_f), n_s), "psi_rad": np.zeros(n_f * n_s),
                      "elevator_rad": np.zeros(n_f * n_s)})
    g = apply_noise(f, prof, seed=3, flight_column="flight_id")
    e = g["psi_rad"].to_numpy().reshape(n_f, n_s)
    within = (e - e.mean(1, keepdims=True)).std() * math.sqrt(n_s / (n_s - 1))
    assert within == pytest.approx(prof.sigma("psi_rad", "white"), rel=0.03)
    assert e.mean(1).std() == pytest.approx(prof.sigma("psi_rad", "offset"), rel=0.10)
    de = g["elevator_rad"].to_numpy().reshape(n_f, n_s)  # offset only: one value per flight
    assert np.all(de == de[:, :1])
    assert de[:, 0].std() == pytest.approx(prof.sigma("elevator_rad", "offset"), rel=0.10)


def test_draws_are_normal_and_independent():
    z = standard_normal(5, 1, 2, np.arange(N), 0)
    assert stats.kstest(z, "norm").pvalue > 1e-3
    z2 = standard_normal(5, 1, 3, np.arange(N), 0)   # another channel
    z3 = standard_normal(6, 1, 2, np.arange(N), 0)   # another seed
    for other in (z2, z3):
        assert abs(np.corrcoef(z, other)[0, 1]) < 0.015  # 5 standard errors of 1/sqrt(N)
    assert abs(np.corrcoef(z[:-1], z[1:])[0, 1]) < 0.015  # neighbouring keys
    assert derive_seed(1, "train", 0) != derive_seed(1, "train", 1) != derive_seed(1, "eval")


def test_seeded_reproducible_and_independent_of_row_order_and_subset():
    f = _frame(2000)
    a = apply_noise(f, "typical", seed=7)
    assert a.equals(apply_noise(f, "typical", seed=7))
    assert not a.equals(apply_noise(f, "typical", seed=8))
    perm = np.random.default_rng(1).permutation(f.height)
    shuffled = apply_noise(f[perm], "typical", seed=7).sort("sample_id")
    assert shuffled.equals(a)
    sub = apply_noise(f.filter(pl.col("sample_id") % 3 == 0), "typical", seed=7)
    assert sub.equals(a.filter(pl.col("sample_id") % 3 == 0))


def test_derived_columns_follow_the_noisy_measurements_and_commands_stay_exact():
    f = _frame(500)
    g = apply_noise(f, "conservative", seed=2)
    vn, ve, vd = (g[c].to_numpy() for c in ("v_n_mps", "v_e_mps", "v_d_mps"))
    assert np.allclose(g["gamma_rad"].to_numpy(), np.arctan2(-vd, np.hypot(vn, ve)), atol=1e-15)
    u, v, w = ned_to_body_components(vn, ve, vd,
                                     *(g[c].to_numpy() for c in ("phi_rad", "theta_rad", "psi_rad")))
    for c, ref in zip(("u_b_mps", "v_b_mps", "w_b_mps"), (u, v, w), strict=True):
        assert np.allclose(g[c].to_numpy(), ref, atol=1e-12)
    assert not np.allclose(g["gamma_rad"].to_numpy(), f["gamma_rad"].to_numpy())
    assert g["elevator_cmd"].equals(f["elevator_cmd"])           # the command is known exactly
    assert not g["elevator_rad"].equals(f["elevator_rad"])       # the deflection it gives is not
    assert g["psi_rad"].max() < math.pi and g["psi_rad"].min() >= -math.pi


def test_none_profile_scale_zero_and_scale_two():
    f = _frame(5000)
    assert apply_noise(f, "none", seed=1).equals(f)
    assert apply_noise(f, "typical", seed=1, scale=0.0).equals(f)
    e1 = apply_noise(f, "typical", seed=1)["v_n_mps"] - f["v_n_mps"]
    e2 = apply_noise(f, "typical", seed=1, scale=2.0)["v_n_mps"] - f["v_n_mps"]
    assert np.allclose(e2.to_numpy(), 2 * e1.to_numpy())
    assert noised_columns(f.drop("throttle"), load_profile("typical")).count("throttle") == 0


def test_ground_velocity_is_derived_for_frames_without_it():
    f = _frame(50)
    old = f.drop("v_n_mps", "v_e_mps", "v_d_mps")
    g = apply_noise(old, "none", seed=0)
    for c in ("v_n_mps", "v_e_mps", "v_d_mps"):
        assert np.allclose(g[c].to_numpy(), f[c].to_numpy(), atol=1e-12)


def test_bundled_profiles_cite_every_sigma_and_conservative_is_looser():
    typ, con = load_profile("typical"), load_profile("conservative")
    assert load_profile("none").terms == () and set(BUNDLED) == {"none", "typical", "conservative", "field"}
    for p in (typ, con):
        assert set(p.columns) == set(PERTURBABLE_COLUMNS)
        assert all(len(t.source) > 20 for t in p.terms)
    for col in PERTURBABLE_COLUMNS:
        for k in KINDS:
            assert con.sigma(col, k) >= typ.sigma(col, k), (col, k)
    assert typ.sigma("psi_rad", "offset") == pytest.approx(math.radians(1.0))   # sigma_deg converted


@pytest.mark.parametrize("doc, match", [
    ({"name": "x", "airspeed_mps": {"white": {"sigma": 1.0}}}, "no source"),
    ({"name": "x", "airspeed": {"white": {"sigma": 1.0, "source": "s"}}}, "unknown column 'airspeed'"),
    ({"name": "x", "airspeed_mps": {"white": {"sigma_deg": 1.0, "source": "s"}}}, "sigma_deg"),
    ({"name": "x", "airspeed_mps": {"white": {"sigma": -1.0, "source": "s"}}}, ">= 0"),
    ({"name": "x", "airspeed_mps": {"drift": {"sigma": 1.0, "source": "s"}}}, "unknown term"),
    ({"airspeed_mps": {}}, "missing 'name'"),
])
def test_bad_profiles_are_refused_in_one_line(doc, match):
    with pytest.raises(NoiseProfileError, match=match) as e:
        profile_from_dict(doc)
    assert "\n" not in str(e.value)


def test_unknown_profile_name_and_files(tmp_path):
    with pytest.raises(NoiseProfileError, match="unknown noise profile 'typcal'"):
        load_profile("typcal")
    with pytest.raises(NoiseProfileError, match="not found"):
        load_profile(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = [")
    with pytest.raises(NoiseProfileError, match="invalid TOML"):
        load_profile(bad)
    good = tmp_path / "mine.toml"
    good.write_text('name = "mine"\n[v_n_mps]\nwhite = { sigma = 0.2, source = "my receiver" }\n')
    assert load_profile(good).sigma("v_n_mps", "white") == 0.2
