"""Tests of wind_factory.model.atmosphere (US Standard Atmosphere 1976) against independent
references: the standard's published table, JSBSim 1.3.3 itself, and analytic limits.

Run: .venv/bin/python -m pytest tests/test_atmosphere.py -q
"""

from __future__ import annotations

import dataclasses
import math
import os
from decimal import Decimal

import numpy as np
import pytest

from wind_factory.jsbsim.properties import P
from wind_factory.model import atmosphere as atm

# ---------------------------------------------------------------------------------
# JSBSim 1.3.3's own unit conversions (docs/jsbsim-behaviour.md §7: slug/ft^3 x
# 515.378818 = kg/m^3; psf x 47.880259 = Pa; R / 1.8 = K). The foot is the international
# foot, 0.3048 m exactly.
# ---------------------------------------------------------------------------------
KGPM3_PER_SLUG_PER_FT3 = 515.378818
PA_PER_PSF = 47.880259
RANKINE_PER_KELVIN = 1.8
M_PER_FT = 0.3048

# Constants typed here independently of the module (US76 Table 2 / section 1.2), so the
# analytic checks do not just re-run the module's own arithmetic.
G0 = 9.80665                  # m/s^2
R_STAR = 8314.32              # J/(kmol K), US76 value
R0 = 6356766.0                # m
US76_M0 = 28.9644             # kg/kmol, the standard's M0
US76_P0 = 101325.0            # Pa, the standard's P0
# JSBSim 1.3.3: P0 = 2116.228 psf (FGStandardAtmosphere::InitModel) and
# Mair = 28.9645 kg/kmol (FGAtmosphere.h); the module follows both on purpose.
JSBSIM_P0 = 2116.228 * PA_PER_PSF
JSBSIM_M = 28.9645


def test_module_constants_have_the_documented_values():
    assert atm.SEA_LEVEL_PRESSURE_PA == pytest.approx(JSBSIM_P0, rel=1e-15)
    assert atm.SEA_LEVEL_PRESSURE_PA == pytest.approx(101325.545, abs=1e-3)
    assert atm.MOLAR_MASS_KG_PER_KMOL == JSBSIM_M
    assert atm.US76_M0_KG_PER_KMOL == US76_M0
    assert atm.US76_SEA_LEVEL_PRESSURE_PA == US76_P0
    assert (atm.G0_MPS2, atm.R_STAR_J_PER_KMOL_K, atm.R0_M) == (G0, R_STAR, R0)
    assert atm.T0_K == 288.15 and atm.GAMMA == 1.4
    assert atm.pressure_Pa(0.0) == pytest.approx(JSBSIM_P0, rel=1e-15)


# ---------------------------------------------------------------------------------
# 1. The published table: U.S. Standard Atmosphere 1976 (NOAA-S/T 76-1562,
#    NASA-TM-X-74335), Table I, geometric altitude, SI units. Values are typed as
#    printed (strings) so each check can use half a unit of the last printed digit.
#    Rows -5 km ... 25 km except 5 km: the 6-digit figures as transcribed from Table I
#    in the airinnova/ambiance test data (tests/table_data.py); 5 km and 30-86 km: the
#    5-digit figures of Table I (not re-read from a scan of the standard here).
#    Columns: z [m], T [K], p [Pa], rho [kg/m^3].
# ---------------------------------------------------------------------------------
US76_TABLE_I = [
    (-5000.0, "320.676", "1.77762e5", "1.93113"),
    (-2500.0, "304.406", "1.35205e5", "1.54731"),
    (0.0, "288.150", "1.01325e5", "1.2250"),
    (1000.0, "281.651", "8.98763e4", "1.11166"),
    (2000.0, "275.154", "7.95014e4", "1.00655"),
    (5000.0, "255.676", "5.4048e4", "7.3643e-1"),
    (11000.0, "216.774", "2.26999e4", "3.64801e-1"),
    (15000.0, "216.650", "1.21118e4", "1.94755e-1"),
    (20000.0, "216.650", "5.52929e3", "8.89097e-2"),
    (25000.0, "221.552", "2.54921e3", "4.00837e-2"),
    (30000.0, "226.509", "1.1970e3", "1.8410e-2"),
    (50000.0, "270.650", "7.9779e1", "1.0269e-3"),
    (70000.0, "219.585", "5.2209e0", "8.2829e-5"),
    (86000.0, "186.87", "3.7338e-1", "6.958e-6"),   # kinetic T: needs the Table 8 M/M0
]


