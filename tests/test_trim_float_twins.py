"""The engine root-finder's float twins of numpy on one spec, against numpy bit for bit:
`envelope.interp_columns` (np.interp of each column at one value, the level polar's guess)
and `jsbsim_engines.spec_arrays_and_bounds` (``SpecArrays.from_specs([spec])`` and
`equations.bounds`).

Reasoning: each twin claims numpy's very bits (the same IEEE expressions in the same
order), so the tolerance is zero, on random polars (1-40 nodes, values at three scales and
an infinite one, x inside, outside, at the nodes, NaN) and on random specs of both lateral
modes. The check can fail: an interpolation from the upper node (``fp[j+1] - slope *
(xp[j+1] - x)``, algebraically the same) is caught on the same values."""

import dataclasses

import numpy as np

from wind_factory.model.airframe import ControlLimits
from wind_factory.trim import equations as eq
from wind_factory.trim import jsbsim_engines as je
from wind_factory.trim.envelope import interp_columns
from wind_factory.trim.spec import TrimSpec


def _cases(n: int = 600):
    rng = np.random.default_rng(1)
    for t in range(n):
        m = int(rng.integers(1, 40))
        xp = np.sort(rng.uniform(10.0, 80.0, m))
        fp = rng.normal(0.0, 1.0, (6, m)) * rng.choice([1e-3, 1.0, 1e3])
        if t % 50 == 0:
            fp[:, m // 2] = np.inf
        xs = np.concatenate([rng.uniform(xp[0] - 5, xp[-1] + 5, 10), xp, [np.nan, xp[0], xp[-1]]])
        yield xp, fp, xs


def test_interp_columns_is_np_interp_bit_for_bit():
    for xp, fp, xs in _cases():
        for x in xs:
            want = np.array([np.interp(x, xp, c) for c in fp])
            assert np.array(interp_columns(float(x), xp.tolist(), fp.tolist())).tobytes() == want.tobytes(), x


def test_upper_node_interpolation_is_caught():
    def upper(x, xp, cols):
        j = int(np.searchsorted(xp, x, side="right")) - 1
        if not 0 <= j < len(xp) - 1:
            return interp_columns(x, xp, cols)
        return [c[j + 1] - (c[j + 1] - c[j]) / (xp[j + 1] - xp[j]) * (xp[j + 1] - x) for c in cols]

    differ = 0
    for xp, fp, xs in _cases(100):
        for x in xs[:10]:
            want = np.array([np.interp(x, xp, c) for c in fp])
            differ += np.array(upper(float(x), xp.tolist(), fp.tolist())).tobytes() != want.tobytes()
    assert differ > 0


def test_spec_arrays_and_bounds_are_numpys():
    rng = np.random.default_rng(2)
    lim = ControlLimits(0.35, 0.26, 0.27)
    for _ in range(500):
        spec = TrimSpec(airspeed_mps=float(rng.uniform(25, 60)), altitude_m=float(rng.uniform(100, 2000)),
                        gamma_rad=float(rng.uniform(-0.1, 0.1)), track_rad=float(rng.uniform(-3.1, 3.1)),
                        wind_ned_mps=tuple(rng.uniform(-8, 8, 3).tolist()),
                        lateral=str(rng.choice(["sideslip", "crab"])))
        sa, lo, hi = je.spec_arrays_and_bounds(spec, lim)
        sb = eq.SpecArrays.from_specs([spec])
        lb, hb = eq.bounds(lim, sb)
        for f in dataclasses.fields(sa):
            x, y = getattr(sa, f.name), getattr(sb, f.name)
            assert (x is None and y is None) or (x.dtype == y.dtype and x.tobytes() == y.tobytes()), f.name
        assert lo.shape == lb.shape and lo.tobytes() == lb.tobytes() and hi.tobytes() == hb.tobytes()
