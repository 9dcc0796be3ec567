"""Tests of wind_factory.model.airframe: every number the in-house model reads from the aircraft
XML equals what JSBSim 1.3.3 itself holds after loading the same file (converted with the
boundary's constants), the inertia coefficients solve Euler's equations, the sign of I_xz
is the one JSBSim flies, and the two fidelity levels share their coefficients.

Run: .venv/bin/python -m pytest tests/test_airframe.py -q
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from wind_factory.jsbsim.fdmexec import open_fdm
from wind_factory.jsbsim.properties import Declared, P, get
from wind_factory.jsbsim.state import FrozenState, evaluate
from wind_factory.jsbsim.units import FT_TO_M, SLUG_TO_KG, SLUGFT2_TO_KGM2
from wind_factory.model import dynamics
from wind_factory.model.airframe import AeroCoefficients, MassProperties, load_airframe

REL = 1e-12     # values read twice from one file and converted: round-off only


@pytest.fixture(scope="module")
def paper():
    return load_airframe("maraal")


@pytest.fixture(scope="module")
def full():
    return load_airframe("maraal", fidelity="full")


@pytest.fixture(scope="module")
def fdm_paper():
    return open_fdm("maraal_paper")


@pytest.fixture(scope="module")
def fdm_full():
    return open_fdm("maraal")


def _aero_property(field_name: str) -> str:
    return P.declared("maraal", Declared.aero(field_name)).name


def _declared(suffix: str) -> str:
    return P.declared("maraal", suffix).name


# ----------------------------------------------------------------------------------------
# Every dataclass value vs JSBSim's loaded model
def test_paper_airframe_is_the_paper_model(paper):
    assert paper.name == "maraal_paper"
    assert paper.fidelity == "paper"
    assert paper.xml_path.endswith("aircraft/maraal_paper/maraal_paper.xml")


def test_geometry_and_mass_equal_jsbsim(paper, fdm_paper):
    f = fdm_paper
    g, m = paper.geometry, paper.mass
    pairs = {
        "S": (g.S_m2, f[P.wing_area.name] * FT_TO_M ** 2),
        "b": (g.b_m, f[P.wing_span.name] * FT_TO_M),
        "c": (g.c_m, f[P.chord.name] * FT_TO_M),
        "m": (m.m_kg, f[P.mass.name] * SLUG_TO_KG),
        "Ixx": (m.Ixx_kgm2, f[P.ixx.name] * SLUGFT2_TO_KGM2),
        "Iyy": (m.Iyy_kgm2, f[P.iyy.name] * SLUGFT2_TO_KGM2),
        "Izz": (m.Izz_kgm2, f[P.izz.name] * SLUGFT2_TO_KGM2),
        # JSBSim's inertia/ixz-slugs_ft2 is its tensor element J_xz = -integral(x z dm)
        # (the <ixz> figure, default negated_crossproduct_inertia); the airframe holds
        # +integral(x z dm). The sign itself is tested dynamically below.
        "Ixz": (m.Ixz_kgm2, -f[P.ixz.name] * SLUGFT2_TO_KGM2),
    }
    for name, (ours, theirs) in pairs.items():
        assert ours == pytest.approx(theirs, rel=REL), name
    assert m.Ixz_kgm2 != 0.0
    # the mass JSBSim flies is also what the boundary's Prop reads
    assert get(f, P.mass) == pytest.approx(m.m_kg, rel=REL)
    # the figures are the XML's in SI (KG*M2 via JSBSim's 1.35594: 9e-5 from the nominal)
    assert m.m_kg == pytest.approx(12.0, rel=1e-12)
    assert g.S_m2 == pytest.approx(1.20, rel=1e-7) and g.b_m == pytest.approx(4.0, rel=1e-7)
    assert m.Ixx_kgm2 == pytest.approx(3.00, rel=2e-4) and m.Ixz_kgm2 == pytest.approx(0.12, rel=2e-4)


def test_coefficients_limits_and_thrust_equal_jsbsim(paper, fdm_paper):
    f = fdm_paper
    for fld in dataclasses.fields(AeroCoefficients):
        ours = getattr(paper.aero, fld.name)
        theirs = f[_aero_property(fld.name)]
        assert ours == pytest.approx(theirs, rel=REL, abs=0.0), fld.name
    # not all zero: the comparison means something
    assert sum(abs(getattr(paper.aero, x.name)) > 0 for x in dataclasses.fields(AeroCoefficients)) > 20
    lim = paper.limits
    assert lim.elevator_max_rad == pytest.approx(f[_declared(Declared.elevator_max_rad)], rel=REL)
    assert lim.aileron_max_rad == pytest.approx(f[_declared(Declared.aileron_max_rad)], rel=REL)
    assert lim.rudder_max_rad == pytest.approx(f[_declared(Declared.rudder_max_rad)], rel=REL)
    assert paper.thrust.T_max_N == pytest.approx(f[_declared(Declared.thrust_max_n)], rel=REL)
    # k = 1/(pi AR e) (docs/paper-departures.md §6), as JSBSim's function computes it from its own metrics
    # (JSBSim's pi is typed to 15 digits: 1e-15)
    assert paper.k_induced == pytest.approx(f[P.maraal_k_induced.name], rel=REL)
    assert f[_declared(Declared.fidelity_full)] == 0.0


def test_surface_limits_are_what_a_full_command_deflects(paper, fdm_paper):
    """JSBSim's normalised command c deflects the surface by c x limit."""
    st = FrozenState(phi_rad=0.0, theta_rad=0.05, psi_rad=0.0, u_b_mps=28.0, v_b_mps=0.0, w_b_mps=1.5,
                         elevator_cmd=0.7, aileron_cmd=-0.4, rudder_cmd=0.9, throttle=0.3)
    evaluate(fdm_paper, st)
    lim = paper.limits
    assert get(fdm_paper, P.elevator_pos) == pytest.approx(0.7 * lim.elevator_max_rad, rel=1e-12)
    assert get(fdm_paper, P.aileron_pos) == pytest.approx(-0.4 * lim.aileron_max_rad, rel=1e-12)
    assert get(fdm_paper, P.rudder_pos) == pytest.approx(0.9 * lim.rudder_max_rad, rel=1e-12)


