"""One distribution spec for everything drawn once per sample or per flight: the airframe
randomisation's parameters (`spec`) and the sensor profiles' per-flight biases
(`wind_factory.sensors`, the servo trim offsets, airspeed scale factor, heading bias).

A `Distribution` is ``dist`` (``uniform``; or ``normal``, truncated at 3 standard deviations)
over a pair, applied in one of three ways to the nominal value x0:

    scale  = [a, b]    x = x0 * d       value = [a, b]   x = d
    offset = [a, b]    x = x0 + d

with d ~ U[a, b] for ``uniform``, d ~ N(a, b^2) truncated to [a - 3b, a + 3b] for ``normal``.
A draw is a deterministic function of one uniform u in (0, 1) (`Distribution.draw`), the
inverse CDF, so the caller decides where u comes from (a per-sample Philox generator in the
factory, a counter-based hash per flight in the sensors) and the same u gives the same value
whatever else is drawn.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError

DISTRIBUTIONS = ("uniform", "normal")
MODES = ("scale", "offset", "value")
#: the normal's truncation [standard deviations]
TRUNCATE_SD = 3.0


@functools.lru_cache(maxsize=1)
def _truncation() -> tuple[float, float]:
    """(P(Z < -TRUNCATE_SD), P(Z < TRUNCATE_SD)) of a standard normal: scipy.special imported
    when a normal is first drawn (a third of a trim build's start-up otherwise)."""
    from scipy.special import ndtr
    return float(ndtr(-TRUNCATE_SD)), float(ndtr(TRUNCATE_SD))


class DistributionError(InputError):
    """A distribution spec that cannot be used (one line)."""


@dataclass(frozen=True)
class Distribution:
    dist: str                    # one of DISTRIBUTIONS
    mode: str                    # one of MODES
    pair: tuple[float, float]    # uniform: [lo, hi]; normal: [mean, standard deviation]

    def __post_init__(self) -> None:
        if self.dist not in DISTRIBUTIONS:
            raise DistributionError(f"dist must be one of {', '.join(DISTRIBUTIONS)}, got {self.dist!r}")
        if self.mode not in MODES:
            raise DistributionError(f"expected one of {', '.join(MODES)}, got {self.mode!r}")
        a, b = self.pair
        if not (math.isfinite(a) and math.isfinite(b)):
            raise DistributionError(f"{self.mode} = [{a}, {b}]: must be finite")
        if self.dist == "uniform" and a > b:
            raise DistributionError(f"{self.mode} = [{a}, {b}]: uniform needs lo <= hi")
        if self.dist == "normal" and b < 0:
            raise DistributionError(f"{self.mode} = [{a}, {b}]: normal needs a standard deviation >= 0")

    @classmethod
    def from_table(cls, table: Any, where: str) -> "Distribution":
        """From a TOML table ``{dist = "...", scale|offset|value = [a, b]}``."""
        if not isinstance(table, dict):
            raise DistributionError(f"{where}: must be a table {{ dist = ..., scale|offset|value = [a, b] }}")
        unknown = sorted(set(table) - {"dist", *MODES})
        if unknown:
            raise DistributionError(f"{where}: unknown key(s) {', '.join(unknown)}")
        dist = table.get("dist", None)
        if dist is None:
            raise DistributionError(f"{where}: missing 'dist' ({' or '.join(DISTRIBUTIONS)})")
        modes = [m for m in MODES if m in table]
        if len(modes) != 1:
            raise DistributionError(f"{where}: needs exactly one of {', '.join(MODES)}")
        pair = table[modes[0]]
        if (not isinstance(pair, list) or len(pair) != 2
                or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in pair)):
            raise DistributionError(f"{where}: {modes[0]} must be a pair of numbers [a, b], got {pair!r}")
        try:
            return cls(dist=dist, mode=modes[0], pair=(float(pair[0]), float(pair[1])))
        except DistributionError as e:
            raise DistributionError(f"{where}: {e}") from None

    def to_dict(self) -> dict[str, Any]:
        return {"dist": self.dist, self.mode: list(self.pair)}

    def _d(self, u):
        a, b = self.pair
        u = np.asarray(u, dtype=float)
        if self.dist == "uniform":
            return a + (b - a) * u
        from scipy.special import ndtri
        p_lo, p_hi = _truncation()
        return a + b * ndtri(p_lo + (p_hi - p_lo) * u)

    def draw(self, nominal, u):
        """The value for uniform(s) u in (0, 1) (floats or arrays)."""
        d = self._d(u)
        if self.mode == "scale":
            return nominal * d
        if self.mode == "offset":
            return nominal + d
        return d + 0.0 * np.asarray(nominal, dtype=float)

    def support(self, nominal: float) -> tuple[float, float]:
        """The smallest and largest value a draw can take."""
        lo, hi = self.draw(nominal, 0.0), self.draw(nominal, 1.0)
        return (float(min(lo, hi)), float(max(lo, hi)))

    @property
    def mean_sd_of_d(self) -> tuple[float, float]:
        """Mean and standard deviation of d (the truncated normal's sd is 0.9866 b)."""
        a, b = self.pair
        if self.dist == "uniform":
            return (a + b) / 2, (b - a) / math.sqrt(12.0)
        t = TRUNCATE_SD
        p_lo, p_hi = _truncation()
        z = p_hi - p_lo
        phi = math.exp(-t * t / 2) / math.sqrt(2 * math.pi)
        return a, b * math.sqrt(1.0 - 2 * t * phi / z)
