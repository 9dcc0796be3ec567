"""The autopilot, in calm air: it holds each leg's track within 2 deg and airspeed within
0.5 m/s once settled (issue 12), the altitude within 2 m on level legs and the climb rate
within 0.2 m/s on climbs, and beta stays near 0 (turn coordination) - over the default
mission and at the corners of the paper's envelope (20-35 m/s, 100-2000 m). The settled
label (flight.settled) is what 'once settled' means; these checks are what justify its
10 s settling time. A check that it fails when it should: with the yaw damper and ball
integrator designed for the wrong sign of the rudder's effect, beta is no longer held."""

import math
from dataclasses import replace

import numpy as np
import polars as pl
import pytest

from wind_factory.errors import FlightFailed
from wind_factory.flight.autopilot import DesignTargets, Linearization
from wind_factory.flight.mission import build_mission, default_mission
from wind_factory.flight.simulate import FlightConfig, Simulator

DEFAULT_TARGETS = DesignTargets()


@pytest.fixture(scope="module")
def sim():
    return Simulator()


def errors(df: pl.DataFrame) -> pl.DataFrame:
    s = df.filter(pl.col("mission_settled"))
    e_chi = np.degrees((s["track_rad"] - s["mission_track_rad"] + math.pi) % (2 * math.pi) - math.pi)
    return s.with_columns(pl.Series("e_chi_deg", e_chi),
                          (pl.col("true_airspeed_mps") - pl.col("mission_airspeed_mps")).alias("e_v"),
                          (pl.col("true_altitude_m") - pl.col("mission_altitude_m")).alias("e_h"),
                          (-pl.col("true_v_d_mps") - pl.col("mission_climb_rate_mps")).alias("e_hdot"))


def check_holds(df: pl.DataFrame) -> None:
    e = errors(df)
    assert e.height > 0.5 * df.height      # most of the flight is settled straight legs
    assert e["e_chi_deg"].abs().max() < 2.0
    assert e["e_v"].abs().max() < 0.5
    level = e.filter(pl.col("mission_altitude_m").is_not_nan())
    assert level["e_h"].abs().max() < 2.0
    assert e["e_hdot"].abs().max() < 0.2
    assert np.degrees(df["true_beta_rad"].abs().max()) < 8.0      # turns included
    assert np.degrees(e["true_beta_rad"].abs().max()) < 0.5


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["tecs", "classic"])
def test_default_mission_calm_air(sim, mode):
    df, _ = sim.fly(FlightConfig(wind_ned_mps=(4.0, -3.0, 0.5), longitudinal=mode))
    check_holds(df)
    assert df["mission_leg_index"].n_unique() == len(default_mission().legs)


@pytest.mark.parametrize("V, h", [(20.0, 100.0), (35.0, 100.0), (20.0, 2000.0), (35.0, 2000.0)])
def test_envelope_corners(sim, V, h):
    """Gains are designed at the first leg's trim and scheduled with dynamic pressure: a
    mission at each corner, with a 120 deg turn, a climb and a speed change of 3 m/s."""
    dv = -3.0 if V > 30 else 3.0
    mission = build_mission([
        {"track_deg": 0, "airspeed_mps": V, "altitude_m": h, "duration_s": 30},
        {"track_deg": 120, "airspeed_mps": V + dv, "climb_rate_mps": 1.5, "duration_s": 45},
        {"track_deg": 240, "airspeed_mps": V, "duration_s": 45},
    ])
    df, _ = sim.fly(FlightConfig(mission=mission, wind_ned_mps=(5.0, 3.0, 0.0)))
    check_holds(df)


def test_wrong_rudder_sign_loses_beta(sim):
    """The same design with the rudder's effect reversed (N_dr, Y_dr negated) feeds the yaw
    damper and the ball integrator the wrong way: beta is then no longer held near zero."""
    from wind_factory.flight import simulate as fsim

    class Flipped(Simulator):
        pass
    orig = fsim.design_gains

    def flipped(lin: Linearization, t: DesignTargets = DEFAULT_TARGETS):
        return orig(replace(lin, N_dr=-lin.N_dr, Y_dr=-lin.Y_dr), t)
    fsim.design_gains = flipped
    try:
        mission = build_mission([{"track_deg": 0, "airspeed_mps": 25, "altitude_m": 150, "duration_s": 10},
                                 {"track_deg": 150, "airspeed_mps": 25, "duration_s": 30}])
        try:
            df, _ = Flipped().fly(FlightConfig(mission=mission, wind_ned_mps=(4.0, 0.0, 0.0)))
            bad = np.degrees(df["true_beta_rad"].abs().max())
        except FlightFailed as exc:   # the simulator's own report of a diverged flight counts too
            assert "diverged" in str(exc)
            bad = math.inf
    finally:
        fsim.design_gains = orig
    assert bad > 8.0
