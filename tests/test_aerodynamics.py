"""Tests of wind_factory.model.aerodynamics and wind_factory.model.propulsion against JSBSim 1.3.3 flying
the paper-equivalent model (aircraft/maraal_paper): at random frozen states, the in-house
forces and moments, evaluated at JSBSim's own air data (alpha, beta, V, rho, body rates,
alpha-dot, beta-dot, surface positions read back through the boundary), equal JSBSim's
``forces/fb?-aero-lbs`` and ``moments/?-aero-lbsft``; the thrust equals
``forces/fbx-external-lbs``.

Run: .venv/bin/python -m pytest tests/test_aerodynamics.py -q
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from states import random_state

from wind_factory.jsbsim.properties import P
from wind_factory.jsbsim.state import evaluate, snapshot
from wind_factory.model import frames
from wind_factory.model.aerodynamics import coefficients, forces_moments
from wind_factory.model.propulsion import thrust_N

N_STATES = 150
REL_TOL = 1e-7      # the brief's tolerance; identical formulas at identical inputs give ~1e-14


READ = dict(alpha_rad=P.alpha, beta_rad=P.beta, airspeed_mps=P.vt, rho_kgpm3=P.rho, p_radps=P.p,
            q_radps=P.q, r_radps=P.r, alphadot_radps=P.alphadot, betadot_radps=P.betadot,
            elevator_rad=P.elevator_pos,
            aileron_rad=P.aileron_pos, rudder_rad=P.rudder_pos,
            fx=P.fx_aero, fy=P.fy_aero, fz=P.fz_aero, l=P.l_aero, m=P.m_aero, n=P.n_aero,
            fx_ext=P.fx_ext, throttle=P.throttle_pos)


@pytest.fixture(scope="module")
def cases(fdm):
    rng = np.random.default_rng(42)
    states, rows = [], []
    for i in range(N_STATES):
        st = random_state(rng, i)
        evaluate(fdm, st)
        states.append(st)
        rows.append(snapshot(fdm, READ))
    cols = {k: np.array([r[k] for r in rows]) for k in READ}
    return states, cols


INPUTS = ("alpha_rad", "beta_rad", "airspeed_mps", "rho_kgpm3", "p_radps", "q_radps", "r_radps",
          "alphadot_radps", "betadot_radps", "elevator_rad", "aileron_rad", "rudder_rad")


def test_the_states_are_what_was_asked(cases, airframe):
    """Sanity of the reference: JSBSim's air data equal the frozen state's (so the sweep
    spans what it claims) and the surfaces sit at command x limit."""
    states, c = cases
    for i, st in enumerate(states):
        v_air = frames.air_relative_body([st.u_b_mps, st.v_b_mps, st.w_b_mps], st.wind_ned_mps,
                                         st.phi_rad, st.theta_rad, st.psi_rad)
        V, a, b = frames.airdata(v_air)
        assert c["airspeed_mps"][i] == pytest.approx(V, rel=1e-10)
        assert c["alpha_rad"][i] == pytest.approx(a, abs=1e-10)
        assert c["beta_rad"][i] == pytest.approx(b, abs=1e-10)
        assert c["elevator_rad"][i] == pytest.approx(st.elevator_cmd * airframe.limits.elevator_max_rad,
                                                     rel=1e-12)
    assert c["airspeed_mps"].min() >= 20.0 - 1e-9 and c["airspeed_mps"].max() <= 35.0 + 1e-9
    assert np.ptp(c["alphadot_radps"]) > 0.5 and np.ptp(c["betadot_radps"]) > 0.1   # rate terms exercised


def test_forces_and_moments_match_jsbsim(cases, airframe):
    """Per component: |in-house - JSBSim| / max(|component|, 1e-6 x scale) <= 1e-7, with
    scale = q S (forces) and q S b (moments) of the state."""
    _, c = cases
    F, M = forces_moments(airframe, **{k: c[k] for k in INPUTS})
    F_j = np.column_stack([c["fx"], c["fy"], c["fz"]])
    M_j = np.column_stack([c["l"], c["m"], c["n"]])
    qS = 0.5 * c["rho_kgpm3"] * c["airspeed_mps"] ** 2 * airframe.geometry.S_m2
    relF = np.abs(F - F_j) / np.maximum(np.abs(F_j), 1e-6 * qS[:, None])
    relM = np.abs(M - M_j) / np.maximum(np.abs(M_j), 1e-6 * (qS * airframe.geometry.b_m)[:, None])
    print(f"\naero forces: max rel error per component (x, y, z) {relF.max(0)}")
    print(f"aero moments: max rel error per component (l, m, n) {relM.max(0)}")
    assert relF.max() <= REL_TOL
    assert relM.max() <= REL_TOL
    # the comparison is not vacuous: forces of hundreds of newtons, all components exercised
    assert np.abs(F_j).max(0).min() > 1.0 and np.abs(M_j).max(0).min() > 1.0


def test_comparison_detects_a_wrong_coefficient(cases, airframe):
    """The same comparison fails for an airframe whose Cnbeta is off by 1 %."""
    _, c = cases
    bad = dataclasses.replace(airframe,
                              aero=dataclasses.replace(airframe.aero, Cnbeta=airframe.aero.Cnbeta * 1.01))
    _, M = forces_moments(bad, **{k: c[k] for k in INPUTS})
    rel = np.abs(M[:, 2] - c["n"]) / np.maximum(np.abs(c["n"]), 1e-6)
    assert rel.max() > 1e-3


def test_coefficients_at_a_hand_computed_state(airframe):
    """Eqs. 19-21, 24 written out by hand at one state (independent arithmetic)."""
    a, g = airframe.aero, airframe.geometry
    kw = dict(alpha_rad=0.07, beta_rad=-0.05, airspeed_mps=27.0, p_radps=0.1, q_radps=-0.2,
              r_radps=0.15, alphadot_radps=0.3, betadot_radps=-0.4, elevator_rad=-0.05,
              aileron_rad=0.02, rudder_rad=0.03)
    CL, CD, CY, Cl, Cm, Cn = coefficients(airframe, **kw)
    c2v, b2v = g.c_m / 54.0, g.b_m / 54.0
    CL_ref = a.CL0 + a.CLalpha * 0.07 + a.CLde * -0.05 + a.CLq * -0.2 * c2v + a.CLalphadot * 0.3 * c2v
    k = 1.0 / (np.pi * (g.b_m ** 2 / g.S_m2) * a.oswald_e)
    assert CL == pytest.approx(CL_ref, rel=1e-14)
    assert CD == pytest.approx(a.CD0 + k * CL_ref ** 2, rel=1e-14)
    assert CY == pytest.approx(a.CY0 + a.CYbeta * -0.05 + a.CYda * 0.02 + a.CYdr * 0.03 + a.CYp * 0.1 * b2v
                               + a.CYr * 0.15 * b2v + a.CYbetadot * -0.4 * b2v, rel=1e-14)
    assert Cn == pytest.approx(a.Cn0 + a.Cnbeta * -0.05 + a.Cnp * 0.1 * b2v + a.Cnr * 0.15 * b2v
                               + a.Cnda * 0.02 + a.Cndr * 0.03, rel=1e-14)
    assert k == pytest.approx(airframe.k_induced, rel=1e-15)


def test_thrust_matches_jsbsim_external_force(cases, airframe):
    """T = throttle x T_max (Eq. 16) vs JSBSim's forces/fbx-external-lbs, 1e-7 relative.
    thrust.xml converts N to lbf with JSBSim's own lbf (slug x ft/s^2 with its 32.174049 lb
    slug: 1 N = 0.2248089400 lbf); the test prints the figure."""
    _, c = cases
    T = thrust_N(airframe, c["throttle"])
    mask = c["throttle"] > 0.05
    rel = np.abs(T[mask] - c["fx_ext"][mask]) / np.abs(c["fx_ext"][mask])
    print(f"\nthrust: max rel error {rel.max():.3e}")
    assert rel.max() <= REL_TOL
    assert np.abs(T - c["fx_ext"]).max() <= REL_TOL * airframe.thrust.T_max_N
    assert c["fx_ext"].max() > 0.5 * airframe.thrust.T_max_N
