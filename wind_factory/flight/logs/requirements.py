"""Which log columns each estimation method needs, and which methods a log can feed.

A column counts as present when the log has it and it holds at least one finite value (a
reader that could not map a signal fills it with NaN: that is absence, not data). Methods
whose columns are all present run; the others are listed with the columns each lacked.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Mapping

import numpy as np
import polars as pl

#: the wind triangle (alpha = beta = 0): airspeed, GNSS velocity, attitude
TRIANGLE_NEEDS: tuple[str, ...] = ("airspeed_mps", "v_n_mps", "v_e_mps", "v_d_mps",
                                   "phi_rad", "theta_rad", "psi_rad")
#: the wind EKFs: the same, with time (their fusions are timed)
EKF_NEEDS: tuple[str, ...] = ("time_s",) + TRIANGLE_NEEDS
#: the orbit fit: GNSS velocity and time only (no pitot, no heading); its airspeed scale
#: also needs the airspeed (NaN without it)
ORBIT_FIT_NEEDS: tuple[str, ...] = ("time_s", "v_n_mps", "v_e_mps")
#: the steady-segment detector: time and the ground track at least; bank, airspeed, climb
#: rate and throttle trends each only when the log has them
DETECTOR_NEEDS: tuple[str, ...] = ("time_s", "v_n_mps", "v_e_mps")
DETECTOR_OPTIONAL: tuple[str, ...] = ("phi_rad", "airspeed_mps", "v_d_mps", "throttle")


@dataclass(frozen=True)
class Unavailable:
    """A method the log cannot feed, and the columns it lacked."""
    method: str
    missing: tuple[str, ...]

    def to_dict(self) -> dict:
        return {"method": self.method, "missing": list(self.missing)}


def present_columns(df: pl.DataFrame) -> set[str]:
    """Columns of ``df`` with at least one finite (float) or non-null (other) value."""
    out = set()
    for c, dtype in df.schema.items():
        s = df.get_column(c)
        if dtype.is_float():
            if df.height and np.isfinite(s.to_numpy()).any():
                out.add(c)
        elif s.null_count() < df.height:
            out.add(c)
    return out


def split(needs: Mapping[str, Iterable[str]], present: set[str]) -> tuple[list[str], list[Unavailable]]:
    """(methods the log can feed, in order; the others with what each lacked)."""
    ok, missing = [], []
    for method, cols in needs.items():
        lack = tuple(c for c in cols if c not in present)
        if lack:
            missing.append(Unavailable(method, lack))
        else:
            ok.append(method)
    return ok, missing
