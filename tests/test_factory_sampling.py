import math

import numpy as np
import pytest

from wind_factory.factory.sampling import SamplingConfig, load_config_toml, sample_spec, sample_specs


def test_defaults_are_the_papers_ranges():
    c = SamplingConfig()
    assert c.airspeed_range_mps == (20.0, 35.0) and c.altitude_range_m == (100.0, 2000.0)
    assert c.gamma_range_deg == (-10.0, 10.0)
    assert c.wind_h_max_mps == 10.0 and c.wind_v_max_mps == 2.0
    assert c.track_mode == "fixed" and c.track_deg == 0.0 and c.lateral == "sideslip"
    assert (c.latitude_deg, c.longitude_deg) == (52.07, -0.63)


def test_sample_depends_only_on_seed_and_index():
    c = SamplingConfig()
    a = sample_specs(c, 0, range(100))
    b = [sample_spec(c, 0, i) for i in reversed(range(100))][::-1]
    assert a == b
    assert sample_specs(c, 0, [57]) == [a[57]]
    assert sample_spec(c, 1, 57) != a[57]
    assert len({s.airspeed_mps for s in a}) == 100


def test_samples_fill_the_ranges():
    c = SamplingConfig()
    s = sample_specs(c, 0, range(3000))
    v = np.array([x.airspeed_mps for x in s])
    h = np.array([x.altitude_m for x in s])
    g = np.array([x.gamma_rad for x in s])
    w = np.array([x.wind_ned_mps for x in s])
    wh = np.hypot(w[:, 0], w[:, 1])
    chi = np.degrees(np.arctan2(w[:, 1], w[:, 0])) % 360
    assert 20 <= v.min() < 20.2 and 34.8 < v.max() <= 35
    assert 100 <= h.min() < 120 and 1980 < h.max() <= 2000
    assert -math.radians(10) <= g.min() < -math.radians(9.8)
    assert math.radians(9.8) < g.max() <= math.radians(10)
    assert wh.max() <= 10 and wh.max() > 9.9 and wh.min() < 0.1
    assert abs(wh.mean() - 5) < 0.3  # speed uniform, not the components
    assert -2 <= w[:, 2].min() < -1.95 and 1.95 < w[:, 2].max() <= 2
    assert np.histogram(chi, bins=4, range=(0, 360))[0].min() > 650
    assert all(x.track_rad == 0.0 and x.lateral == "sideslip" for x in s)
    assert all(x.latitude_deg == 52.07 and x.longitude_deg == -0.63 for x in s)


def test_track_mode_uniform_changes_only_track():
    fixed, uni = SamplingConfig(), SamplingConfig(track_mode="uniform")
    a, b = sample_specs(fixed, 4, range(200)), sample_specs(uni, 4, range(200))
    psi = np.array([x.track_rad for x in b])
    assert 0 <= psi.min() < 0.3 and 2 * math.pi - 0.3 < psi.max() < 2 * math.pi
    for x, y in zip(a, b, strict=True):
        assert (x.airspeed_mps, x.altitude_m, x.gamma_rad, x.wind_ned_mps) == \
               (y.airspeed_mps, y.altitude_m, y.gamma_rad, y.wind_ned_mps)
    c = SamplingConfig(track_deg=90.0, lateral="crab")
    assert sample_spec(c, 0, 0).track_rad == pytest.approx(math.pi / 2)
    assert sample_spec(c, 0, 0).lateral == "crab"


@pytest.mark.parametrize("kw, msg", [
    (dict(airspeed_range_mps=(35, 20)), "inverted"),
    (dict(altitude_range_m=(100, float("inf"))), "finite"),
    (dict(gamma_range_deg=(float("nan"), 3)), "finite"),
    (dict(wind_h_max_mps=-1), "inverted"),
    (dict(wind_v_max_mps=float("nan")), "finite"),
    (dict(airspeed_range_mps=(0, 20)), "> 0"),
    (dict(gamma_range_deg=(-95, 0)), "-90"),
    (dict(track_mode="random"), "track_mode"),
    (dict(lateral="slip"), "lateral"),
    (dict(latitude_deg=91), "latitude"),
    (dict(airspeed_range_mps=(1, 2, 3)), "two numbers"),
])
def test_bad_config_is_refused(kw, msg):
    with pytest.raises(ValueError, match=msg):
        SamplingConfig(**kw)


def test_degenerate_range_is_a_constant():
    c = SamplingConfig(airspeed_range_mps=(25, 25), wind_h_max_mps=0, wind_v_max_mps=0)
    s = sample_specs(c, 0, range(10))
    assert {x.airspeed_mps for x in s} == {25.0} and {x.wind_ned_mps for x in s} == {(0.0, 0.0, 0.0)}


def test_toml_config(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text('[sampling]\nairspeed_range_mps = [22, 30]\nwind_h_max_mps = 6\n'
                 'track_mode = "uniform"\n')
    d = load_config_toml(p)
    c = SamplingConfig.from_dict(d)
    assert c.airspeed_range_mps == (22.0, 30.0) and c.wind_h_max_mps == 6.0
    assert c.track_mode == "uniform"
    assert SamplingConfig.from_dict(c.to_dict()) == c
    flat = tmp_path / "flat.toml"
    flat.write_text("altitude_range_m = [200, 300]\n")
    assert load_config_toml(flat) == {"altitude_range_m": [200, 300]}
    bad = tmp_path / "bad.toml"
    bad.write_text("airspeed = [1, 2]\n")
    with pytest.raises(ValueError, match="unknown key.*airspeed"):
        load_config_toml(bad)
    bad.write_text("airspeed_range_mps = [30, 2]\n")
    with pytest.raises(ValueError, match="inverted"):
        load_config_toml(bad)
    bad.write_text("this is = = not toml")
    with pytest.raises(ValueError, match="invalid TOML"):
        load_config_toml(bad)
    with pytest.raises(ValueError, match="no such file"):
        load_config_toml(tmp_path / "none.toml")
