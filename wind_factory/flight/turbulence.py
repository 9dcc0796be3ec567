"""Turbulence levels and the MIL-F-8785C Dryden model they follow.

The simulation uses JSBSim's own Dryden turbulence (``--turbulence-model milspec``, the
default: MIL-HDBK-1797 first-order recursions as in Yeager 1998, or ``tustin``); this module
says what each level asks JSBSim for, and gives the specification's own formulas, the
independent reference the tests compare JSBSim's output with.

Levels (MIL-F-8785C, sec. 3.7.2.1 and 3.7.2.3, Figs. 7 and 11):

=========  ======================  =====================================================
level      W20 (wind at 20 ft)     probability of exceedance (medium/high altitude curve)
=========  ======================  =====================================================
none       0                       - (JSBSim severity 0: off)
light      15 kt  (7.7 m/s)        1e-2 (JSBSim severity index 3)
moderate   30 kt (15.4 m/s)        1e-3 (index 4)
severe     45 kt (23.2 m/s)        1e-5 (index 6)
=========  ======================  =====================================================

Below 1000 ft the intensity is set by W20 alone: sigma_w = 0.1 W20 and
sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4 (h in ft); scale lengths
L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2. Above 2000 ft sigma comes from the
exceedance curve (1750 ft scale lengths); JSBSim interpolates linearly in between. At the
default mission's 150-240 m (490-790 ft) the low-altitude model applies: light turbulence
is sigma_w = 0.77 m/s, sigma_u ~ 0.95-1.0 m/s.

Departures, JSBSim's, documented rather than changed: the altitude JSBSim uses is above
sea level, not above ground (the terrain of these flights is at sea level, so they agree);
the turbulence axes follow the *steady* wind direction (psiw; see `wind_factory.jsbsim.flight`), where
MIL-F-8785C aligns u with the flight path; the Milspec recursions are first order for all
three components, with the correlation lengths of MIL-HDBK-1797 (2 L_v = L_u, 2 L_w = h),
which give the same integral scales as 8785C's second-order v and w spectra.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..jsbsim.flight import TurbulenceSetting
from ..jsbsim.units import KNOT_TO_MPS

FT_TO_M = 0.3048
LEVELS = ("none", "light", "moderate", "severe")
MODELS = ("milspec", "tustin")
#: level -> (W20 [knots], JSBSim probability-of-exceedance index)
MIL_F_8785C: dict[str, tuple[float, int]] = {"none": (0.0, 0), "light": (15.0, 3),
                                            "moderate": (30.0, 4), "severe": (45.0, 6)}


def setting(level: str, model: str = "milspec") -> TurbulenceSetting:
    """What JSBSim is told for a level (see the table above)."""
    if level not in MIL_F_8785C:
        raise ValueError(f"turbulence level must be one of {', '.join(LEVELS)}, got {level!r}")
    if model not in MODELS:
        raise ValueError(f"turbulence model must be one of {', '.join(MODELS)}, got {model!r}")
    if level == "none":
        return TurbulenceSetting("none", 0.0, 0)
    w20_kt, index = MIL_F_8785C[level]
    return TurbulenceSetting(model, w20_kt * KNOT_TO_MPS, index)


@dataclass(frozen=True)
class DrydenLowAltitude:
    """MIL-F-8785C low-altitude (h < 1000 ft) intensities [m/s] and scale lengths [m]."""
    sigma_u: float
    sigma_v: float
    sigma_w: float
    L_u: float
    L_v: float
    L_w: float

    def integral_time_s(self, airspeed_mps: float) -> tuple[float, float, float]:
        """Integral time scales (u, v, w) at ``airspeed_mps`` (Taylor's frozen turbulence):
        L_u / V for the longitudinal spectrum; L / (2 V) for the transverse ones, whose
        autocorrelation (1 - x / 2L) exp(-x / L) integrates to L / 2."""
        V = airspeed_mps
        return self.L_u / V, self.L_v / (2 * V), self.L_w / (2 * V)


def dryden_low_altitude(altitude_m: float, w20_mps: float) -> DrydenLowAltitude:
    """MIL-F-8785C sec. 3.7.2.3 (Figs. 10, 11), valid for 10 ft <= h <= 1000 ft."""
    h = altitude_m / FT_TO_M
    if not 10.0 <= h <= 1000.0:
        raise ValueError(f"low-altitude model: altitude {altitude_m:g} m is outside 10-1000 ft")
    k = 0.177 + 0.000823 * h
    sigma_w = 0.1 * w20_mps
    sigma_u = sigma_w / k ** 0.4
    L_u = h / k ** 1.2 * FT_TO_M
    return DrydenLowAltitude(sigma_u=sigma_u, sigma_v=sigma_u, sigma_w=sigma_w, L_u=L_u, L_v=L_u,
                             L_w=h * FT_TO_M)


def segment_mean_std_mps(sigma: float, integral_time_s: float, duration_s: float) -> float:
    """Standard deviation of the mean of a turbulence component over ``duration_s`` (an
    exponentially correlated process with that integral time): the expected RMS, against
    the steady wind, of the *mean-wind oracle*, the estimator that knows the piece's mean
    total wind exactly. It is the error of that one estimator, not a lower bound: one that
    passes only part of the turbulence into its estimate, or leans on the prior of the
    steady winds, or carries a flight's history, can go below it."""
    x = duration_s / integral_time_s
    if x < 1e-3:   # series of the expression below (it cancels catastrophically there)
        ratio = 1.0 - x / 3.0 + x * x / 12.0
    else:
        ratio = 2.0 / x * (1.0 + math.expm1(-x) / x)
    return sigma * math.sqrt(ratio)