# ----------------------------------------------------------------------------------------
# The inertia coefficients solve Euler's equations
def _check_gammas(mp: MassProperties, rng, n=200):
    Ixx, Iyy, Izz, Ixz = mp.Ixx_kgm2, mp.Iyy_kgm2, mp.Izz_kgm2, mp.Ixz_kgm2
    J = np.array([[Ixx, 0.0, -Ixz], [0.0, Iyy, 0.0], [-Ixz, 0.0, Izz]])
    G1, G2, G3, G4, G5, G6 = mp.gammas()
    worst = 0.0
    for _ in range(n):
        w = rng.uniform(-1.0, 1.0, 3)
        M = rng.uniform(-10.0, 10.0, 3)
        ref = np.linalg.solve(J, M - np.cross(w, J @ w))     # independent reference
        p, q, r = w
        l_roll, _, nn = M
        pdot = G1 * p * q - G2 * q * r + G3 * l_roll + G4 * nn    # Eq. 4
        rdot = G5 * p * q - G1 * q * r + G4 * l_roll + G6 * nn    # Eq. 6
        scale = np.abs(ref).max()
        err = max(abs(pdot - ref[0]), abs(rdot - ref[2])) / scale
        worst = max(worst, err)
    return worst


def test_gammas_solve_eulers_equations(paper):
    rng = np.random.default_rng(7)
    assert _check_gammas(paper.mass, rng) <= 1e-12
    # a body with a large product of inertia and unequal moments, so every Ixz term and the
    # Gamma_5 form (docs/paper-departures.md §7) matter at the 1e-12 level
    big = MassProperties(m_kg=1.0, Ixx_kgm2=2.0, Iyy_kgm2=5.0, Izz_kgm2=4.0, Ixz_kgm2=1.3)
    assert _check_gammas(big, rng) <= 1e-12
    neg = dataclasses.replace(big, Ixz_kgm2=-0.9)
    assert _check_gammas(neg, rng) <= 1e-12


