"""The trim contract: invalid specs raise ValueError naming the field; specs that cannot
be trimmed are results with converged=False and a reason, for every backend."""

import math

import pytest

from wind_factory.trim import TrimSpec, make_solver


@pytest.mark.parametrize("kwargs, field", [
    (dict(airspeed_mps=-5.0, altitude_m=500.0), "airspeed_mps"),
    (dict(airspeed_mps=0.0, altitude_m=500.0), "airspeed_mps"),
    (dict(airspeed_mps=30.0, altitude_m=math.nan), "altitude_m"),
    (dict(airspeed_mps=30.0, altitude_m=500.0, gamma_rad=math.inf), "gamma_rad"),
    (dict(airspeed_mps=30.0, altitude_m=500.0, gamma_rad=2.0), "gamma_rad"),
    (dict(airspeed_mps=30.0, altitude_m=500.0, wind_ned_mps=(1.0, math.nan, 0.0)), "wind_ned_mps"),
    (dict(airspeed_mps=30.0, altitude_m=500.0, lateral="slip"), "lateral"),
])
def test_invalid_spec_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        TrimSpec(**kwargs)


def test_unknown_backend_method_fidelity():
    with pytest.raises(ValueError, match="backend"):
        make_solver(backend="xplane")
    with pytest.raises(ValueError, match="method"):
        make_solver(backend="inhouse", fidelity="paper", method="newton-raphson")
    with pytest.raises(ValueError, match="fidelity"):
        make_solver(backend="inhouse", fidelity="full")
    with pytest.raises(ValueError, match="fidelity"):
        make_solver(backend="jsbsim", fidelity="medium")


SOLVERS = [("inhouse", "root"), ("inhouse", "batched"), ("inhouse", "slsqp"),
           ("jsbsim", "jsbsim"), ("jsbsim", "root")]


@pytest.fixture(scope="module", params=SOLVERS, ids=lambda p: "-".join(p))
def solver(request):
    backend, method = request.param
    return make_solver(backend=backend, fidelity="paper", method=method)


def test_wind_stronger_than_airspeed_is_a_failed_result(solver):
    # a 30 m/s headwind against 25 m/s of airspeed: no ground velocity along the track
    r = solver.solve(TrimSpec(airspeed_mps=25.0, altitude_m=500.0, track_rad=0.0,
                              wind_ned_mps=(-30.0, 0.0, 0.0)))
    assert not r.converged
    assert "wind stronger than airspeed" in r.fail_reason
    assert r.as_row()["fail_reason"] == r.fail_reason


def test_untrimmable_descent_is_a_failed_result(solver):
    # -10 deg at 20 m/s needs negative thrust: Maraal cannot hold it (throttle would be < 0)
    r = solver.solve(TrimSpec(airspeed_mps=20.0, altitude_m=300.0, gamma_rad=math.radians(-10.0)))
    assert not r.converged
    assert r.fail_reason
    if solver.backend == "inhouse":
        assert r.fail_reason.startswith("throttle saturated at 0")


def test_row_has_units_in_names(solver):
    row = solver.solve(TrimSpec(airspeed_mps=30.0, altitude_m=1000.0)).as_row()
    for col in ("airspeed_mps", "altitude_m", "gamma_rad", "elevator_rad", "throttle", "u_b_mps",
                "ground_speed_mps", "residual_max", "converged", "fail_reason", "solve_time_s"):
        assert col in row
    assert row["converged"] is True and row["fail_reason"] is None
