"""The noise profile format's field terms (wind_factory.sensors.field) and the bundled
``field`` profile.

References: the distributions' own moments (a uniform U[lo, hi] has mean (lo + hi) / 2 and
sd (hi - lo) / sqrt(12); a stationary first-order Gauss-Markov process of correlation time
tau has variance sigma^2 and autocorrelation exp(-lag / tau)); a sample-and-hold of a ramp
x = t at rate f after a latency L is floor((t - L) f) / f. The bundled profiles without
field terms must give bit-identical noise to the code before the format grew: digests
recorded by running the previous commit's ``apply_noise`` (b5d71ca) on the same frame.
"""

import hashlib
import math

import numpy as np
import polars as pl
import pytest

from wind_factory.sensors import NoiseProfileError, apply_noise, load_profile, profile_from_dict

SRC = "test figure"


def _digest_frame():
    n = 600
    rng = np.random.default_rng(5)
    cols = {"flight_id": np.repeat([0, 7], 300), "time_s": np.tile(np.arange(1, 301) / 50.0, 2)}
    for c in ("airspeed_mps", "v_n_mps", "v_e_mps", "v_d_mps", "phi_rad", "theta_rad", "psi_rad",
              "altitude_m", "elevator_rad", "aileron_rad", "rudder_rad", "throttle", "p_radps", "q_radps",
              "r_radps"):
        cols[c] = rng.normal(size=n)
    return pl.DataFrame(cols)


@pytest.mark.parametrize("profile, fc, digest", [
    ("typical", "flight_id", "28836ae53d3d1d1635c08d98f8de7288738a0c65d8df6dadf1b545a37f2f2d70"),
    ("typical", None, "51ec8f529a7f921b3ae636f00209cf7b8ebd2feb38e8b96097e121e8bde8933e"),
    ("conservative", "flight_id", "1043bd0a460a40b9afd9f403007af90d05cab8943d26351f91e70a0ff1656f02"),
    ("conservative", None, "f6f02b394ed1028ab5226bc92bac104fffa8c0b34e840bc81bb29d3a11e9afe2"),
])
def test_existing_profiles_bit_identical(profile, fc, digest):
    g = apply_noise(_digest_frame(), profile, seed=11, flight_column=fc)
    h = hashlib.sha256()
    for c in g.columns:
        h.update(g[c].to_numpy().astype(np.float64).tobytes())
    assert h.hexdigest() == digest


def test_field_profile_cites_every_figure_and_covers_the_gyros():
    p = load_profile("field")
    assert all(len(t.source) > 20 for t in p.terms)
    assert {"p_radps", "q_radps", "r_radps"} <= set(p.columns)
    air = p.term("airspeed_mps", "uniform_scale")
    assert (air.param("low"), air.param("high")) == (0.75, 1.25)
    s = p.term("v_n_mps", "sampling")
    assert (s.param("rate_hz"), s.param("latency_low_s"), s.param("latency_high_s")) == (5.0, 0.1, 0.2)
    assert p.term("p_radps", "white").sigma == pytest.approx(math.radians(0.13))


def test_uniform_scale_per_flight():
    """2000 flights of one row each: the scale's range, mean and sd are U[0.75, 1.25]'s
    (sd of 2000 draws' mean: 0.144 / sqrt(2000) = 0.003; we allow 0.01)."""
    prof = profile_from_dict({"name": "u", "airspeed_mps": {"uniform_scale": {"low": 0.75, "high": 1.25,
                                                                             "source": SRC}}})
    f = pl.DataFrame({"flight_id": np.arange(2000), "airspeed_mps": np.full(2000, 20.0)})
    k = apply_noise(f, prof, seed=3)["airspeed_mps"].to_numpy() / 20.0
    assert k.min() >= 0.75 and k.max() <= 1.25
    assert k.mean() == pytest.approx(1.0, abs=0.01)
    assert k.std() == pytest.approx(0.5 / math.sqrt(12), rel=0.05)
    # one draw per flight: every row of a flight has the same scale
    g = pl.DataFrame({"flight_id": np.repeat(np.arange(5), 100), "airspeed_mps": np.full(500, 20.0)})
    per_flight = apply_noise(g, prof, seed=3)["airspeed_mps"].to_numpy().reshape(5, 100)
    assert np.all(per_flight == per_flight[:, :1]) and np.ptp(per_flight[:, 0]) > 0


