"""The orbit fit (wind_factory.estimation.orbit).

References: a synthetic hodograph built from its definition (ground velocity = horizontal
air velocity of magnitude V_h turning through every heading + the wind), on which the fit
must return the wind, V_h and the pitot scale to round-off; and, with independent Gaussian
velocity errors sigma, the geometric model's Cramer-Rao bound for N samples spread evenly
over the circle (centre sigma sqrt(2/N) per component, radius sigma sqrt(1/N)), which the
fit's scatter over many draws must match (it is the maximum-likelihood estimate).
"""

import math

import numpy as np
import pytest

from wind_factory.errors import InputError
from wind_factory.estimation.orbit import (
    MIN_COVERAGE_RAD,
    OrbitFitError,
    coverage_rad,
    fit_circle,
    orbit_fit,
)


def _hodograph(wind=(5.0, -3.0), tas=25.0, climb_air=0.0, sweep=2 * math.pi, n=500, phase=0.3):
    """Ground velocity of an orbit at true airspeed ``tas`` with air-relative climb rate
    ``climb_air`` (so horizontal airspeed sqrt(tas^2 - climb^2)) in a steady wind."""
    vh = math.sqrt(tas * tas - climb_air * climb_air)
    chi = phase + np.linspace(0.0, sweep, n, endpoint=False)
    return wind[0] + vh * np.cos(chi), wind[1] + vh * np.sin(chi), vh


@pytest.mark.parametrize("method", ["taubin", "kasa"])
def test_noise_free_hodograph_exact(method):
    """Both algebraic fits are exact on a noise-free circle (their objective is then 0)."""
    vn, ve, vh = _hodograph()
    cx, cy, r = fit_circle(vn, ve, method)
    assert (cx, cy, r) == pytest.approx((5.0, -3.0, vh), abs=1e-9)


def test_orbit_fit_recovers_wind_and_scale_exactly():
    """Pitot reading 1.2 x TAS, a climbing orbit in a vertical wind: the fit returns the
    wind, and the scale once the vertical air-relative velocity is put back (TAS 25 m/s,
    air-relative climb 2 m/s = v_d - w_d with w_d = -1.5 (updraft), v_d = -3.5)."""
    wind_d, v_d = -1.5, -3.5
    climb_air = -(v_d - wind_d)
    vn, ve, vh = _hodograph(tas=25.0, climb_air=climb_air)
    pitot = np.full_like(vn, 1.2 * 25.0)
    fit = orbit_fit(vn, ve, airspeed=pitot, v_d=np.full_like(vn, v_d), wind_d_mps=wind_d)
    assert fit.wind_n_mps == pytest.approx(5.0, abs=1e-9)
    assert fit.wind_e_mps == pytest.approx(-3.0, abs=1e-9)
    assert fit.horizontal_airspeed_mps == pytest.approx(vh, abs=1e-9)
    assert fit.true_airspeed_mps == pytest.approx(25.0, abs=1e-9)
    assert fit.airspeed_scale == pytest.approx(1.2, abs=1e-12)
    assert fit.residual_rms_mps < 1e-9
    # the check can fail: leaving the vertical out (v_d = 0, w_d = 0) takes the horizontal
    # airspeed for the TAS and overstates the scale by 25 / sqrt(25^2 - 2^2) - 1 = 0.32 %
    fit0 = orbit_fit(vn, ve, airspeed=pitot)
    assert fit0.airspeed_scale == pytest.approx(1.2 * 25.0 / vh, abs=1e-12)
    assert abs(fit0.airspeed_scale - 1.2) > 3e-3


def test_refuses_short_arc_and_accepts_full_one():
    """An arc of 200 deg is refused (one line naming the sweep); 330 deg is accepted."""
    vn, ve, _ = _hodograph(sweep=math.radians(200.0))
    with pytest.raises(OrbitFitError, match="sweeps 20[0-9] deg") as exc:
        orbit_fit(vn, ve)
    assert isinstance(exc.value, InputError) and "\n" not in str(exc.value)
    vn, ve, _ = _hodograph(sweep=math.radians(330.0))
    assert orbit_fit(vn, ve).coverage_rad >= MIN_COVERAGE_RAD
    with pytest.raises(OrbitFitError, match="finite samples"):
        orbit_fit([1.0, 2.0], [0.0, 1.0])
    # a straight leg's hodograph is a noisy blob: refused whatever the sweep about its centre
    rng = np.random.default_rng(1)
    with pytest.raises(OrbitFitError):
        orbit_fit(20.0 + 0.3 * rng.standard_normal(300), -4.0 + 0.3 * rng.standard_normal(300))


def test_coverage_counts_more_than_one_turn():
    vn, ve, _ = _hodograph(sweep=4 * math.pi, n=800)
    assert coverage_rad(vn, ve, 5.0, -3.0) == pytest.approx(4 * math.pi * (1 - 1 / 800), rel=1e-9)


def test_noisy_fit_matches_its_cramer_rao_bound():
    """sigma = 0.3 m/s (EKF2_GPS_V_NOISE) per component, N = 300 (one 60-s orbit at 5 Hz):
    bound sigma sqrt(2/N) = 0.0245 m/s per centre component, sigma sqrt(1/N) = 0.0173 m/s
    radius. Over 300 draws the fit's RMS error must be within 15 % of the bound (the RMS of
    300 draws scatters by ~1/sqrt(2 x 300) = 4 %; the fit reaches the bound up to O(sigma^2/R)),
    and every draw within 5 bounds (the next test shows the check failing)."""
    rng = np.random.default_rng(19)
    sigma, n, trials = 0.3, 300, 300
    err = np.empty((trials, 3))
    for k in range(trials):
        vn, ve, vh = _hodograph(n=n, phase=rng.uniform(0, 2 * math.pi))
        fit = orbit_fit(vn + sigma * rng.standard_normal(n), ve + sigma * rng.standard_normal(n))
        err[k] = (fit.wind_n_mps - 5.0, fit.wind_e_mps + 3.0, fit.horizontal_airspeed_mps - vh)
    bound = np.array([sigma * math.sqrt(2 / n)] * 2 + [sigma * math.sqrt(1 / n)])
    rms = np.sqrt(np.mean(err ** 2, axis=0))
    assert np.all(np.abs(rms / bound - 1.0) < 0.15), rms / bound
    assert np.all(np.abs(err) < 5 * bound)


def test_noise_bound_check_can_fail():
    """The same bound check fails for a fit that ignores half the data (a biased or
    inefficient estimate): fitting only every other sample raises the RMS by sqrt(2)."""
    rng = np.random.default_rng(7)
    sigma, n, trials = 0.3, 300, 200
    err = np.empty(trials)
    for k in range(trials):
        vn, ve, _ = _hodograph(n=n, phase=rng.uniform(0, 2 * math.pi))
        noisy_n, noisy_e = vn + sigma * rng.standard_normal(n), ve + sigma * rng.standard_normal(n)
        fit = orbit_fit(noisy_n[::2], noisy_e[::2])
        err[k] = fit.wind_n_mps - 5.0
    ratio = math.sqrt(np.mean(err ** 2)) / (sigma * math.sqrt(2 / n))
    assert abs(ratio - 1.0) > 0.15 and ratio == pytest.approx(math.sqrt(2), rel=0.15)