def test_gammas_check_is_sensitive():
    """The reference above detects a single wrong coefficient: Gamma_5 with the sign of its
    Ixz^2 term flipped (docs/paper-departures.md §7 is about exactly this coefficient)."""
    mp = MassProperties(m_kg=1.0, Ixx_kgm2=2.0, Iyy_kgm2=5.0, Izz_kgm2=4.0, Ixz_kgm2=1.3)

    class Wrong(MassProperties):
        def gammas(self):
            g = list(super().gammas())
            g[4] = ((self.Ixx_kgm2 - self.Iyy_kgm2) * self.Ixx_kgm2 - self.Ixz_kgm2 ** 2) / (
                self.Ixx_kgm2 * self.Izz_kgm2 - self.Ixz_kgm2 ** 2)
            return tuple(g)

    wrong = Wrong(**dataclasses.asdict(mp))
    assert _check_gammas(wrong, np.random.default_rng(3), n=20) > 1e-3


# ----------------------------------------------------------------------------------------
# The sign of I_xz, as JSBSim flies it
def _aileron_only_state():
    # zero rates, zero wind, wings level, beta = 0: the only moments are the aileron's
    # l = qS b Clda da and n = qS b Cnda da (plus Cm), so [pdot, rdot] = J2^-1 [l, n]
    return FrozenState(phi_rad=0.0, theta_rad=0.04, psi_rad=0.3, u_b_mps=27.0, v_b_mps=0.0, w_b_mps=1.2,
                           altitude_m=800.0, aileron_cmd=0.8, elevator_cmd=0.0,
                           rudder_cmd=0.0, throttle=0.5)


def test_ixz_sign_in_jsbsim_response_to_an_aileron(paper, fdm_paper):
    f = fdm_paper
    st = _aileron_only_state()
    acc = evaluate(f, st)
    pdot, rdot = acc[3], acc[5]
    l_roll, n = get(f, P.l_aero), get(f, P.n_aero)
    assert abs(l_roll) > 10.0 and abs(n) < 0.1 * abs(l_roll)         # an aileron moment, small yaw
    mp = paper.mass

    def solve(ixz):
        J2 = np.array([[mp.Ixx_kgm2, -ixz], [-ixz, mp.Izz_kgm2]])
        return np.linalg.solve(J2, [l_roll, n])

    good, flipped = solve(mp.Ixz_kgm2), solve(-mp.Ixz_kgm2)
    # with Ixz as loaded JSBSim's response is reproduced (1e-10: both sides use JSBSim's l, n)
    np.testing.assert_allclose([pdot, rdot], good, rtol=1e-10)
    # the flipped sign is far off in rdot (Gamma_4 l is comparable to Gamma_6 n)
    assert abs(flipped[1] - rdot) > 0.2 * abs(rdot)
    # rdot/pdot = (Ixz l + Ixx n) / (Izz l + Ixz n)
    ratio = (mp.Ixz_kgm2 * l_roll + mp.Ixx_kgm2 * n) / (mp.Izz_kgm2 * l_roll + mp.Ixz_kgm2 * n)
    assert rdot / pdot == pytest.approx(ratio, rel=1e-9)


