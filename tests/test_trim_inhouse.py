"""In-house trims: the three methods agree; the trimmed state is a trim of the full
equations of motion; properties derivable by hand hold exactly."""

import math

import numpy as np
import pytest
from trim_helpers import assert_same_trim, random_specs

from wind_factory.model.airframe import load_airframe
from wind_factory.model.dynamics import derivatives
from wind_factory.model.frames import body_to_ned
from wind_factory.trim import TrimSpec, make_solver

SOLVER_TOL = {k: 1e-8 for k in ("elevator_rad", "aileron_rad", "rudder_rad", "throttle", "alpha_rad",
                                 "beta_rad", "phi_rad", "theta_rad", "psi_rad")}


@pytest.fixture(scope="module")
def solvers():
    return {m: make_solver(backend="inhouse", method=m) for m in ("root", "batched", "slsqp")}


@pytest.fixture(scope="module")
def root(solvers):
    return solvers["root"]


def test_three_methods_agree_to_solver_tolerance(solvers):
    specs = random_specs(24, seed=3)
    res = {m: s.solve_many(specs) for m, s in solvers.items()}
    assert sum(r.converged for r in res["root"]) >= 20
    for i, spec in enumerate(specs):
        verdicts = {m: res[m][i].converged for m in res}
        assert len(set(verdicts.values())) == 1, (spec, verdicts)
        if verdicts["root"]:
            assert_same_trim(res["batched"][i], res["root"][i], SOLVER_TOL, "batched vs root")
            assert_same_trim(res["slsqp"][i], res["root"][i], SOLVER_TOL, "slsqp vs root")


def test_trimmed_state_is_a_trim_of_the_full_equations(root):
    af = load_airframe("maraal")
    for spec in random_specs(12, seed=5):
        r = root.solve(spec)
        assert r.converged, r.fail_reason
        x = np.array([r.u_b_mps, r.v_b_mps, r.w_b_mps, 0, 0, 0, r.phi_rad, r.theta_rad, r.psi_rad,
                      0, 0, -spec.altitude_m])
        u = np.array([r.elevator_rad, r.aileron_rad, r.rudder_rad, r.throttle])
        d = derivatives(x, u, spec.wind, af)   # with the alpha-dot / beta-dot iteration
        assert np.max(np.abs(d[:6])) < 1e-9
        assert np.max(np.abs(d[12:])) < 1e-9
        # airspeed, ground flight-path angle and ground track held exactly
        G = body_to_ned(x[:3], r.phi_rad, r.theta_rad, r.psi_rad)
        assert np.linalg.norm(G - spec.wind) == pytest.approx(spec.airspeed_mps, rel=1e-12)
        assert math.atan2(-G[2], math.hypot(G[0], G[1])) == pytest.approx(spec.gamma_rad, abs=1e-12)
        assert math.remainder(math.atan2(G[1], G[0]) - spec.track_rad, 2 * math.pi) == pytest.approx(
            0, abs=1e-12)
        assert r.ground_speed_mps == pytest.approx(np.linalg.norm(G), rel=1e-12)
        if spec.lateral == "sideslip":
            assert math.remainder(r.psi_rad - spec.track_rad, 2 * math.pi) == pytest.approx(0, abs=1e-12)
        else:
            assert r.phi_rad == 0.0


def test_headwind_leaves_the_air_relative_trim_unchanged(root):
    # docs/paper-departures.md §4: in level flight a headwind only changes the ground speed
    calm = root.solve(TrimSpec(airspeed_mps=28.0, altitude_m=800.0, track_rad=0.7))
    head = root.solve(TrimSpec(airspeed_mps=28.0, altitude_m=800.0, track_rad=0.7,
                               wind_ned_mps=(-6.0 * math.cos(0.7), -6.0 * math.sin(0.7), 0.0)))
    assert calm.converged and head.converged
    assert_same_trim(head, calm, SOLVER_TOL, "headwind vs calm")
    assert head.ground_speed_mps == pytest.approx(22.0, rel=1e-12)
    assert head.u_b_mps < calm.u_b_mps - 5.9


def test_vertical_wind_equals_calm_trim_at_the_air_relative_path(root):
    V, Wd = 30.0, -2.0   # updraft
    s = math.sqrt(V * V - Wd * Wd)
    up = root.solve(TrimSpec(airspeed_mps=V, altitude_m=600.0, wind_ned_mps=(0.0, 0.0, Wd)))
    calm = root.solve(TrimSpec(airspeed_mps=V, altitude_m=600.0, gamma_rad=math.atan2(Wd, s)))
    for k in ("elevator_rad", "throttle", "alpha_rad", "theta_rad"):
        assert getattr(up, k) == pytest.approx(getattr(calm, k), abs=1e-9), k


def test_crab_controls_do_not_depend_on_the_crosswind(root):
    base = dict(airspeed_mps=25.0, altitude_m=1200.0, track_rad=0.0, lateral="crab")
    calm = root.solve(TrimSpec(**base))
    for we in (3.0, -7.0):
        cross = root.solve(TrimSpec(**base, wind_ned_mps=(0.0, we, 0.0)))
        assert cross.converged
        for k in ("elevator_rad", "aileron_rad", "rudder_rad", "throttle", "alpha_rad", "beta_rad", "phi_rad",
                  "theta_rad"):
            assert getattr(cross, k) == pytest.approx(getattr(calm, k), abs=1e-9), k
        assert abs(cross.beta_rad) < 1e-9 and cross.phi_rad == 0.0
        # the nose points into the wind: heading = track - asin(W_e / V)
        assert cross.psi_rad == pytest.approx(-math.asin(we / 25.0), abs=1e-9)


def test_sideslip_trims_mirror_under_crosswind_sign(root):
    spec = dict(airspeed_mps=27.0, altitude_m=900.0, gamma_rad=0.05, track_rad=0.0)
    right = root.solve(TrimSpec(**spec, wind_ned_mps=(1.0, 4.0, 0.5)))
    left = root.solve(TrimSpec(**spec, wind_ned_mps=(1.0, -4.0, 0.5)))
    assert right.converged and left.converged
    assert abs(right.beta_rad) > 0.05 and abs(right.aileron_rad) > 1e-4
    for k in ("aileron_rad", "rudder_rad", "phi_rad", "beta_rad", "v_b_mps"):
        assert getattr(left, k) == pytest.approx(-getattr(right, k), abs=1e-9), k
    for k in ("elevator_rad", "throttle", "alpha_rad", "theta_rad", "u_b_mps"):
        assert getattr(left, k) == pytest.approx(getattr(right, k), abs=1e-9), k


def test_batched_handles_thousands_at_once():
    specs = random_specs(2000, seed=11)
    res = make_solver(backend="inhouse", method="batched").solve_many(specs)
    assert len(res) == 2000
    assert np.mean([r.converged for r in res]) > 0.8
    assert all(r.residual_max < 1e-9 for r in res if r.converged)


def test_slsqp_keeps_the_optimiser_result(solvers):
    r = solvers["slsqp"].solve(TrimSpec(airspeed_mps=30.0, altitude_m=500.0))
    assert r.converged
    assert r.solver_result is not None and hasattr(r.solver_result, "nit")
