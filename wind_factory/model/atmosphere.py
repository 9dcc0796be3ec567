"""U.S. Standard Atmosphere 1976 (US76), -5 km to 86 km geometric, in SI units.

Reference: *U.S. Standard Atmosphere, 1976*, NOAA / NASA / USAF, NOAA-S/T 76-1562
(NASA-TM-X-74335): Table 4 (the seven layers of the molecular-scale temperature),
Eqs. 18 (geopotential altitude), 33a/33b (pressure), 42 (density), 50 (speed of
sound) and Table 8 (molecular-weight ratio M/M0 from 80 to 86 km).

Every public function takes the **geometric** altitude above mean sea level
``altitude_m`` [m] (a float, or anything ``numpy.asarray`` accepts) and is vectorised:
a scalar in gives a Python ``float`` out, an array in gives a ``numpy.ndarray`` of the
same shape out. Internally the geometric altitude z becomes the geopotential altitude
H = r0 z / (r0 + z), r0 = 6 356 766 m, as US76 does, and the temperature profile is the
standard's piecewise-linear molecular-scale temperature T_M(H).

Valid range: ``ALTITUDE_MIN_M`` = -5 000 m (the bottom of the standard's tables; the
first layer continued downwards) to ``ALTITUDE_MAX_M`` = 86 000 m (geopotential
84 852 m, the top of the seventh layer). Outside it, or for NaN, every function raises
``ValueError`` naming ``altitude_m``.

Two constants deliberately follow JSBSim 1.3.3 instead of the standard, so that this
model agrees with the JSBSim runs it cross-checks to ~1e-9 relative:

* ``SEA_LEVEL_PRESSURE_PA`` = 2116.228 psf = 101 325.545 Pa (US76: 101 325 Pa);
* ``MOLAR_MASS_KG_PER_KMOL`` = 28.9645 kg/kmol (US76: M0 = 28.9644), the value
  hard-coded in JSBSim's ``FGAtmosphere::Mair``. With the standard's 28.9644 this model
  and JSBSim differ by 3.5e-6 in sea-level density and by 3.5e-6 * ln(p0/p) in
  pressure (5.2e-6 at 11 km, 1.0e-5 at 20 km), which is what was measured.

Effect against the standard proper: pressure is exactly
p = P0' * (p_US76 / P0)^(M'/M0) (ln(p/P0) is proportional to M in every layer);
density follows with a further factor M'/M0. That is +5.4e-6 relative in pressure and
+8.8e-6 in density at sea level, within 1.1e-5 for both from -5 to 25 km, and
-3.8e-5 / -3.4e-5 at 86 km: the size of the rounding in the 5-6 significant digits the
US76 tables print. Temperature does not change; the speed of sound shifts by -1.7e-6.

Below 80 km the molecular weight is constant and the kinetic temperature T equals T_M.
From 80 km to 86 km US76 lets M/M0 fall from 1 to 0.999579 (Table 8); the kinetic
temperature there is T = T_M * M/M0 (Table 8 interpolated linearly in z). Pressure,
density and the speed of sound depend on T_M/M0 = T/M only, so they need no correction.
JSBSim leaves this out: its temperature is T_M at every height (up to 0.08 K, 4.2e-4
relative, above the kinetic temperature at 86 km).
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "G0_MPS2",
    "R_STAR_J_PER_KMOL_K",
    "MOLAR_MASS_KG_PER_KMOL",
    "US76_M0_KG_PER_KMOL",
    "R0_M",
    "GAMMA",
    "T0_K",
    "SEA_LEVEL_PRESSURE_PA",
    "US76_SEA_LEVEL_PRESSURE_PA",
    "ALTITUDE_MIN_M",
    "ALTITUDE_MAX_M",
    "AtmosphereState",
    "geopotential_altitude_m",
    "temperature_K",
    "pressure_Pa",
    "density_kgpm3",
    "speed_of_sound_mps",
    "state",
]

# ---------------------------------------------------------------------------------
# Constants. US76 values unless stated (Table 2 and section 1.2 of the standard).
# ---------------------------------------------------------------------------------
G0_MPS2 = 9.80665
"""Sea-level standard acceleration of gravity g0 [m/s^2]."""

R_STAR_J_PER_KMOL_K = 8314.32
"""Universal gas constant R* as US76 defines it [J/(kmol K)] (not the CODATA value)."""

US76_M0_KG_PER_KMOL = 28.9644
"""The standard's sea-level mean molecular weight M0 [kg/kmol]; for reference only,
the model uses ``MOLAR_MASS_KG_PER_KMOL``."""

MOLAR_MASS_KG_PER_KMOL = 28.9645
"""Mean molecular weight of air used below 80 km, M' [kg/kmol]: JSBSim's, **not** US76's.

