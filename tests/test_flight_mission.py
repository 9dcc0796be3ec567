"""Missions: the default mission's coverage, TOML files, and one-line errors for bad files."""

import math

import pytest

from wind_factory.flight.mission import MissionError, build_mission, default_mission, load_mission


def test_default_mission_covers_tracks_and_vertical_modes():
    """Issue 12: straight legs at six or more tracks, level, climbing and descending."""
    m = default_mission()
    tracks = {round(leg.track_deg) % 360 for leg in m.legs}
    assert len(tracks) >= 6
    assert any(leg.level for leg in m.legs)
    assert any(leg.climb_rate_mps > 0 for leg in m.legs)
    assert any(leg.climb_rate_mps < 0 for leg in m.legs)
    # consecutive legs turn (the turns join them)
    assert all(abs(a.track_rad - b.track_rad) > math.radians(30)
               for a, b in zip(m.legs, m.legs[1:], strict=False))


def test_planned_altitudes_chain():
    """A level leg without altitude holds where the legs before planned to end."""
    m = build_mission([
        {"track_deg": 0, "airspeed_mps": 25, "altitude_m": 150, "duration_s": 30},
        {"track_deg": 90, "airspeed_mps": 25, "climb_rate_mps": 2.0, "duration_s": 20},
        {"track_deg": 180, "airspeed_mps": 25, "duration_s": 30},
    ])
    assert m.legs[2].altitude_m == pytest.approx(190.0)
    assert m.duration_s == 80
    assert m.leg_starts_s() == [0.0, 30.0, 50.0]


def test_cycled_and_rotated():
    m = build_mission([{"track_deg": 10, "airspeed_mps": 25, "altitude_m": 150, "duration_s": 30},
                       {"track_deg": 100, "airspeed_mps": 25, "duration_s": 20}])
    c = m.cycled(75)
    assert [leg.duration_s for leg in c.legs] == [30, 20, 25]
    assert c.duration_s == pytest.approx(75)
    r = m.rotated(math.radians(355))
    assert r.legs[0].track_deg == pytest.approx(5.0)


def test_mission_file(tmp_path):
    f = tmp_path / "box.toml"
    f.write_text('name = "box"\n[[leg]]\ntrack_deg = 45\nairspeed_mps = 24\naltitude_m = 200\n'
                 'duration_s = 40\n'
                 '[[leg]]\ntrack_deg = 135\nairspeed_mps = 24\nclimb_rate_mps = -1\nduration_s = 30\n')
    m = load_mission(f)
    assert m.name == "box" and len(m.legs) == 2
    assert m.legs[1].altitude_m is None and m.legs[1].climb_rate_mps == -1
    assert m.legs[0].track_rad == pytest.approx(math.radians(45))


@pytest.mark.parametrize("text, needle", [
    ("[[leg]]\ntrack_deg = 0\nairspeed_mps = 25\n", "missing duration_s"),
    ("[[leg]]\ntrack_deg = 0\nairspeed_mps = 25\nduration_s = 10\naltitude_m = 100\nclimb_rate_mps = 1\n",
     "not both"),
    ("[[leg]]\ntrack_deg = 0\nairspeed_mps = -5\nduration_s = 10\naltitude_m = 100\n",
     "airspeed_mps must be > 0"),
    ("[[leg]]\ntrack_deg = 0\nairspeed_mps = 25\nduration_s = 10\naltitude_m = 100\nspeed = 3\n",
     "unknown key"),
    ("[[leg]]\ntrack_deg = 'north'\nairspeed_mps = 25\nduration_s = 10\naltitude_m = 100\n", "finite number"),
    ("[[leg]]\ntrack_deg = 0\nairspeed_mps = 25\nduration_s = 10\nclimb_rate_mps = 20\n", "steeper"),
    ("name = 'x'\n", "no legs"),
    ("[[leg]\n", "not valid TOML"),
    ("legs = 3\n", "unknown key"),
])
def test_bad_mission_file_is_one_line(tmp_path, text, needle):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(MissionError) as e:
        load_mission(f)
    msg = str(e.value)
    assert needle in msg and "\n" not in msg and str(f) in msg
