"""JSBSim's units and constants (FGJSBBase.h, FGXMLElement.cpp), nowhere else.

Imports nothing from ``jsbsim``: the airframe reader (`wind_factory.model.airframe`) converts an
aircraft file's numbers with these without loading JSBSim.
"""

from __future__ import annotations

import math

FT_TO_M = 0.3048                       # FGJSBBase::fttom
LB_TO_KG = 0.45359237                  # convert["LBS"]["KG"]
SLUG_TO_LB = 32.174049                 # FGJSBBase::slugtolb
SLUG_TO_KG = LB_TO_KG * SLUG_TO_LB     # 14.5939029
LBF_TO_N = SLUG_TO_KG * FT_TO_M        # 1 lbf = 1 slug ft/s^2 = 4.4482216 N
LBFFT_TO_NM = LBF_TO_N * FT_TO_M
SLUGFT2_TO_KGM2 = SLUG_TO_KG * FT_TO_M ** 2
SLUGFT3_TO_KGM3 = SLUG_TO_KG / FT_TO_M ** 3   # 515.378818, as the notes measured
PSF_TO_PA = LBF_TO_N / FT_TO_M ** 2           # 47.880259
RANKINE_TO_K = 1.0 / 1.8
#: the standard gravity JSBSim divides by in its load factors (accelerations/N*) [ft/s^2]
G0_FPS2 = 32.174049
KNOT_TO_MPS = 1852.0 / 3600.0

# How JSBSim's XML loader converts the units an aircraft file may use (FGXMLElement.cpp
# convert table) to its internal unit, and that internal unit to SI. An airframe value is
# what JSBSim flies: xml value -> JSBSim's internal unit (its table) -> SI (the constants
# above). For KG*M2 this differs from the XML figure by 9e-5 relative (JSBSim converts
# with 1.35594, not 1.3558179).
_XML_UNITS: dict[str, tuple[float, float]] = {
    # unit: (factor to JSBSim internal unit, internal unit -> SI)
    "M": (3.2808399, FT_TO_M),
    "FT": (1.0, FT_TO_M),
    "IN": (1.0 / 12.0, FT_TO_M),
    "M2": (3.2808399 ** 2, FT_TO_M ** 2),
    "FT2": (1.0, FT_TO_M ** 2),
    "KG": (1.0 / LB_TO_KG, LB_TO_KG),          # mass via pounds (weight)
    "LBS": (1.0, LB_TO_KG),
    "SLUG": (14.59390 / LB_TO_KG, LB_TO_KG),
    "KG*M2": (1.0 / 1.35594, SLUGFT2_TO_KGM2),
    "SLUG*FT2": (1.0, SLUGFT2_TO_KGM2),
    "RAD": (1.0, 1.0),
    "DEG": (math.pi / 180.0, 1.0),
    "RAD/SEC": (1.0, 1.0),
    "FT3/SEC2": (1.0, FT_TO_M ** 3),
    "N": (0.22482, LBF_TO_N),
    "LBF": (1.0, LBF_TO_N),
}
_DEFAULT_UNIT = {"length": "FT", "area": "FT2", "mass": "LBS", "inertia": "SLUG*FT2"}


def xml_value_si(value: float, unit: str | None, kind: str) -> float:
    """SI value JSBSim flies for an aircraft-file number ``value`` given in ``unit``
    (None: JSBSim's default unit for ``kind`` in {'length','area','mass','inertia'})."""
    unit = (unit or _DEFAULT_UNIT.get(kind, "")).upper()
    if unit not in _XML_UNITS:
        raise ValueError(f"unit {unit!r} of a {kind} value is not supported")
    to_internal, to_si = _XML_UNITS[unit]
    return float(value) * to_internal * to_si
