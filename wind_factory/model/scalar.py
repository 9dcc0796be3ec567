"""The elementary functions for the physics' pure functions: ``math``'s on Python floats
(one trim at a time: numpy's ufuncs on a scalar cost ~1 us each, ``math``'s ~50 ns), numpy's
on arrays. Same IEEE operations; the transcendental functions of the two libraries may
differ in the last bit.

`TWIN`: Python floats with the values numpy's ufuncs give on arrays, bit for bit, for a
one-row twin of a batched computation (`wind_factory.trim.one_spec`): ``+ - * /`` are IEEE
in both; ``math.sqrt`` is correctly rounded as ``np.sqrt`` is; ``math.cos`` and ``math.sin``
are the C library's, which numpy's float64 loops equal (measured on numpy 2.4.6 over 200,000
values, scalar, contiguous and strided: 0 differences; tests/test_trim_one_spec.py checks
the twin's results against the batch's); ``atan2`` is numpy's own on the scalar (``math.atan2``
differs in the last bit on ~3 % of values). No ``**`` on a twin's floats: Python's ``x ** 2``
is C's pow, numpy's on an array is ``x * x`` (they differ on ~0.06 % of values)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np


def _atan2_numpy(y: float, x: float) -> float:
    """numpy's arctan2 on two Python floats (the value its loop gives on arrays)."""
    return float(np.arctan2(y, x))


SCALAR = SimpleNamespace(cos=math.cos, sin=math.sin, sqrt=math.sqrt, atan2=math.atan2,
                         where=lambda c, a, b: a if c else b)
ARRAY = SimpleNamespace(cos=np.cos, sin=np.sin, sqrt=np.sqrt, atan2=np.arctan2, where=np.where)
TWIN = SimpleNamespace(cos=math.cos, sin=math.sin, sqrt=math.sqrt, atan2=_atan2_numpy,
                       where=SCALAR.where)


def ops(*values) -> SimpleNamespace:
    """`SCALAR` when every value is a Python number (float, int, numpy float64), else `ARRAY`."""
    for v in values:
        if not isinstance(v, (float, int)):
            return ARRAY
    return SCALAR