def _half_ulp(printed: str, max_digits: int | None = None) -> float:
    """Half a unit in the last printed digit of a decimal string, or in its
    ``max_digits``-th significant digit if it prints more digits than that."""
    d = Decimal(printed)
    exponent = d.as_tuple().exponent
    if max_digits is not None:
        exponent = max(exponent, d.adjusted() - (max_digits - 1))
    return 0.5 * 10.0 ** exponent


@pytest.mark.parametrize("z, t_s, p_s, rho_s", US76_TABLE_I)
def test_table_I_to_the_stated_tolerance(z, t_s, p_s, rho_s):
    # Tolerance of the brief: 1e-4 relative in p and rho, 0.01 K in T. The module's
    # deliberate JSBSim constants (P0 0.545 Pa = 5.4e-6 relative high; M 28.9645
    # instead of 28.9644, 3.5e-6 relative) move p and rho by at most 1.1e-5 below
    # 25 km and 3.8e-5 at 86 km, well inside this table tolerance.
    s = atm.state(z)
    assert abs(s.temperature_K - float(t_s)) <= 0.01
    assert s.pressure_Pa == pytest.approx(float(p_s), rel=1e-4)
    assert s.density_kgpm3 == pytest.approx(float(rho_s), rel=1e-4)


@pytest.mark.parametrize("z, t_s, p_s, rho_s", US76_TABLE_I)
def test_table_I_to_its_printed_digits(z, t_s, p_s, rho_s):
    # Tighter: the table's digits. The table is moved to the module's constants with
    # the exact relations p' = P0' (p / P0)^(M'/M0) and rho' = rho (p'/p) (M'/M0)
    # (ln(p/P0) is proportional to M in every layer); the tolerance is then half a unit
    # in the last printed digit, carried through the same relations. T to 0.0005 K.
    # p and rho only to their 5th significant digit: the 6th digit of the 6-digit rows
    # sits up to 2.2 units (4e-6 relative, at 20 km) off the standard's own equations
    # evaluated with the standard's constants, so it is not trusted here.
    k = JSBSIM_M / US76_M0
    p_tab, rho_tab = float(p_s), float(rho_s)
    p_exp = JSBSIM_P0 * (p_tab / US76_P0) ** k
    rho_exp = rho_tab * (p_exp / p_tab) * k
    s = atm.state(z)
    assert abs(s.temperature_K - float(t_s)) <= _half_ulp(t_s) + 1e-9
    tol_p = _half_ulp(p_s, max_digits=5) * k * (p_exp / p_tab) + 1e-12 * p_exp
    tol_rho = _half_ulp(rho_s, max_digits=5) * (rho_exp / rho_tab) + 1e-12 * rho_exp
    assert abs(s.pressure_Pa - p_exp) <= tol_p
    assert abs(s.density_kgpm3 - rho_exp) <= tol_rho


# ---------------------------------------------------------------------------------
# 2. JSBSim 1.3.3 itself (c172x, its US76 standard atmosphere, geometric ic/h-sl-ft).
# ---------------------------------------------------------------------------------
JSBSIM_REL_TOL = 1e-6   # measured agreement is ~1.5e-9 (rho), ~4e-10 (T), ~3e-10 (p)
ALTS_TROPOSPHERE_M = np.linspace(0.0, 11000.0, 31)
ALTS_ISOTHERMAL_M = np.linspace(11100.0, 20000.0, 10)


@pytest.fixture(scope="module")
def jsbsim_fdm(tmp_path_factory):
    import jsbsim  # a dependency (pyproject): imported, not skipped when absent
    old = os.environ.get("JSBSIM_DEBUG")
    os.environ["JSBSIM_DEBUG"] = "0"          # no banner from the constructor
    try:
        fdm = jsbsim.FGFDMExec(None)
        fdm.set_debug_level(0)
        # c172x carries an <output> element: keep its CSV out of the working tree.
        fdm.set_output_path(str(tmp_path_factory.mktemp("jsbsim_out")))
        fdm.disable_output()
        assert fdm.load_model("c172x")
        fdm.disable_output()
    finally:
        if old is None:
            os.environ.pop("JSBSIM_DEBUG", None)
        else:
            os.environ["JSBSIM_DEBUG"] = old
    return fdm


