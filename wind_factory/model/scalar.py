"""The elementary functions for the physics' pure functions: ``math``'s on Python floats
(one trim at a time: numpy's ufuncs on a scalar cost ~1 us each, ``math``'s ~50 ns), numpy's
on arrays. Same IEEE operations; the transcendental functions of the two libraries may
differ in the last bit."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

SCALAR = SimpleNamespace(cos=math.cos, sin=math.sin, sqrt=math.sqrt, atan2=math.atan2,
                         where=lambda c, a, b: a if c else b)
ARRAY = SimpleNamespace(cos=np.cos, sin=np.sin, sqrt=np.sqrt, atan2=np.arctan2, where=np.where)


def ops(*values) -> SimpleNamespace:
    """`SCALAR` when every value is a Python number (float, int, numpy float64), else `ARRAY`."""
    for v in values:
        if not isinstance(v, (float, int)):
            return ARRAY
    return SCALAR
