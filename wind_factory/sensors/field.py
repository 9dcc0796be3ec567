"""The field terms of a noise profile (`profile.FIELD_KINDS`): a per-flight uniform scale,
a first-order Gauss-Markov error and a sensor's sample rate and latency (hold between
fixes). Applied by `noise.apply_noise` after a column's white / offset / scale terms, in
the order uniform_scale -> gauss_markov -> sampling, each with draws that depend only on
(seed, column or receiver, flight key, sample index), as the other terms' do. A profile
without field terms never reaches this module, so its noise is unchanged.
"""

from __future__ import annotations

import math

import numpy as np

from . import draws
from .profile import NoiseTerm

#: streams of the field draws (the classic terms use 1 and 2)
UNIFORM_STREAM, GM_STREAM, LATENCY_STREAM = 3, 4, 5


def _flights(flight: np.ndarray, occ: np.ndarray):
    """Row indices of each flight, in sample order."""
    order = np.lexsort((occ, flight))
    f = flight[order]
    cuts = np.flatnonzero(np.r_[True, f[1:] != f[:-1], True])
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        yield order[a:b]


def uniform_scale(x, term: NoiseTerm, seed: int, channel: int, flight: np.ndarray) -> np.ndarray:
    lo, hi = term.param("low"), term.param("high")
    return x * (lo + (hi - lo) * draws.uniform(seed, UNIFORM_STREAM, channel, flight))


def gauss_markov(x, term: NoiseTerm, scale: float, seed: int, channel: int, flight: np.ndarray,
                 occ: np.ndarray, time_s: np.ndarray | None) -> np.ndarray:
    from scipy.signal import lfilter

    sigma, tau = scale * term.param("sigma"), term.param("tau_s")
    n = draws.standard_normal(seed, GM_STREAM, channel, flight, occ)
    out = x.copy()
    for idx in _flights(flight, occ):
        if idx.size > 1 and time_s is not None:
            dt = float(np.median(np.diff(time_s[idx])))
            a = math.exp(-dt / tau) if dt > 0 else 0.0
        else:
            a = 0.0
        e = sigma * math.sqrt(1.0 - a * a) * n[idx]
        e[0] = sigma * n[idx[0]]
        out[idx] = x[idx] + lfilter([1.0], [1.0, -a], e)
    return out


def receiver_key(term: NoiseTerm) -> int:
    """Columns with the same sampling table share one latency draw per flight."""
    return draws.label_key("sampling:" + ",".join(f"{k}={v!r}" for k, v in term.params))


def sampled(x, term: NoiseTerm, seed: int, flight: np.ndarray, occ: np.ndarray,
            time_s: np.ndarray | None) -> np.ndarray:
    if time_s is None:
        return x
    rate = term.param("rate_hz")
    lo, hi = term.param("latency_low_s"), term.param("latency_high_s")
    lat = lo + (hi - lo) * draws.uniform(seed, LATENCY_STREAM, receiver_key(term), flight)
    out = x.copy()
    for idx in _flights(flight, occ):
        t = time_s[idx]
        t_fix = np.floor((t - lat[idx[0]]) * rate + 1e-9) / rate
        out[idx] = np.interp(np.maximum(t_fix, t[0]), t, x[idx])
    return out


def apply_field_terms(x, terms: tuple[NoiseTerm, ...], *, scale: float, seed: int, channel: int,
                      flight: np.ndarray, occ: np.ndarray, time_s: np.ndarray | None) -> np.ndarray:
    """``x`` with the column's field terms applied (uniform_scale, gauss_markov, sampling)."""
    by_kind = {t.kind: t for t in terms}
    if "uniform_scale" in by_kind and scale:
        x = uniform_scale(x, by_kind["uniform_scale"], seed, channel, flight)
    if "gauss_markov" in by_kind and scale:
        x = gauss_markov(x, by_kind["gauss_markov"], scale, seed, channel, flight, occ, time_s)
    if "sampling" in by_kind:
        x = sampled(x, by_kind["sampling"], seed, flight, occ, time_s)
    return x
