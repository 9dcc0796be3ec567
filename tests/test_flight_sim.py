"""Time-domain flights on JSBSim: the log's truth is self-consistent, the steady wind is the
one set, flights are deterministic whatever the worker count, and the specific force is
what a resting accelerometer reads. Short flights (10-40 s of simulated time; a JSBSim
step of Maraal costs ~5 us, a flight runs at ~400x real time)."""

import math

import numpy as np
import polars as pl
import pytest

from wind_factory.flight import log as flog
from wind_factory.flight.fleet import Randomize, flight_config, fly_many
from wind_factory.flight.mission import build_mission
from wind_factory.flight.simulate import FlightConfig, FlightError, Simulator, step_layout
from wind_factory.model.frames import body_to_ned, ned_to_body

SHORT = build_mission([{"track_deg": 30, "airspeed_mps": 25, "altitude_m": 150, "duration_s": 12},
                       {"track_deg": 120, "airspeed_mps": 27, "climb_rate_mps": 1.5, "duration_s": 12}])


@pytest.fixture(scope="module")
def sim():
    return Simulator()


@pytest.fixture(scope="module")
def turbulent(sim):
    return sim.fly(FlightConfig(mission=SHORT, wind_ned_mps=(3.0, -4.0, 0.4), turbulence="moderate", seed=7))


def test_log_has_the_schema(turbulent):
    df, meta = turbulent
    flog.validate(df.schema, where="flight")
    assert df.height == int(SHORT.duration_s * 50)
    assert np.allclose(np.diff(df["time_s"].to_numpy()), 0.02)
    assert meta["sim_dt_s"] == pytest.approx(1 / 150) and meta["turbulence"]["severity"] == 4


def test_truth_wind_triangle_closes(turbulent):
    """true_v - C_nb^T v_air(true airspeed, alpha, beta) = total true wind. JSBSim computes
    its air data from the same state (all read after one run()); the residual is JSBSim's
    round-off through its own frames, < 1e-7 m/s (seen: 6e-9). Reading the state and the
    air data one step apart leaves ~0.1 m/s in moderate turbulence."""
    df, _ = turbulent
    V, a, b = (df[c].to_numpy() for c in ("true_airspeed_mps", "true_alpha_rad", "true_beta_rad"))
    v_air_b = np.stack([V * np.cos(a) * np.cos(b), V * np.sin(b), V * np.sin(a) * np.cos(b)], -1)
    v_air = body_to_ned(v_air_b, df["true_phi_rad"].to_numpy(), df["true_theta_rad"].to_numpy(),
                        df["true_psi_rad"].to_numpy())
    v = df.select("true_v_n_mps", "true_v_e_mps", "true_v_d_mps").to_numpy()
    w = df.select("true_wind_n_mps", "true_wind_e_mps", "true_wind_d_mps").to_numpy()
    assert np.abs(v - v_air - w).max() < 1e-7
    # the turbulence is really there (moderate: sigma ~1.5-2 m/s)
    assert (w - np.array([3.0, -4.0, 0.4])).std(axis=0).min() > 0.3


def test_steady_wind_columns_equal_the_set_wind(turbulent):
    df, _ = turbulent
    ws = df.select("true_wind_steady_n_mps", "true_wind_steady_e_mps", "true_wind_steady_d_mps").to_numpy()
    assert np.abs(ws - np.array([3.0, -4.0, 0.4])).max() < 1e-12


def test_pure_east_wind_turns_the_turbulence_axes(sim):
    """JSBSim's turbulence axes follow psiw, which it updates only when the steady north wind
    is non-zero: the boundary writes 1e-9 ft/s north (3e-10 m/s) so that it does."""
    from wind_factory.jsbsim.flight import FlightFDM, TurbulenceSetting
    from wind_factory.jsbsim.properties import P
    from wind_factory.jsbsim.state import Commands, InitialState
    f = FlightFDM("maraal", dt_s=1 / 120)
    f.start(InitialState(150, 0, 0, 0, 0.03, 0, u_b_mps=25, v_b_mps=0, w_b_mps=0.7),
            Commands(elevator_cmd=-0.1, aileron_cmd=0, rudder_cmd=0, throttle=0.6), (0.0, 5.0, 0.0),
            TurbulenceSetting("milspec", 7.7, 3), turbulence_seed=1, sim_seed=1)
    f.run()
    assert f.read(P.psiw) == pytest.approx(math.pi / 2, abs=1e-9)
    assert abs(f.read(P.wind_n_ic)) < 1e-9


def test_calm_level_flight_specific_force_is_minus_gravity(sim):
    """An accelerometer at rest in the air reads -g in body axes: (g sin theta, -g sin phi cos
    theta, -g cos phi cos theta). The tolerance 0.05 m/s^2 covers local gravity against
    standard gravity (< 0.3 %) and the calm-air autopilot's residual accelerations."""
    mission = build_mission([{"track_deg": 0, "airspeed_mps": 25, "altitude_m": 150, "duration_s": 10}])
    df, _ = sim.fly(FlightConfig(mission=mission, wind_ned_mps=(2.0, 1.0, 0.0)))
    g = 9.80665   # JSBSim's WGS84 J2 gravity at 52 deg N, 150 m: 9.81, within 0.05 of it
    th, ph = df["true_theta_rad"].to_numpy(), df["true_phi_rad"].to_numpy()
    f = df.select("true_specific_force_x_mps2", "true_specific_force_y_mps2",
                  "true_specific_force_z_mps2").to_numpy()
    expect = np.stack([g * np.sin(th), -g * np.sin(ph) * np.cos(th), -g * np.cos(ph) * np.cos(th)], -1)
    assert np.abs(f - expect).max() < 0.05   # gravity varies with latitude and height by < 0.3 %