JSBSim 1.3.3 defines ``FGAtmosphere::Mair = 28.9645 * kgtoslug / 1000`` (src/models/
FGAtmosphere.h) and uses it in both the pressure exponent g0 M / (R* L) and the gas
constant R* / M. Against JSBSim's ``atmosphere/rho-slugs_ft3`` and ``atmosphere/P-psf``
the standard's 28.9644 leaves a 3.5e-6 relative density error at sea level growing to
1.0e-5 in pressure at 20 km; 28.9645 brings both to ~1e-9. The 3.5e-6 relative change
is below the printed precision of the standard's tables (see the module docstring).
"""

R0_M = 6356766.0
"""Effective Earth radius r0 of the geometric/geopotential conversion [m]."""

GAMMA = 1.40
"""Ratio of specific heats of air [-], as used by US76 for the speed of sound."""

T0_K = 288.15
"""Sea-level temperature [K]."""

US76_SEA_LEVEL_PRESSURE_PA = 101325.0
"""The standard's sea-level pressure [Pa]; for reference only, the model uses
``SEA_LEVEL_PRESSURE_PA``."""

_JSBSIM_PA_PER_PSF = 47.880259
"""JSBSim 1.3.3's own pound-per-square-foot to pascal factor [Pa/psf]."""

SEA_LEVEL_PRESSURE_PA = 2116.228 * _JSBSIM_PA_PER_PSF  # = 101325.5447... Pa
"""Sea-level pressure P0' [Pa]: JSBSim's 2116.228 psf, **not** US76's 101 325 Pa.

JSBSim 1.3.3 initialises its standard atmosphere with P0 = 2116.228 psf (measured, see
docs/jsbsim-behaviour.md §7, and its
``FGStandardAtmosphere::InitModel``); with JSBSim's own factor 47.880259 Pa/psf that
is 101 325.545 Pa. The same number here keeps this model and JSBSim in agreement to
~1e-9 relative, which the project's cross-checks of JSBSim trims rely on. The offset
from the standard (0.545 Pa, 5.4e-6 relative) scales every pressure and density by the
same factor and is below the printed precision of the US76 tables.
"""

ALTITUDE_MIN_M = -5000.0
"""Lowest accepted geometric altitude [m] (the bottom of the US76 tables)."""

ALTITUDE_MAX_M = 86000.0
"""Highest accepted geometric altitude [m] (geopotential 84 852 m, US76 layer 7 top)."""

# Layer bases: geopotential altitude H_b [m] and lapse rate L_b = dT_M/dH [K/m]
# (US76 Table 4). The seventh layer ends at H = 84 852 m (z = 86 000 m).
_H_BASE_M = np.array([0.0, 11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0])
_LAPSE_K_PER_M = np.array([-6.5e-3, 0.0, 1.0e-3, 2.8e-3, 0.0, -2.8e-3, -2.0e-3])

# g0 M' / R* [K/m], the hydrostatic constant in geopotential altitude.
_GMR_K_PER_M = G0_MPS2 * MOLAR_MASS_KG_PER_KMOL / R_STAR_J_PER_KMOL_K


def _layer_bases() -> tuple[np.ndarray, np.ndarray]:
    """Base molecular-scale temperature T_M,b [K] and base pressure P_b [Pa] of each
    layer, chained upwards from (T0_K, SEA_LEVEL_PRESSURE_PA) with Eqs. 33a/33b."""
    t_base = np.empty_like(_H_BASE_M)
    p_base = np.empty_like(_H_BASE_M)
    t_base[0] = T0_K
    p_base[0] = SEA_LEVEL_PRESSURE_PA
    for b in range(1, _H_BASE_M.size):
        dh = _H_BASE_M[b] - _H_BASE_M[b - 1]
        lapse = _LAPSE_K_PER_M[b - 1]
        t_base[b] = t_base[b - 1] + lapse * dh
        if lapse == 0.0:
            p_base[b] = p_base[b - 1] * np.exp(-_GMR_K_PER_M * dh / t_base[b - 1])
        else:
            p_base[b] = p_base[b - 1] * (t_base[b - 1] / t_base[b]) ** (_GMR_K_PER_M / lapse)
    return t_base, p_base