def test_ixz_sign_in_house_vs_jsbsim(paper, fdm_paper, monkeypatch):
    """The in-house dynamics with Ixz as loaded match JSBSim's pdot, rdot; with the sign
    flipped they do not. Density is taken from JSBSim for this comparison (the atmosphere
    module differs from JSBSim's by 1.3e-8, irrelevant to a sign)."""
    f = fdm_paper
    st = _aileron_only_state()
    acc = evaluate(f, st)
    rho = get(f, P.rho)
    monkeypatch.setattr(dynamics.atmosphere, "density_kgpm3",
                        lambda h: np.full_like(np.asarray(h, float), rho))
    lim = paper.limits
    x = np.array([st.u_b_mps, st.v_b_mps, st.w_b_mps, 0, 0, 0, st.phi_rad, st.theta_rad, st.psi_rad,
                  0, 0, -st.altitude_m])
    ctrl = np.array([st.elevator_cmd * lim.elevator_max_rad, st.aileron_cmd * lim.aileron_max_rad,
                     st.rudder_cmd * lim.rudder_max_rad, st.throttle])
    ours = dynamics.derivatives(x, ctrl, np.zeros(3), paper)[:6]
    flipped_af = dataclasses.replace(paper,
                                     mass=dataclasses.replace(paper.mass, Ixz_kgm2=-paper.mass.Ixz_kgm2))
    flipped = dynamics.derivatives(x, ctrl, np.zeros(3), flipped_af)[:6]
    # 1e-8 relative: everything but the inertia is identical input
    np.testing.assert_allclose(ours[[3, 5]], acc[[3, 5]], rtol=1e-8)
    assert abs(flipped[5] - acc[5]) > 0.2 * abs(acc[5])
    assert abs(flipped[3] - acc[3]) > 1e-4 * abs(acc[3])


# ----------------------------------------------------------------------------------------
# The two fidelity levels
def test_full_and_paper_models_share_coefficients(paper, full, fdm_paper, fdm_full):
    assert full.name == "maraal" and full.fidelity == "full"
    for part in ("geometry", "mass", "aero", "limits", "balance"):
        assert getattr(full, part) == getattr(paper, part), part
    # the thrust law: the same family and numbers, each level its own member of it
    assert dataclasses.replace(full.thrust, propeller_fraction=0.0) == paper.thrust
    assert (full.thrust.propeller_fraction, paper.thrust.propeller_fraction) == (1.0, 0.0)
    # and JSBSim loads the same numbers into both models
    names = [_aero_property(x.name) for x in dataclasses.fields(AeroCoefficients)] + [
        _declared(s) for s in (Declared.elevator_max_rad, Declared.aileron_max_rad,
                               Declared.rudder_max_rad, Declared.thrust_max_n)] + [
        p.name for p in (P.maraal_k_induced, P.wing_area, P.wing_span, P.chord, P.mass, P.ixx, P.iyy,
                         P.izz, P.ixz)]
    for n in names:
        assert fdm_full[n] == fdm_paper[n], n
    assert fdm_full[_declared(Declared.fidelity_full)] == 1.0


def test_planets(paper, full, fdm_paper):
    assert full.planet is None                      # JSBSim's default rotating WGS84
    pl = paper.planet
    assert pl is not None
    assert pl.rotation_radps == 0.0 and pl.J2 == 0.0
    assert pl.radius_m == pytest.approx(6.371e9, rel=1e-8)
    g0, g2000 = pl.gravity(0.0), pl.gravity(2000.0)
    assert g0 == pytest.approx(9.80665, rel=2e-8)   # JSBSim's 32.174049 ft/s^2: 1.4e-8 above g0
    assert 0.0 < (g0 - g2000) / g0 < 1e-6            # 2h/R = 6.3e-7
    # the planet JSBSim flies: its gravity at the evaluated altitude equals the in-house law
    for h in (100.0, 1000.0, 2000.0):
        evaluate(fdm_paper, FrozenState(phi_rad=0, theta_rad=0, psi_rad=0, u_b_mps=25.0, v_b_mps=0, w_b_mps=0,
                                        altitude_m=h))
        assert get(fdm_paper, P.gravity) == pytest.approx(pl.gravity(get(fdm_paper, P.h)), rel=1e-12)
