"""`wind_factory.model.earth` (JSBSim's rotating WGS84 Earth with J2 gravitation, as the
accelerations it adds to a trim) against an independent reference: the WGS84 normal gravity
(Somigliana's closed formula on the ellipsoid with the second-order height correction,
NIMA TR8350.2, Eqs. 4-1 and 4-3). Gravity from GM and J2 alone plus the centrifugal term is
the normal field truncated after J2: the neglected higher zonal terms of the normal field
(the ellipsoid an equipotential) differ from it by up to ~1.2e-4 m/s^2 at the poles (measured
here: 1.18e-4 at +-90 deg, at most 5.5e-5 within +-60 deg, heights 0..5 km), hence the
1.5e-4 m/s^2 tolerance; gravitation alone (GM/r^2, no J2 and no rotation) is off by more than 1e-2 m/s^2
at the equator, which the second test shows the tolerance catches."""

import numpy as np

from wind_factory.model import earth

# WGS84 (NIMA TR8350.2): normal gravity at the equator, Somigliana's k, e^2, flattening, m
GAMMA_E = 9.7803253359
K_SOMIGLIANA = 0.00193185265241
E2 = 0.00669437999013
F = 1.0 / 298.257223563
M = 0.00344978650684
A = 6378137.0


def normal_gravity(lat_deg, h_m):
    s2 = np.sin(np.radians(lat_deg)) ** 2
    g0 = GAMMA_E * (1.0 + K_SOMIGLIANA * s2) / np.sqrt(1.0 - E2 * s2)
    return g0 * (1.0 - 2.0 / A * (1.0 + F + M - 2.0 * F * s2) * h_m + 3.0 * h_m ** 2 / A ** 2)


LAT, H = np.meshgrid(np.linspace(-90.0, 90.0, 37), np.array([0.0, 500.0, 2000.0, 5000.0]))


def test_gravity_matches_wgs84_normal_gravity():
    g = np.array(earth.gravity_ned_mps2(LAT, 10.0, H))
    err = np.abs(np.sqrt((g ** 2).sum(axis=0)) - normal_gravity(LAT, H))
    assert err.max() < 1.5e-4, err.max()
    # and it points (nearly) down the ellipsoid normal: the J2 field's deflection is < 1e-5 rad
    assert np.all(np.abs(g[0]) / g[2] < 1e-5) and np.all(np.abs(g[1]) < 1e-9)


def test_the_tolerance_catches_gravitation_without_j2_and_rotation():
    r = A + H
    spherical = earth.GM_M3PS2 / r ** 2
    assert np.abs(spherical - normal_gravity(LAT, H)).max() > 1e-2
