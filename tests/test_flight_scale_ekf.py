"""The airspeed-scale wind EKF of PX4's airspeed selector (wind_factory.flight.scale_ekf).

Reference: a synthetic coordinated orbit built from its definition (true airspeed 25 m/s,
zero sideslip, heading along the air velocity, bank from the turn rate, level), in a
steady wind, with a pitot reading k x TAS. The filter's measurement model is then exact,
and over orbits the wind and the scale are observable (the airspeed's once-per-orbit
variation fixes the wind, its mean the scale), so it must converge to them; with noise,
to within a few of its own sigmas.
"""

import math

import numpy as np
import pytest

from wind_factory.flight.scale_ekf import PX4_AIRSPEED_SELECTOR, ScaleEKFParams, run_scale_ekf

G = 9.80665


def _orbit(wind=(5.0, -3.0), tas=25.0, bank_deg=25.0, duration_s=240.0, rate_hz=50.0, scale=1.15,
           sigma_pitot=0.0, sigma_v=0.0, seed=0):
    t = np.arange(1, int(duration_s * rate_hz) + 1) / rate_hz
    omega = G * math.tan(math.radians(bank_deg)) / tas          # heading rate of the coordinated turn
    psi = 0.4 + omega * t
    v = np.stack([wind[0] + tas * np.cos(psi), wind[1] + tas * np.sin(psi), np.zeros_like(t)], -1)
    rng = np.random.default_rng(seed)
    pitot = scale * tas + sigma_pitot * rng.standard_normal(t.size)
    v = v + sigma_v * rng.standard_normal(v.shape) * np.array([1.0, 1.0, 0.0])
    phi = np.full_like(t, math.radians(bank_deg))
    psi_w = (psi + math.pi) % (2 * math.pi) - math.pi
    return t, v, pitot, phi, np.zeros_like(t), psi_w


def test_converges_to_scale_and_wind_noise_free():
    """Noise-free, 10 minutes (17 orbits of 34 s): starting from scale 1 with sigma 0.01
    (15 sigma from 1.15), the scale error shrinks steadily (PX4's defaults make it slow:
    ASPD_TAS_NOISE 1.4 m/s against 0.1 m/s^2 of wind process noise keeps the wind sigma
    near 0.25 m/s) to below 0.003, and the wind error over the last minute is below 0.1 m/s."""
    t, v, pitot, phi, theta, psi = _orbit(duration_s=600.0)
    res = run_scale_ekf(t, v, pitot, phi, theta, psi)
    assert np.all(np.isfinite(res.airspeed_scale))
    err_k = np.abs(res.airspeed_scale - 1.15)
    per_min = err_k[:: int(60 * 50)]
    assert np.all(np.diff(per_min) < 0), per_min
    assert err_k[-1] < 3e-3
    last = t > t[-1] - 60.0
    assert np.abs(res.wind_ned_mps[last, 0] - 5.0).max() < 0.1
    assert np.abs(res.wind_ned_mps[last, 1] + 3.0).max() < 0.1
    assert res.airspeed_scale[0] == pytest.approx(1.0)


def test_converges_with_noise_within_its_sigma():
    """Pitot noise 0.5 m/s and GNSS velocity noise 0.1 m/s: the final errors lie within
    4 of the filter's own sigmas, and within 0.5 m/s / 0.01 in absolute terms."""
    t, v, pitot, phi, theta, psi = _orbit(sigma_pitot=0.5, sigma_v=0.1, seed=3, duration_s=360.0)
    res = run_scale_ekf(t, v, pitot, phi, theta, psi)
    w = res.wind_ned_mps[-1]
    err = np.array([w[0] - 5.0, w[1] + 3.0, res.airspeed_scale[-1] - 1.15])
    assert np.all(np.abs(err) <= 4 * res.sigma[-1]), (err, res.sigma[-1])
    assert np.all(np.abs(err) < [0.5, 0.5, 0.01])


@pytest.mark.slow
def test_scale_clamp_at_defaults_fails_a_pitot_reading_25_percent_high():
    """PX4's sanity check constrains the scale to [0.7, 1.2]: a pitot reading 25 % high is
    out of reach at its defaults (the scale sticks at 1.2 and the wind absorbs the rest), and
    widening the limit recovers it: the convergence check can fail."""
    t, v, pitot, phi, theta, psi = _orbit(scale=1.25, duration_s=600.0)
    res = run_scale_ekf(t, v, pitot, phi, theta, psi)
    assert res.airspeed_scale[-1] == pytest.approx(1.2, abs=1e-9)
    wide = ScaleEKFParams(scale_limits=(0.5, 1.5))
    res = run_scale_ekf(t, v, pitot, phi, theta, psi, wide)
    assert res.airspeed_scale[-1] == pytest.approx(1.25, abs=3e-3)
    assert PX4_AIRSPEED_SELECTOR.scale_limits == (0.7, 1.2)