def test_gauss_markov_moments():
    """100 flights x 60 s at 50 Hz, sigma 0.2, tau 5 s: variance within 10 % of sigma^2
    (about 100 x 60 / (2 tau) = 600 independent stretches: the variance estimate scatters
    by ~6 %) and the 1-s autocorrelation exp(-1/5) = 0.819 within 0.03."""
    gm = {"gauss_markov": {"sigma": 0.2, "tau_s": 5.0, "source": SRC}}
    prof = profile_from_dict({"name": "g", "v_n_mps": gm})
    n_f, n_s = 100, 3000
    f = pl.DataFrame({"flight_id": np.repeat(np.arange(n_f), n_s),
                      "time_s": np.tile(np.arange(1, n_s + 1) / 50.0, n_f), "v_n_mps": np.zeros(n_f * n_s)})
    e = apply_noise(f, prof, seed=9)["v_n_mps"].to_numpy().reshape(n_f, n_s)
    assert e.var() == pytest.approx(0.04, rel=0.1)
    assert e[:, 0].std() == pytest.approx(0.2, rel=0.2)          # started stationary
    r1 = np.mean(e[:, 50:] * e[:, :-50]) / e.var()
    assert r1 == pytest.approx(math.exp(-1.0 / 5.0), abs=0.03)
    # the check can fail: white noise of the same sigma has no 1-s correlation
    w = apply_noise(f, profile_from_dict({"name": "w", "v_n_mps": {"white": {"sigma": 0.2, "source": SRC}}}),
                    seed=9)["v_n_mps"].to_numpy().reshape(n_f, n_s)
    assert abs(np.mean(w[:, 50:] * w[:, :-50]) / w.var()) < 0.05


def test_sampling_holds_and_delays_a_ramp():
    """x = t logged at 50 Hz from a 5-Hz sensor with latency L ~ U[0.1, 0.2]: the log holds
    floor((t - L) 5) / 5; the two GNSS columns share the receiver's latency."""
    samp = {"rate_hz": 5.0, "latency_low_s": 0.1, "latency_high_s": 0.2, "source": SRC}
    prof = profile_from_dict({"name": "s", "v_n_mps": {"sampling": samp}, "v_e_mps": {"sampling": samp}})
    t = np.arange(1, 1001) / 50.0
    lat = []
    for fid in range(20):
        f = pl.DataFrame({"flight_id": np.full(t.size, fid), "time_s": t, "v_n_mps": t, "v_e_mps": 2 * t})
        g = apply_noise(f, prof, seed=1)
        x, y = g["v_n_mps"].to_numpy(), g["v_e_mps"].to_numpy()
        late = t > 1.0
        assert np.allclose(y[late], 2 * x[late])
        assert len(np.unique(x[late])) == pytest.approx(5 * (t[-1] - 1.0), abs=2)       # 5 fixes a second
        delay = t[late] - x[late]                # latency + time since the fix: in [L, L + 0.2)
        L = delay.min()
        assert 0.1 - 1e-9 <= L <= 0.2 + 0.02 and delay.max() < L + 0.2 + 0.02
        lat.append(L)
    assert np.ptp(lat) > 0.03                    # a new latency per flight
    # a frame without time (trims) is left as it is
    f = pl.DataFrame({"flight_id": np.arange(10), "v_n_mps": np.arange(10.0), "v_e_mps": np.zeros(10)})
    assert apply_noise(f, prof, seed=1)["v_n_mps"].to_list() == list(np.arange(10.0))


@pytest.mark.parametrize("spec, match", [
    ({"uniform_scale": {"low": 1.3, "high": 1.2, "source": SRC}}, "low <= high"),
    ({"gauss_markov": {"sigma": 0.1, "source": SRC}}, "missing tau_s"),
    ({"sampling": {"rate_hz": 5.0, "latency_low_s": 0.1, "latency_high_s": 0.2}}, "missing source"),
    ({"gauss_markov": {"sigma": 0.1, "tau_s": 0.0, "source": SRC}}, "tau_s must be > 0"),
])
def test_bad_field_terms_refused(spec, match):
    with pytest.raises(NoiseProfileError, match=match):
        profile_from_dict({"name": "x", "v_n_mps": spec})