def test_noise_free_measured_columns_copy_truth_and_derive(turbulent):
    df, _ = turbulent
    for c, t in flog.TRUTH_OF.items():
        assert df[c].equals(df[t].alias(c))
    vn, ve, vd = (df[c].to_numpy() for c in ("v_n_mps", "v_e_mps", "v_d_mps"))
    assert np.allclose(df["track_rad"].to_numpy(), np.mod(np.arctan2(ve, vn), 2 * np.pi))
    u = ned_to_body(np.stack([vn, ve, vd], -1), df["phi_rad"].to_numpy(), df["theta_rad"].to_numpy(),
                    df["psi_rad"].to_numpy())
    assert np.allclose(df["u_b_mps"].to_numpy(), u[:, 0])


def test_same_seed_same_log_different_seed_different(sim, turbulent):
    df, _ = turbulent
    again, _ = sim.fly(FlightConfig(mission=SHORT, wind_ned_mps=(3.0, -4.0, 0.4), turbulence="moderate",
                                    seed=7))
    other, _ = sim.fly(FlightConfig(mission=SHORT, wind_ned_mps=(3.0, -4.0, 0.4), turbulence="moderate",
                                    seed=8))
    assert df.equals(again)
    assert not np.allclose(df["true_wind_n_mps"].to_numpy(), other["true_wind_n_mps"].to_numpy())


@pytest.mark.slow
def test_workers_give_the_same_files(tmp_path):
    """Flight k depends only on the seed and k: 1 worker and 2 workers write identical bytes."""
    mission = build_mission([{"track_deg": 0, "airspeed_mps": 25, "altitude_m": 150, "duration_s": 6}])
    base = FlightConfig(mission=mission, turbulence="light", seed=3)
    rnd = Randomize(wind_h_max_mps=6.0, wind_v_max_mps=0.5, rotate_mission=True)
    cfgs = [flight_config(base, k, rnd) for k in range(3)]
    a = fly_many(cfgs, tmp_path / "w1", workers=1)
    b = fly_many(cfgs, tmp_path / "w2", workers=2)
    assert [p.read_bytes() for p in a] == [p.read_bytes() for p in b]
    winds = {c.wind_ned_mps for c in cfgs}
    assert len(winds) == 3
    # flight 2 alone (a run of 3 flights, or of 1) is the same flight
    c = fly_many([cfgs[2]], tmp_path / "alone", workers=1)
    assert c[0].read_bytes() == a[2].read_bytes()


def test_paper_fidelity_flies(sim):
    mission = build_mission([{"track_deg": 0, "airspeed_mps": 25, "altitude_m": 150, "duration_s": 5}])
    df, meta = sim.fly(FlightConfig(mission=mission, fidelity="paper", wind_ned_mps=(2.0, 0.0, 0.0)))
    assert meta["model"] == "maraal_paper"
    assert abs(df["true_airspeed_mps"][-1] - 25) < 0.05


def test_step_layout():
    assert step_layout(50.0) == (3, pytest.approx(1 / 150))
    assert step_layout(120.0) == (1, pytest.approx(1 / 120))
    assert step_layout(10.0) == (12, pytest.approx(1 / 120))


@pytest.mark.parametrize("changes, needle", [
    ({"wind_ned_mps": (20.0, 0.0, 0.0)}, "too strong"),
    ({"fidelity": "exact"}, "fidelity"),
    ({"turbulence": "storm"}, "turbulence level"),
    ({"aircraft": "no_such_plane"}, "unknown aircraft"),
])
def test_bad_config_is_one_line(sim, changes, needle):
    with pytest.raises((FlightError, ValueError)) as e:
        sim.fly(FlightConfig(mission=SHORT, **changes))
    assert needle in str(e.value) and "\n" not in str(e.value)


def test_typical_noise_on_a_log(turbulent):
    """The estimation issue's 'typical' profile on a flight log: GNSS velocity white noise
    0.05 m/s (u-blox NEO-M8), the truth and the commands untouched, the derived columns
    recomputed from the noisy velocity, and the noise of flight k keyed by (seed, k)."""
    from wind_factory.flight.noise import apply_noise
    df, _ = turbulent
    noisy = apply_noise(df, "typical", seed=7)
    e = (noisy["v_n_mps"] - noisy["true_v_n_mps"]).to_numpy()
    assert e.std() == pytest.approx(0.05, rel=0.1)          # 1200 samples: 2 % sampling error
    for c in flog.TRUTH_COLUMNS + ("elevator_cmd", "aileron_cmd", "rudder_cmd"):
        assert noisy[c].equals(df[c])
    vn, ve = noisy["v_n_mps"].to_numpy(), noisy["v_e_mps"].to_numpy()
    assert np.allclose(noisy["track_rad"].to_numpy(), np.mod(np.arctan2(ve, vn), 2 * np.pi))
    other = apply_noise(df.with_columns(pl.lit(1, dtype=pl.Int64).alias("flight_id")), "typical", seed=7)
    assert not np.allclose(other["v_n_mps"].to_numpy(), noisy["v_n_mps"].to_numpy())
    assert apply_noise(df, "typical", seed=7).equals(noisy)
