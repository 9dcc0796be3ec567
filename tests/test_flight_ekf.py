"""The wind EKF on synthetic kinematics (written by hand, not simulated): a constant wind,
an aircraft in a crab (beta = 0) at 25 m/s changing heading every 30 s. With the wind
triangle closed exactly, the filter must find the wind; with the airspeed biased it must
not (the check can fail); batched flights equal flights run alone."""

import math

import numpy as np
import pytest

from wind_factory.flight.ekf import ARDUPILOT_EKF3, PRESETS, PX4_EKF2, run_wind_ekf
from wind_factory.model.frames import body_to_ned

WIND = np.array([4.0, -3.0, 0.0])


def kinematics(T=300.0, rate=50.0, wind=WIND, climb=0.0, seed=0, noise=True):
    rng = np.random.default_rng(seed)
    t = np.arange(0, T, 1 / rate)
    heading = np.radians(40.0 * np.floor(t / 30.0))        # a new heading every 30 s
    alpha = math.radians(2.0)
    gamma_air = np.where(np.floor(t / 45.0) % 2 == 0, climb, -climb) / 25.0
    theta = alpha + gamma_air
    phi = np.zeros_like(t)
    V = 25.0
    v_air_b = np.stack([np.full_like(t, V * math.cos(alpha)), np.zeros_like(t),
                        np.full_like(t, V * math.sin(alpha))], -1)
    v = body_to_ned(v_air_b, phi, theta, heading) + wind
    V_meas = np.full_like(t, V)
    if noise:
        v = v + rng.normal(0, 0.1, v.shape)
        V_meas = V_meas + rng.normal(0, 0.3, t.shape)
    return t, v, V_meas, phi, theta, heading


@pytest.mark.parametrize("params", [PX4_EKF2, ARDUPILOT_EKF3])
def test_finds_a_constant_wind(params):
    t, v, V, phi, theta, psi = kinematics()
    w = run_wind_ekf(t, v, V, phi, theta, psi, params)[0]
    assert np.abs(w[-1, :2] - WIND[:2]).max() < 0.15
    assert np.all(w[:, 2] == 0.0)        # 2-D: no vertical wind state


def test_airspeed_bias_shows():
    """A 10 % airspeed scale error (2.5 m/s) cannot be explained by any wind over several
    headings: the estimate is wrong by more than 0.5 m/s. The check is able to fail."""
    t, v, V, phi, theta, psi = kinematics()
    w = run_wind_ekf(t, v, 1.1 * V, phi, theta, psi, PX4_EKF2)[0]
    assert np.abs(w[-1, :2] - WIND[:2]).max() > 0.5


def test_vertical_variant_uses_climb_changes():
    """The 3-D variant's vertical state is observable only through |v - w| as the climb rate
    changes (+-3 m/s here): it moves from its zero prior toward the true 1 m/s; the 2-D
    filter has none."""
    wind = np.array([4.0, -3.0, 1.0])
    t, v, V, phi, theta, psi = kinematics(T=600.0, wind=wind, climb=3.0, noise=False)
    w3 = run_wind_ekf(t, v, V, phi, theta, psi, PRESETS["px4_ekf2_3d"])[0]
    assert abs(w3[-1, 2] - 1.0) < 0.5
    assert np.abs(w3[-1, :2] - wind[:2]).max() < 0.3


def test_batch_equals_single():
    a = kinematics(seed=1, T=60.0)
    b = kinematics(seed=2, T=60.0)
    single = [run_wind_ekf(*x, PX4_EKF2)[0] for x in (a, b)]
    batch = run_wind_ekf(*(np.stack([x[i] for x in (a, b)]) for i in range(6)), PX4_EKF2)
    assert np.allclose(batch[0], single[0], atol=1e-12) and np.allclose(batch[1], single[1], atol=1e-12)
