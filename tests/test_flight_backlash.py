"""c172x's missions without the climb-rate limit cycle: the two causes, each checked against
an independent reference, and the flight.

1. The dead width of each control path (`jsbsim.actuators.command_backlash`) against the
   numbers in the aircraft files: c172x.xml's elevator actuator has <hysteresis_width> 0.05 rad
   behind an aerosurface_scale of -28..23 deg (times JSBSim's 0.01745 rad/deg), so at a
   negative command the width is 0.05 / (28 x 0.01745) = 0.10233 of the command; its ailerons
   0.005 rad over 20 deg: 0.014327; its rudder no actuator: 0. Maraal's actuators have none: 0
   (so its gains' widths are 0 and its commands unchanged). Tolerance 1e-6: the measurement
   is exact for JSBSim's hysteresis, up to round-off.
2. The backlash inverse through JSBSim's hysteresis (FGActuator::Hysteresis, ported below):
   the surface then follows the loop's command exactly (1e-12); without it, it lags by the
   half width (the check can fail).
3. A piston engine starts at the commanded throttle's steady state: with the rigid body frozen
   the propeller RPM holds (< 0.5 rpm in 0.5 s; started at full-throttle RPM, as before, it fell
   41 rpm in 0.5 s from 2449 rpm toward its 1934-rpm steady state).
4. (slow) c172x's default mission (TECS, calm air, wind 4/-3/0.5 m/s): once settled the
   climb-rate error stays within 0.2 m/s, as Maraal's does (test_flight_autopilot); the same
   design with the backlash widths zeroed limit-cycles beyond it.
"""

import math
from dataclasses import replace

import numpy as np
import pytest

from wind_factory.flight import simulate as fsim
from wind_factory.flight.autopilot import Autopilot, Linearization, design_gains
from wind_factory.flight.simulate import FlightConfig, Simulator
from wind_factory.jsbsim.actuators import command_backlash
from wind_factory.jsbsim.fdmexec import open_fdm
from wind_factory.jsbsim.flight import FlightFDM, TurbulenceSetting
from wind_factory.jsbsim.properties import P
from wind_factory.jsbsim.state import Commands, FrozenState, InitialState

DEG = 0.01745          # JSBSim's aerosurface_scale gain in c172x.xml


def state(elevator, aileron, rudder):
    return FrozenState(phi_rad=0.0, theta_rad=0.15, psi_rad=0.0, u_b_mps=24.7, v_b_mps=0.0, w_b_mps=4.0,
                       altitude_m=150.0, elevator_cmd=elevator, aileron_cmd=aileron, rudder_cmd=rudder,
                       throttle=0.7)


def test_dead_widths_match_the_aircraft_files():
    w = command_backlash(open_fdm("c172x"), state(-0.26, -0.29, 0.5))
    assert w["elevator"] == pytest.approx(0.05 / (28 * DEG), abs=1e-6)
    assert w["aileron"] == pytest.approx(0.005 / (20 * DEG), abs=1e-6)
    assert w["rudder"] == 0.0
    assert command_backlash(open_fdm("maraal"), state(-0.1, 0.0, 0.0)) == {"elevator": 0.0, "aileron": 0.0,
                                                                         "rudder": 0.0}


def jsbsim_hysteresis(inputs, width, out0):
    """FGActuator::Hysteresis: the output moves only once the input is half the width past it."""
    out, res = out0, []
    for x in inputs:
        if x > out:
            out = max(out, x - 0.5 * width)
        elif x < out:
            out = min(out, x + 0.5 * width)
        res.append(out)
    return np.array(res)


def autopilot():
    lin = Linearization(L_p=-26.6, L_da=31.6, M_q=-2.47, M_alpha=-24.1, M_de=-17.0, N_r=-3.33, N_beta=27.6,
                        N_dr=-14.4, Y_beta=-10.6, Y_dr=1.96, X_u=-0.35, X_dt=15.1, airspeed_mps=25.0,
                        qbar_pa=377.0, alpha_rad=0.0, theta_rad=0.02, elevator_cmd=-0.1, aileron_cmd=0.0,
                        rudder_cmd=0.0, throttle=0.6, elevator_backlash=0.1)
    return Autopilot(design_gains(lin))


def test_backlash_inverse_makes_the_surface_follow():
    rng = np.random.default_rng(3)
    u = -0.2 + np.cumsum(rng.normal(0.0, 0.01, 2000))       # a command that reverses often
    width = 0.1
    ap = autopilot()
    sent = np.array([ap._past_backlash(0, x, width) for x in u])
    out = jsbsim_hysteresis(sent, width, out0=u[0])
    np.testing.assert_allclose(out[1:], u[1:], atol=1e-12)
    plain = jsbsim_hysteresis(u, width, out0=u[0])
    assert np.abs(plain - u).max() > 0.4 * width              # without it the surface lags
    assert all(autopilot()._past_backlash(1, x, 0.0) == x for x in u[:50])   # width 0: unchanged


def test_piston_engine_starts_in_steady_state():
    f = FlightFDM("c172x", dt_s=1 / 120)
    s = state(-0.26, -0.29, 0.5)
    f.start(InitialState(150.0, 0.0, 0.0, s.phi_rad, s.theta_rad, 0.0, u_b_mps=s.u_b_mps, v_b_mps=0.0,
                         w_b_mps=s.w_b_mps),
            Commands(s.elevator_cmd, s.aileron_cmd, s.rudder_cmd, 0.7), (0.0, 0.0, 0.0),
            TurbulenceSetting(), turbulence_seed=1, sim_seed=1)
    f.freeze_rigid_body()
    rpm = P.engine(0, "propeller-rpm").name
    r0 = f.fdm[rpm]
    for _ in range(60):
        f.fdm.run()
    assert r0 > 500.0 and abs(f.fdm[rpm] - r0) < 0.5


def settled_climb_error(df) -> float:
    s = df.filter(df["mission_settled"])
    return float(np.abs(-s["true_v_d_mps"].to_numpy() - s["mission_climb_rate_mps"].to_numpy()).max())


@pytest.mark.slow
def test_c172x_default_mission_holds_climb_rate(monkeypatch):
    cfg = FlightConfig(aircraft="c172x", wind_ned_mps=(4.0, -3.0, 0.5))
    df, _ = Simulator().fly(cfg)
    assert settled_climb_error(df) <= 0.2
    orig = fsim.design_gains

    def no_inverse(lin, *targets):
        return orig(replace(lin, elevator_backlash=0.0, aileron_backlash=0.0, rudder_backlash=0.0), *targets)
    monkeypatch.setattr(fsim, "design_gains", no_inverse)
    df, _ = Simulator().fly(cfg)
    assert settled_climb_error(df) > 0.2 and math.isfinite(settled_climb_error(df))