def _jsbsim_atmosphere(fdm, alts_m):
    """JSBSim's (T [K], p [Pa], rho [kg/m^3], a [m/s]) at geometric altitudes [m]."""
    out = []
    # the property names from the registry; the unit conversions are this test's own
    for z in alts_m:
        fdm[P.ic_h.name] = z / M_PER_FT
        fdm.run_ic()
        assert fdm[P.h.name] * M_PER_FT == pytest.approx(z, abs=1e-6)
        out.append((
            fdm[P.temperature.name] / RANKINE_PER_KELVIN,
            fdm[P.pressure.name] * PA_PER_PSF,
            fdm[P.rho.name] * KGPM3_PER_SLUG_PER_FT3,
            fdm[P.sound_speed.name] * M_PER_FT,
        ))
    return np.array(out).T


@pytest.mark.parametrize("alts_m", [ALTS_TROPOSPHERE_M, ALTS_ISOTHERMAL_M],
                         ids=["0-11km", "11-20km"])
def test_matches_jsbsim(jsbsim_fdm, alts_m):
    t_j, p_j, rho_j, a_j = _jsbsim_atmosphere(jsbsim_fdm, alts_m)
    s = atm.state(alts_m)
    for name, mine, theirs in [("T", s.temperature_K, t_j), ("p", s.pressure_Pa, p_j),
                               ("rho", s.density_kgpm3, rho_j),
                               ("a", s.speed_of_sound_mps, a_j)]:
        rel = np.max(np.abs(mine / theirs - 1.0))
        assert rel <= JSBSIM_REL_TOL, f"{name}: max relative error {rel:.3e} vs JSBSim"


# ---------------------------------------------------------------------------------
# 3. Analytic limits.
# ---------------------------------------------------------------------------------
def _geopotential(z):
    return R0 * z / (R0 + z)


def _geometric(h):
    return R0 * h / (R0 - h)


def test_geopotential_altitude():
    z = np.array([-5000.0, 0.0, 11019.0, 86000.0])
    np.testing.assert_allclose(atm.geopotential_altitude_m(z), _geopotential(z), rtol=1e-15)
    assert _geometric(84852.0) == pytest.approx(86000.0, abs=0.1)
    assert atm.geopotential_altitude_m(_geometric(11000.0)) == pytest.approx(11000.0, abs=1e-9)


def test_troposphere_closed_form():
    z = np.linspace(-5000.0, _geometric(11000.0), 57)
    h = _geopotential(z)
    t = 288.15 - 0.0065 * h
    p = JSBSIM_P0 * (t / 288.15) ** (G0 * JSBSIM_M / (R_STAR * 0.0065))
    np.testing.assert_allclose(atm.temperature_K(z), t, rtol=1e-13)
    np.testing.assert_allclose(atm.pressure_Pa(z), p, rtol=1e-12)


def test_isothermal_layer_11_to_20_km():
    # Between geopotential 11 and 20 km T is constant and p falls as
    # exp(-g0 M dH / (R* T)) in geopotential altitude H.
    z = np.linspace(_geometric(11000.0) + 1e-6, _geometric(20000.0) - 1e-6, 41)
    t = atm.temperature_K(z)
    np.testing.assert_allclose(t, 216.65, rtol=0, atol=1e-9)
    p = atm.pressure_Pa(z)
    dh = _geopotential(z[1:]) - _geopotential(z[0])
    expected = np.exp(-G0 * JSBSIM_M * dh / (R_STAR * 216.65))
    np.testing.assert_allclose(p[1:] / p[0], expected, rtol=1e-12)


def test_hydrostatic_equilibrium():
    # dp/dz = -rho g(z), g(z) = g0 (r0 / (r0 + z))^2 (US76 Eq. 17), by central
    # differences; kept 10 m away from the layer boundaries.
    bounds = [_geometric(h) for h in (0.0, 11000.0, 20000.0, 32000.0, 47000.0,
                                      51000.0, 71000.0, 80000.0)]
    z = np.linspace(-4990.0, 85990.0, 301)
    z = z[np.min(np.abs(z[:, None] - np.array(bounds)[None, :]), axis=1) > 10.0]
    dz = 0.5
    dpdz = (atm.pressure_Pa(z + dz) - atm.pressure_Pa(z - dz)) / (2 * dz)
    g = G0 * (R0 / (R0 + z)) ** 2
    np.testing.assert_allclose(dpdz, -atm.density_kgpm3(z) * g, rtol=1e-7)


