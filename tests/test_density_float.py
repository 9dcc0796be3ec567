"""`atmosphere.density_float_kgpm3`, the float twin of `density_kgpm3` that the engine
root-finder's guess uses (`jsbsim_engines.polar_density`), against `density_kgpm3` of the
same scalar altitude bit for bit.

Reasoning: the twin claims the very bits of the scalar path (the same IEEE expressions in
the same order, C's pow either side), so the tolerance is zero: 10,000 altitudes over the
whole US76 range, 2,000 over the trims' 0-3 km, every layer base and both ends. Out of
range and NaN must raise as `density_kgpm3` does. The check can fail: a twin that
differs in one rounding (the density's division regrouped) is caught on the same
altitudes."""

import numpy as np
import pytest

from wind_factory.model import atmosphere as atm


def _altitudes() -> list[float]:
    rng = np.random.default_rng(0)
    bases = atm._H_BASE_M * atm.R0_M / (atm.R0_M - atm._H_BASE_M)   # geometric layer bases
    z = np.concatenate([rng.uniform(atm.ALTITUDE_MIN_M, atm.ALTITUDE_MAX_M, 10_000),
                        rng.uniform(0.0, 3000.0, 2000), bases, [atm.ALTITUDE_MIN_M, atm.ALTITUDE_MAX_M, 0.0]])
    return z.tolist()


def test_twin_is_the_scalar_path_bit_for_bit():
    z = _altitudes()
    want = np.array([atm.density_kgpm3(v) for v in z])
    got = np.array([atm.density_float_kgpm3(v) for v in z])
    assert got.tobytes() == want.tobytes(), int(np.sum(got != want))
    assert all(type(v) is float for v in got.tolist())


def test_regrouped_twin_is_caught():
    """The same check on a twin whose Eq. 42 is regrouped (p M / R* / T, below 80 km where
    T = T_M: one rounding apart) finds altitudes that differ."""
    z = [v for v in _altitudes() if v < 80_000.0][:3000]
    want = np.array([atm.density_kgpm3(v) for v in z])
    regrouped = np.array([atm.pressure_Pa(v) * atm.MOLAR_MASS_KG_PER_KMOL / atm.R_STAR_J_PER_KMOL_K
                          / atm.temperature_K(v) for v in z])
    assert regrouped.tobytes() != want.tobytes()


@pytest.mark.parametrize("bad", [float("nan"), -5000.5, 86000.5])
def test_bad_altitudes_raise_as_density_kgpm3(bad):
    with pytest.raises(ValueError, match="altitude_m") as a:
        atm.density_float_kgpm3(bad)
    with pytest.raises(ValueError, match="altitude_m") as b:
        atm.density_kgpm3(bad)
    assert str(a.value) == str(b.value)
