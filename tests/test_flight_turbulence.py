"""JSBSim's Dryden turbulence against MIL-F-8785C (the independent reference, sec. 3.7.2.3):
intensities and integral scales at one low altitude, and the seeding.

The rigid body is frozen (its integrators off) so the turbulence is sampled at a fixed
airspeed (40 m/s) and altitude (150 m = 492 ft, the low-altitude model) for 2000 s at
120 Hz. Sampling error of an exponentially correlated series of integral time tau over
T: sigma to ~sqrt(tau / 2T) relative (u: 4 %, v: 3 %, w: 2 %), tau to ~sqrt(2 tau / T)
(u: 8.5 %, w: 4 %). Tolerances are four of those. A wrong scale (L_w = h where the
integral scale of the transverse spectrum is h / 2) would be off by 100 %."""

import numpy as np
import pytest

from wind_factory.flight.turbulence import MIL_F_8785C, dryden_low_altitude, segment_mean_std_mps, setting
from wind_factory.jsbsim.flight import FlightFDM
from wind_factory.jsbsim.properties import P
from wind_factory.jsbsim.state import Commands, InitialState
from wind_factory.jsbsim.units import FT_TO_M, KNOT_TO_MPS

V, H, T_S, DT = 40.0, 150.0, 2000.0, 1.0 / 120.0


def sample(seed: int, level: str = "light", n: int = int(T_S / DT)) -> np.ndarray:
    f = FlightFDM("maraal", dt_s=DT)
    f.start(InitialState(H, 0, 0, 0, 0, 0, u_b_mps=V, v_b_mps=0, w_b_mps=0), Commands(throttle=0.5),
            (0, 0, 0), setting(level), turbulence_seed=seed, sim_seed=1)
    f.freeze_rigid_body()
    pm = f.fdm.get_property_manager()
    nodes = [pm.get_node(p.name, False) for p in (P.turb_n, P.turb_e, P.turb_d)]
    x = np.empty((n, 3))
    for i in range(n):
        f.run()
        x[i] = [nd.get_double_value() for nd in nodes]
    assert abs(f.read(P.h) - H) < 1e-6          # frozen: the altitude did not move
    return x * FT_TO_M                           # with zero steady wind: u north, v east


@pytest.fixture(scope="module")
def light():
    return sample(11)


def integral_time(x: np.ndarray) -> float:
    y = x - x.mean()
    r1 = np.dot(y[:-1], y[1:]) / np.dot(y, y)
    return -DT / np.log(r1)


@pytest.mark.slow
def test_intensity_matches_mil_f_8785c(light):
    ref = dryden_low_altitude(H, setting("light").w20_mps)
    sig = light.std(axis=0)
    assert sig[0] == pytest.approx(ref.sigma_u, rel=0.17)
    assert sig[1] == pytest.approx(ref.sigma_v, rel=0.12)
    assert sig[2] == pytest.approx(ref.sigma_w, rel=0.09)
    assert abs(light.mean(axis=0)).max() < 0.3       # zero mean (Culp's model is not)


@pytest.mark.slow
def test_integral_scales_match_mil_f_8785c(light):
    ref = dryden_low_altitude(H, setting("light").w20_mps).integral_time_s(V)
    tau = [integral_time(light[:, k]) for k in range(3)]
    assert tau[0] == pytest.approx(ref[0], rel=0.34)
    assert tau[2] == pytest.approx(ref[2], rel=0.17)
    assert abs(tau[2] - 2 * ref[2]) > 0.5 * ref[2]    # not the L_w = h scale


def test_levels_are_the_specs():
    """MIL-F-8785C: W20 15 / 30 / 45 knots for light / moderate / severe; exceedance
    probabilities 1e-2, 1e-3, 1e-5 are JSBSim's curves 3, 4 and 6."""
    assert setting("light").w20_mps == pytest.approx(15 * 0.514444, rel=1e-5)
    assert setting("severe").w20_mps == pytest.approx(45 * KNOT_TO_MPS)
    assert [MIL_F_8785C[k][1] for k in ("light", "moderate", "severe")] == [3, 4, 6]
    assert setting("none").severity == 0
    with pytest.raises(ValueError):
        setting("extreme")


def test_seeds():
    a, b, c = sample(5, n=600), sample(5, n=600), sample(6, n=600)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)


def test_segment_mean_std_limits():
    """The standard deviation of a T-second mean of an exponentially correlated process:
    sigma at T -> 0, sigma sqrt(2 tau / T) for T >> tau."""
    assert segment_mean_std_mps(1.0, 10.0, 1e-6) == pytest.approx(1.0, rel=1e-4)
    assert segment_mean_std_mps(1.0, 1.0, 1e4) == pytest.approx(np.sqrt(2e-4), rel=1e-3)