_T_BASE_K, _P_BASE_PA = _layer_bases()

# US76 Table 8: M/M0 against geometric altitude, 80-86 km in 0.5 km steps.
_MRATIO_Z_M = np.arange(80000.0, 86000.0 + 1.0, 500.0)
_MRATIO = np.array([
    1.000000, 0.999996, 0.999989, 0.999971, 0.999941, 0.999909, 0.999870,
    0.999829, 0.999786, 0.999741, 0.999694, 0.999641, 0.999579,
])


@dataclass(frozen=True)
class AtmosphereState:
    """US76 state at one altitude (floats) or at an array of altitudes (arrays).

    altitude_m               geometric altitude z [m]
    geopotential_altitude_m  geopotential altitude H [m]
    temperature_K            kinetic temperature T [K]
    pressure_Pa              static pressure p [Pa]
    density_kgpm3            density rho [kg/m^3]
    speed_of_sound_mps       speed of sound a [m/s]
    """

    altitude_m: Any
    geopotential_altitude_m: Any
    temperature_K: Any
    pressure_Pa: Any
    density_kgpm3: Any
    speed_of_sound_mps: Any


# ---------------------------------------------------------------------------------
# internals
# ---------------------------------------------------------------------------------
def _check(altitude_m: Any) -> tuple[np.ndarray, bool]:
    """Validated altitude as a float array, and whether the input was a scalar."""
    try:
        z = np.asarray(altitude_m, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"altitude_m: not a number or array of numbers: {altitude_m!r}") from exc
    scalar = z.ndim == 0
    if np.isnan(z).any():
        raise ValueError("altitude_m: NaN is not an altitude")
    bad = (z < ALTITUDE_MIN_M) | (z > ALTITUDE_MAX_M)
    if bad.any():
        worst = float(z[bad].flat[0]) if not scalar else float(z)
        raise ValueError(
            f"altitude_m: {worst!r} m is outside the US76 model range "
            f"[{ALTITUDE_MIN_M}, {ALTITUDE_MAX_M}] m (geometric)"
        )
    return z, scalar


def _out(x: np.ndarray, scalar: bool) -> Any:
    return float(x) if scalar else x


def _geopotential(z: np.ndarray) -> np.ndarray:
    return R0_M * z / (R0_M + z)                                          # Eq. 18


