"""Orbit legs and the bundled loiter / survey missions (wind_factory.flight.mission), the
autopilot's L1 loiter guidance (flight.autopilot) and the orbit truth labels.

References: the default radius formula R = Vg_max^2 / (g tan(0.8 phi_max)) evaluated by hand
for Maraal's case of the issue (25 m/s in 8 m/s of wind, 25-deg bank limit: 305 m, inside
the issue's 250-300 m estimate's neighbourhood); the circle a loiter flight must fly is the
mission's (centre one radius to the right of the start for cw), against the position
integrated from JSBSim's true ground velocity at the 120-Hz simulation step (trapezoidal:
its error over 90 s is far below a metre).
"""

import math

import numpy as np
import pytest

from wind_factory.flight.cli import main as simulate_main
from wind_factory.flight.mission import (
    MissionError,
    build_mission,
    check_orbit_radius,
    default_orbit_radius,
    loiter_mission,
    resolve_mission,
    survey_mission,
)
from wind_factory.flight.simulate import FlightConfig, Simulator


def test_default_radius_hand_case():
    r = default_orbit_radius(25.0, 8.0, math.radians(25.0))
    assert r == pytest.approx(33.0 ** 2 / (9.80665 * math.tan(math.radians(20.0))), rel=1e-12)
    assert r == pytest.approx(305.1, abs=0.1)


def test_orbit_leg_parsing_and_errors():
    m = build_mission([{"kind": "orbit", "radius_m": 300.0, "direction": "ccw", "airspeed_mps": 25.0,
                        "altitude_m": 150.0, "duration_s": 120.0}])
    leg = m.legs[0]
    assert (leg.kind, leg.radius_m, leg.direction, leg.track_rad) == ("orbit", 300.0, -1, 0.0)
    cases = [({"direction": "up"}, "direction must be cw or ccw"), ({"radius_m": -5.0}, "radius_m"),
             ({"climb_rate_mps": 1.0}, "holds an altitude"), ({"kind": "spiral"}, "kind must be")]
    for bad, needle in cases:
        raw = {"kind": "orbit", "airspeed_mps": 25.0, "duration_s": 60.0, **bad}
        with pytest.raises(MissionError, match=needle):
            build_mission([raw])
    with pytest.raises(MissionError, match="belong to an orbit leg"):
        build_mission([{"track_deg": 0.0, "airspeed_mps": 25.0, "duration_s": 60.0, "altitude_m": 150.0,
                        "radius_m": 100.0}])


def test_bundled_missions():
    lo = resolve_mission("loiter")
    assert len(lo.legs) == 1 and lo.legs[0].kind == "orbit" and lo.legs[0].radius_m is None
    assert lo.cycled(900.0).legs[0].duration_s == 900.0           # one orbit for the duration
    sv = resolve_mission("survey")
    assert sv.name == "survey" and all(leg.kind == "straight" for leg in sv.legs)
    tracks = [round(leg.track_deg) for leg in sv.legs]
    assert tracks[:4] == [0, 180, 0, 180]
    turn_s = math.pi * 25.0 / (9.80665 * math.tan(math.radians(25.0)))   # 180 deg at the bank limit
    assert sv.legs[1].duration_s == pytest.approx(20.0 + turn_s) and sv.legs[0].duration_s == 20.0
    assert survey_mission(4).duration_s == pytest.approx(80.0 + 3 * turn_s)


def test_unflyable_radius_refused():
    """100 m at 25 m/s in 8 m/s of wind needs atan(33^2 / (g 100)) = 48 deg of bank: refused
    in one line; 400 m needs 15 deg and passes."""
    leg = build_mission([{"kind": "orbit", "radius_m": 100.0, "airspeed_mps": 25.0, "altitude_m": 150.0,
                          "duration_s": 60.0}]).legs[0]
    with pytest.raises(MissionError, match=r"orbit radius 100 m cannot be flown .* needs 48 deg"):
        check_orbit_radius(leg, 8.0, math.radians(25.0))
    with pytest.raises(MissionError, match="cannot be flown"):
        FlightConfig(mission=loiter_mission(60.0, radius_m=100.0), wind_ned_mps=(8.0, 0.0, 0.0)).check()
    FlightConfig(mission=loiter_mission(60.0, radius_m=400.0), wind_ned_mps=(8.0, 0.0, 0.0)).check()


def test_unflyable_radius_cli_exit_2(tmp_path, capsys):
    f = tmp_path / "tight.toml"
    f.write_text('[[leg]]\nkind = "orbit"\nradius_m = 100.0\nairspeed_mps = 25.0\naltitude_m = 150.0\n'
                 'duration_s = 60.0\n')
    out = tmp_path / "x.parquet"
    rc = simulate_main(["--mission", str(f), "--wind", "8", "0", "0", "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2 and "cannot be flown" in err and err.count("\n") == 1
    assert not out.exists()


@pytest.fixture(scope="module")
def loiter_log():
    cfg = FlightConfig(mission=loiter_mission(90.0), wind_ned_mps=(5.0, -6.0, 0.0))
    return Simulator().fly(cfg)


def test_loiter_tracks_the_circle(loiter_log):
    """90 s of loiter in 7.8 m/s of wind, calm air: after the 10-s roll-in the distance from
    the mission's centre stays within 3 m of the radius (measured: within 1.1 m; PX4's L1
    loiter with its 20-s period), and the centre lies one radius right of the start (cw,
    starting north). Against a circle 1 % larger the same check fails."""
    df, meta = loiter_log
    R = meta["mission"]["legs"][0]["radius_m"]
    assert R == pytest.approx(default_orbit_radius(25.0, math.hypot(5.0, -6.0), math.radians(25.0)))
    cn, ce = df["mission_orbit_centre_n_m"][0], df["mission_orbit_centre_e_m"][0]
    v0 = (df["true_v_n_mps"][0], df["true_v_e_mps"][0])
    right = (-v0[1], v0[0]) / np.hypot(*v0)
    assert (cn, ce) == pytest.approx((R * right[0], R * right[1]), abs=1.0)
    d = np.hypot(df["true_pos_n_m"] - cn, df["true_pos_e_m"] - ce).to_numpy()
    late = df["time_s"].to_numpy() > 10.0
    assert np.abs(d[late] - R).max() < 3.0
    assert np.abs(d[late] - 1.01 * R).max() > 3.0
    # it turned right all the way, through more than 360 deg of heading
    assert np.all(df["true_phi_rad"].to_numpy()[late] > 0)
    assert np.unwrap(df["true_psi_rad"].to_numpy())[-1] - df["true_psi_rad"][0] > 2 * math.pi


def test_loiter_truth_labels(loiter_log):
    """The loiter's steady part is labelled orbit (it sweeps > 360 deg on an orbit leg);
    nothing is labelled straight (mission_settled is for straight legs only)."""
    df, _ = loiter_log
    kind = df["mission_kind"].to_numpy()
    assert not df["mission_settled"].any()
    assert np.mean(kind == "orbit") > 0.85
    assert set(kind) <= {"orbit", "manoeuvre"}
