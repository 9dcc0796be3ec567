"""JSBSim trims (JSBSim's own trim, and the root-finder on JSBSim's accelerations) agree
with the in-house trim at the paper-equivalent level, do not depend on what the same FDM
trimmed before, and are verified after the trim."""

import math

import numpy as np
import pytest
from trim_helpers import assert_same_trim, random_specs

from wind_factory.jsbsim import fdmexec
from wind_factory.jsbsim.errors import AircraftLoadError
from wind_factory.jsbsim.properties import P, get
from wind_factory.trim import TrimSpec, make_solver


@pytest.fixture(scope="module")
def inhouse():
    return make_solver(backend="inhouse", method="root")


@pytest.fixture(scope="module", params=["jsbsim", "root"])
def jsb(request):
    return make_solver(backend="jsbsim", fidelity="paper", method=request.param)


def test_jsbsim_agrees_with_inhouse(jsb, inhouse):
    specs = random_specs(16, seed=21)
    a, b = jsb.solve_many(specs), inhouse.solve_many(specs)
    assert sum(r.converged for r in b) >= 14
    for s, ra, rb in zip(specs, a, b, strict=True):
        assert ra.converged == rb.converged, (s, ra.fail_reason, rb.fail_reason)
        if rb.converged:
            assert_same_trim(ra, rb, label=f"{ra.method} vs {rb.method} at {s}")
            assert ra.ground_speed_mps == pytest.approx(rb.ground_speed_mps, rel=1e-9)


def test_order_independence(jsb):
    A = TrimSpec(airspeed_mps=26.0, altitude_m=700.0, gamma_rad=0.04, track_rad=1.1,
                 wind_ned_mps=(3.0, -5.0, 1.0))
    B = TrimSpec(airspeed_mps=33.0, altitude_m=1900.0, gamma_rad=-0.05, track_rad=4.0,
                 wind_ned_mps=(-6.0, 6.0, -2.0), lateral="crab")
    a1 = jsb.solve(A)
    b = jsb.solve(B)
    a2 = jsb.solve(A)
    fresh = make_solver(backend="jsbsim", fidelity="paper", method=jsb.method).solve(A)
    assert a1.converged and b.converged
    assert abs(b.phi_rad - a1.phi_rad) > 0.05 and abs(b.throttle - a1.throttle) > 0.01
    for k in ("elevator_rad", "aileron_rad", "rudder_rad", "throttle", "alpha_rad", "beta_rad",
              "phi_rad", "theta_rad", "psi_rad", "u_b_mps", "v_b_mps", "w_b_mps", "residuals"):
        assert getattr(a2, k) == getattr(a1, k), k
        assert getattr(fresh, k) == getattr(a1, k), k
    assert a2.converged == a1.converged == fresh.converged


def test_verification_catches_a_trim_that_left_residuals(monkeypatch):
    # JSBSim's trim can report success and leave residuals: simulate a trim that does nothing
    solver = make_solver(backend="jsbsim", fidelity="paper", method="jsbsim")
    monkeypatch.setattr(fdmexec, "simple_trim", lambda fdm, mode: None)
    r = solver.solve(TrimSpec(airspeed_mps=30.0, altitude_m=1000.0, wind_ned_mps=(2.0, 3.0, 0.0)))
    assert not r.converged
    assert "residual accelerations left" in r.fail_reason


def test_the_wind_survives_the_trim(jsb):
    spec = TrimSpec(airspeed_mps=24.0, altitude_m=400.0, gamma_rad=0.1, track_rad=2.0,
                    wind_ned_mps=(4.0, -3.0, -1.5))
    r = jsb.solve(spec)
    assert r.converged
    fdm = jsb.fdm
    wind = [get(fdm, p) for p in (P.wind_n_total, P.wind_e_total, P.wind_d_total)]
    assert np.allclose(wind, spec.wind_ned_mps, atol=1e-9)
    assert get(fdm, P.vt) == pytest.approx(24.0, rel=1e-9)
    assert get(fdm, P.gamma) == pytest.approx(0.1, abs=1e-9)


def test_full_level_trims_and_differs_from_the_paper_level():
    spec = TrimSpec(airspeed_mps=30.0, altitude_m=1000.0, wind_ned_mps=(-3.0, 2.0, 0.5),
                    latitude_deg=52.07, longitude_deg=-0.63)
    full = make_solver(backend="jsbsim", fidelity="full").solve(spec)
    paper = make_solver(backend="jsbsim", fidelity="paper").solve(spec)
    assert full.converged and paper.converged
    # the propeller needs a different throttle for the same thrust; the aerodynamics do not change
    assert abs(full.throttle - paper.throttle) > 0.1
    assert full.alpha_rad == pytest.approx(paper.alpha_rad, abs=1e-3)


def test_paper_level_needs_a_paper_model():
    with pytest.raises(AircraftLoadError, match="paper-equivalent"):
        make_solver(backend="jsbsim", fidelity="paper", aircraft="c172x")


def test_a_post_stall_jsbsim_trim_is_not_converged():
    # a spec on which JSBSim's own trim (full level) ends at alpha ~16.6 deg, on the
    # post-stall branch, past the <alphalimits> (12 deg) it was given; the root-finder on
    # JSBSim finds the pre-stall trim
    spec = TrimSpec(airspeed_mps=24.594749047937896, altitude_m=1330.9505359141474,
                    gamma_rad=-0.1415140593038161, track_rad=0.0,
                    wind_ned_mps=(9.334258227561435, 0.4001862309265357, -1.7413357164456813),
                    latitude_deg=52.07, longitude_deg=-0.63)
    own = make_solver(backend="jsbsim", fidelity="full", method="jsbsim").solve(spec)
    root = make_solver(backend="jsbsim", fidelity="full", method="root").solve(spec)
    assert not own.converged and "outside the airframe's alpha limits" in own.fail_reason
    assert own.alpha_rad > math.radians(14.0)
    assert root.converged and abs(root.alpha_rad) < math.radians(3.0)