def test_layer_boundaries_are_continuous_with_the_standard_base_temperatures():
    base_h = [11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0]
    base_t = [216.65, 216.65, 228.65, 270.65, 270.65, 214.65]
    for h, t in zip(base_h, base_t, strict=True):
        z = _geometric(h)
        eps = 1e-6
        assert atm.temperature_K(z) == pytest.approx(t, abs=1e-9)
        for f in (atm.temperature_K, atm.pressure_Pa, atm.density_kgpm3):
            assert f(z - eps) == pytest.approx(f(z + eps), rel=1e-9), (h, f.__name__)
    # top of layer 7: T_M = 214.65 - 2 * 13.852 = 186.946 K, kinetic T = T_M * 0.999579
    assert atm.temperature_K(86000.0) == pytest.approx(
        (214.65 - 2.0e-3 * (_geopotential(86000.0) - 71000.0)) * 0.999579, rel=1e-12)


def test_ideal_gas_and_speed_of_sound_consistency():
    z = np.linspace(-5000.0, 79999.0, 200)       # below 80 km T = T_M
    s = atm.state(z)
    np.testing.assert_allclose(s.pressure_Pa,
                               s.density_kgpm3 * R_STAR / JSBSIM_M * s.temperature_K, rtol=1e-13)
    np.testing.assert_allclose(s.speed_of_sound_mps,
                               np.sqrt(1.4 * s.pressure_Pa / s.density_kgpm3), rtol=1e-13)


# ---------------------------------------------------------------------------------
# API: scalars, arrays, the state record, errors.
# ---------------------------------------------------------------------------------
FUNCS = [atm.temperature_K, atm.pressure_Pa, atm.density_kgpm3, atm.speed_of_sound_mps,
         atm.geopotential_altitude_m]


@pytest.mark.parametrize("f", FUNCS, ids=lambda f: f.__name__)
@pytest.mark.parametrize("x", [1234.5, 1234, np.float64(1234.5), np.array(1234.5)],
                         ids=["float", "int", "np.float64", "0-d array"])
def test_scalar_in_float_out(f, x):
    y = f(x)
    assert type(y) is float
    assert math.isfinite(y)


@pytest.mark.parametrize("f", FUNCS, ids=lambda f: f.__name__)
def test_array_in_array_out(f):
    z = np.array([[0.0, 1000.0, 5000.0], [11000.0, 20000.0, 86000.0]])
    y = f(z)
    assert isinstance(y, np.ndarray) and y.shape == z.shape and y.dtype == np.float64
    np.testing.assert_array_equal(y, np.vectorize(f)(z))
    y_list = f([0.0, 1000.0])
    assert isinstance(y_list, np.ndarray) and y_list.shape == (2,)


def test_state_record():
    s = atm.state(3000.0)
    assert all(type(getattr(s, fld.name)) is float for fld in dataclasses.fields(s))
    assert s.altitude_m == 3000.0
    assert s.temperature_K == atm.temperature_K(3000.0)
    assert s.pressure_Pa == atm.pressure_Pa(3000.0)
    assert s.density_kgpm3 == atm.density_kgpm3(3000.0)
    assert s.speed_of_sound_mps == atm.speed_of_sound_mps(3000.0)
    assert s.geopotential_altitude_m == atm.geopotential_altitude_m(3000.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.pressure_Pa = 0.0
    z = np.array([0.0, 3000.0, 9000.0])
    sa = atm.state(z)
    assert isinstance(sa.density_kgpm3, np.ndarray) and sa.density_kgpm3.shape == (3,)
    np.testing.assert_array_equal(sa.density_kgpm3, atm.density_kgpm3(z))
    z[0] = 1.0                                    # the record keeps its own copy
    assert sa.altitude_m[0] == 0.0


def test_range_ends_are_accepted():
    assert atm.pressure_Pa(atm.ALTITUDE_MIN_M) > atm.pressure_Pa(0.0)
    assert 0.0 < atm.pressure_Pa(atm.ALTITUDE_MAX_M) < 1.0


@pytest.mark.parametrize("f", FUNCS + [atm.state], ids=lambda f: f.__name__)
@pytest.mark.parametrize("bad", [float("nan"), [0.0, float("nan")], float("inf"),
                                 -float("inf"), 86000.5, -5000.5, [0.0, 90000.0], "high"],
                         ids=["nan", "nan-in-array", "inf", "-inf", "above", "below",
                              "above-in-array", "text"])
def test_bad_altitude_raises_naming_altitude_m(f, bad):
    with pytest.raises(ValueError, match="altitude_m"):
        f(bad)