def _tm_p(z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(H [m], molecular-scale temperature T_M [K], pressure p [Pa]) at valid z."""
    h = _geopotential(z)
    b = np.clip(np.searchsorted(_H_BASE_M, h, side="right") - 1, 0, _H_BASE_M.size - 1)
    dh = h - _H_BASE_M[b]
    lapse = _LAPSE_K_PER_M[b]
    t_base = _T_BASE_K[b]
    tm = t_base + lapse * dh                                              # Eq. 23
    iso = lapse == 0.0
    safe_lapse = np.where(iso, 1.0, lapse)
    p_grad = (t_base / tm) ** (_GMR_K_PER_M / safe_lapse)                 # Eq. 33a
    p_iso = np.exp(-_GMR_K_PER_M * dh / t_base)                           # Eq. 33b
    p = _P_BASE_PA[b] * np.where(iso, p_iso, p_grad)
    return h, tm, p


def _kinetic(z: np.ndarray, tm: np.ndarray) -> np.ndarray:
    """Kinetic temperature T = T_M * M/M0 [K] (M/M0 = 1 below 80 km)."""
    return tm * np.interp(z, _MRATIO_Z_M, _MRATIO, left=1.0, right=_MRATIO[-1])


def _density(tm: np.ndarray, p: np.ndarray) -> np.ndarray:
    return p * MOLAR_MASS_KG_PER_KMOL / (R_STAR_J_PER_KMOL_K * tm)      # Eq. 42


def _sound(tm: np.ndarray) -> np.ndarray:
    return np.sqrt(GAMMA * R_STAR_J_PER_KMOL_K * tm / MOLAR_MASS_KG_PER_KMOL)  # Eq. 50


# ---------------------------------------------------------------------------------
# public API
# ---------------------------------------------------------------------------------
def geopotential_altitude_m(altitude_m: Any) -> Any:
    """Geopotential altitude H = r0 z / (r0 + z) [m] of geometric altitude z [m]."""
    z, scalar = _check(altitude_m)
    return _out(_geopotential(z), scalar)


def temperature_K(altitude_m: Any) -> Any:
    """Kinetic temperature T [K] at geometric altitude ``altitude_m`` [m].

    Equal to the molecular-scale temperature T_M below 80 km; from 80 to 86 km it is
    T_M * M/M0 (US76 Table 8), up to 0.08 K below T_M.
    """
    z, scalar = _check(altitude_m)
    _, tm, _ = _tm_p(z)
    return _out(_kinetic(z, tm), scalar)


def pressure_Pa(altitude_m: Any) -> Any:
    """Static pressure p [Pa] at geometric altitude ``altitude_m`` [m].

    Starts from ``SEA_LEVEL_PRESSURE_PA`` (JSBSim's 101 325.545 Pa).
    """
    z, scalar = _check(altitude_m)
    _, _, p = _tm_p(z)
    return _out(p, scalar)


def density_kgpm3(altitude_m: Any) -> Any:
    """Air density rho = p M' / (R* T_M) [kg/m^3] at geometric altitude ``altitude_m`` [m]."""
    z, scalar = _check(altitude_m)
    _, tm, p = _tm_p(z)
    return _out(_density(tm, p), scalar)


_H_BASE_LIST, _LAPSE_LIST = _H_BASE_M.tolist(), _LAPSE_K_PER_M.tolist()
_T_BASE_LIST, _P_BASE_LIST = _T_BASE_K.tolist(), _P_BASE_PA.tolist()


def density_float_kgpm3(altitude_m: float) -> float:
    """`density_kgpm3` of one float altitude on Python floats, the same bits (its numpy on a
    0-d array costs ~30 us, its input check alone ~8 us): `_tm_p`'s and `_density`'s
    expressions in their order (IEEE ``+ - * /``; ``**`` C's pow either side, as numpy's
    on a scalar; the isothermal layers' exp numpy's own, on the scalar). Anything but a
    float in the valid range (NaN, a numpy array, out of range) goes to `density_kgpm3`,
    which raises as it does. The bits are those of a scalar altitude's: on an array numpy
    may take its SIMD pow (here ~4 % of altitudes in the gradient layers differ, <= 7e-16
    relative), as `density_kgpm3` itself does on a scalar and an array.
    tests/test_density_float.py checks it against `density_kgpm3` on scalars."""
    if not (isinstance(altitude_m, float) and ALTITUDE_MIN_M <= altitude_m <= ALTITUDE_MAX_M):
        return float(density_kgpm3(altitude_m))
    z = float(altitude_m)
    h = R0_M * z / (R0_M + z)                                             # Eq. 18
    b = min(max(bisect.bisect_right(_H_BASE_LIST, h) - 1, 0), len(_H_BASE_LIST) - 1)
    dh = h - _H_BASE_LIST[b]
    lapse, t_base = _LAPSE_LIST[b], _T_BASE_LIST[b]
    tm = t_base + lapse * dh                                              # Eq. 23
    if lapse == 0.0:
        ratio = float(np.exp(-_GMR_K_PER_M * dh / t_base))               # Eq. 33b
    else:
        ratio = (t_base / tm) ** (_GMR_K_PER_M / lapse)                   # Eq. 33a
    p = _P_BASE_LIST[b] * ratio
    return p * MOLAR_MASS_KG_PER_KMOL / (R_STAR_J_PER_KMOL_K * tm)       # Eq. 42


def speed_of_sound_mps(altitude_m: Any) -> Any:
    """Speed of sound a = sqrt(gamma R* T_M / M') [m/s] at geometric altitude
    ``altitude_m`` [m] (gamma = 1.40)."""
    z, scalar = _check(altitude_m)
    _, tm, _ = _tm_p(z)
    return _out(_sound(tm), scalar)


def state(altitude_m: Any) -> AtmosphereState:
    """Everything above at geometric altitude ``altitude_m`` [m], computed once.

    Returns an ``AtmosphereState`` whose fields are floats for a scalar altitude and
    arrays of the input's shape for an array of altitudes.
    """
    z, scalar = _check(altitude_m)
    h, tm, p = _tm_p(z)
    return AtmosphereState(
        altitude_m=_out(z.copy(), scalar),
        geopotential_altitude_m=_out(h, scalar),
        temperature_K=_out(_kinetic(z, tm), scalar),
        pressure_Pa=_out(p, scalar),
        density_kgpm3=_out(_density(tm, p), scalar),
        speed_of_sound_mps=_out(_sound(tm), scalar),
    )
