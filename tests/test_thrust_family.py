"""The thrust-law family (aircraft/maraal/thrust.xml, wind_factory.model.propulsion) holds both
fidelity levels' laws, on both models; the payload point mass moves mass, CG and inertia the
same way in both.

Reference: JSBSim itself. The in-house model of an airframe with a parameter set must trim
to JSBSim's trim of it (paper-level physics otherwise, the root-finder on both) within the
trim issue's cross-validation tolerances (`crosscheck.TOLERANCE`: controls 1e-4 rad,
throttle 1e-5, angles 1e-5 rad) with the same verdict on every spec; the nominal paper level
agrees to ~1e-8 (README), so any error in the family, the moment transfer or the inertia
shows far above it (the last test shows a wrong law is caught).
"""

import math
from dataclasses import replace

import numpy as np
import pytest

from wind_factory.jsbsim.fdmexec import open_fdm
from wind_factory.jsbsim.parameters import write_parameters
from wind_factory.jsbsim.properties import Declared, P, get
from wind_factory.model.airframe import load_airframe
from wind_factory.model.propulsion import throttle_for_thrust, thrust_N
from wind_factory.randomise import airframe_with
from wind_factory.trim import make_solver
from wind_factory.trim.crosscheck import TOLERANCE, abs_difference, crosscheck_specs

FRACTION = P.declared("maraal", Declared.propeller_fraction).name
CD0 = P.declared("maraal", Declared.aero("CD0")).name
SPECS = crosscheck_specs(12, 11)


def _worst(a, b):
    both = [(x, y) for x, y in zip(a, b, strict=True) if x.converged and y.converged]
    assert len(both) >= 8
    return {q: max(float(abs_difference(q, getattr(x, q), getattr(y, q))) for x, y in both)
            for q in TOLERANCE}


def _agree(params):
    specs = [replace(s, params=params) for s in SPECS]
    a = make_solver(backend="inhouse", method="batched").solve_many(specs)
    b = make_solver(backend="jsbsim", fidelity="paper").solve_many(specs)
    assert [x.converged for x in a] == [y.converged for y in b]
    return _worst(a, b)


def test_levels_are_members_of_the_family():
    """f = 0 is T = throttle T_max exactly; f = 1 is the Beard & McLain law with the full
    level's own propeller numbers (read from maraal.xml)."""
    paper, full = load_airframe("maraal"), load_airframe("maraal", fidelity="full")
    assert paper.thrust.propeller_fraction == 0.0 and full.thrust.propeller_fraction == 1.0
    thr, V, rho = np.linspace(0.1, 1, 7), 27.0, 1.1
    assert np.array_equal(thrust_N(paper, thr, V, rho), thr * 80.0)
    bm = 0.5 * rho * 0.10 * 1.0 * ((50.0 * thr) ** 2 - V ** 2)
    assert np.allclose(thrust_N(full, thr, V, rho), bm, rtol=1e-15, atol=0)
    # the throttle guess inverts the law
    assert np.allclose(throttle_for_thrust(full, bm, V, rho), thr, rtol=1e-12)


@pytest.mark.parametrize("fraction", [0.0, 1.0, 0.4])
def test_inhouse_matches_jsbsim_at_each_level(fraction):
    """Both levels' laws (and a blend) on both models: the trims agree to the tolerance."""
    worst = _agree(((FRACTION, fraction),))
    assert all(worst[q] <= TOLERANCE[q] for q in TOLERANCE), worst


def test_payload_moves_mass_cg_inertia_like_jsbsim():
    """Mass, CG and inertia after a payload is set: in-house (parallel-axis theorem) equal to
    what JSBSim's FGMassBalance computes, to 1e-9 relative; and trims of the airframe with
    the CG moved agree (moment transfer of the aerodynamic force and the thrust)."""
    params = (("payload/mass-kg", 1.8), ("payload/x-m", 0.95), ("payload/z-m", -0.10))
    fdm = open_fdm("maraal_paper")
    fdm.reset_to_initial_conditions(0)
    write_parameters(fdm, params)
    fdm.run_ic()
    inh = airframe_with(load_airframe("maraal"), params)
    m = inh.mass
    got = [get(fdm, p) for p in (P.mass, P.ixx, P.iyy, P.izz)] + [-get(fdm, P.ixz)]
    want = [m.m_kg, m.Ixx_kgm2, m.Iyy_kgm2, m.Izz_kgm2, m.Ixz_kgm2]
    assert np.allclose(got, want, rtol=1e-9, atol=1e-12), (got, want)
    cg = inh.balance.cg_m
    assert math.isclose(get(fdm, P.cg_x), cg[0], rel_tol=1e-9)
    assert math.isclose(get(fdm, P.cg_z), cg[2], abs_tol=1e-9)
    worst = _agree(params + ((CD0, 0.036),))
    assert all(worst[q] <= TOLERANCE[q] for q in TOLERANCE), worst


def test_a_wrong_law_is_caught():
    """The check fails when the in-house law is not JSBSim's: the in-house model flies
    f = 0 where JSBSim flies f = 1."""
    specs = [replace(s, params=((FRACTION, 1.0),)) for s in SPECS]
    a = make_solver(backend="inhouse", method="batched").solve_many(SPECS)
    b = make_solver(backend="jsbsim", fidelity="paper").solve_many(specs)
    worst = _worst(a, b)
    assert worst["throttle"] > 100 * TOLERANCE["throttle"]
