"""Envelope discovery on JSBSim: where an airframe without an in-house model trims.

- `level_polar`: level trims (no wind, heading north) over airspeed at `POLAR_ALTITUDE_M`,
  by continuation from a speed where a crude guess converges; the airframe's level-flight
  band and the initial guesses (`polar_guess`) of its trims;
- `limit_search`: continuation over a spec parameter up to the first value that fails;
- `default_envelope`: a sampling envelope from quick trim sweeps.

Everything here drives a `JSBSimSolver`'s root-finder (``solver.solve_from``) and reads
nothing of JSBSim itself.
"""

from __future__ import annotations

import bisect
import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable, Iterable

import numpy as np

from ..model.atmosphere import G0_MPS2
from ..model.frames import wrap_angle
from . import equations as eq
from .spec import TrimSpec

if TYPE_CHECKING:
    from .jsbsim_trim import JSBSimSolver

POLAR_ALTITUDE_M = 1000.0
POLAR_STEP = 0.05       # continuation step of the level polar, x the reference airspeed


@dataclass(frozen=True)
class LevelPolar:
    """Level trims of an airframe at one altitude: airspeed [m/s] and the unknowns
    (theta, phi, elevator, aileron, rudder [rad-scaled commands], throttle), sorted by
    airspeed; v_ref: the airspeed of CL = 0.5."""
    altitude_m: float
    rho: float
    v_ref: float
    airspeed_mps: np.ndarray
    z: np.ndarray
    build_s: float = 0.0

    @property
    def band_mps(self) -> tuple[float, float] | None:
        if self.airspeed_mps.size < 2:
            return None
        return float(self.airspeed_mps[0]), float(self.airspeed_mps[-1])


def crude_guess(V: float, v_ref: float) -> np.ndarray:
    """alpha ~ 3 deg at CL = 0.5 (v_ref), growing like CL ~ 1/V^2; the rest level."""
    return np.array([0.05 * min((v_ref / V) ** 2, 4.0), 0.0, 0.0, 0.0, 0.0, 0.5])


def level_spec(V: float, h: float | None = None, gamma: float = 0.0) -> TrimSpec:
    return TrimSpec(airspeed_mps=float(V), altitude_m=POLAR_ALTITUDE_M if h is None else float(h),
                    gamma_rad=float(gamma))


def level_polar(solver: "JSBSimSolver") -> LevelPolar:
    """Level trims (no wind, heading north) over airspeed at POLAR_ALTITUDE_M, found by
    continuation from a speed where a crude guess converges (CL ~ 0.5 from the
    airframe's mass and wing area), from the airframe alone."""
    t0 = time.perf_counter()
    rho, mass, S = solver.air_and_airframe(level_spec(30.0))
    v_ref = math.sqrt(2.0 * mass * G0_MPS2 / (rho * S * 0.5))
    seed = None
    for f in (1.0, 0.85, 1.2, 0.7, 1.45, 0.55, 1.8):
        V = v_ref * f
        r = solver.solve_from(level_spec(V), crude_guess(V, v_ref))
        if r.converged:
            seed = (V, solver.unknowns(r))
            break
    rows: dict[float, np.ndarray] = {}
    if seed is not None:
        rows[seed[0]] = seed[1]
        step = POLAR_STEP * v_ref
        for direction in (1.0, -1.0):
            V, z, misses = seed[0], seed[1], 0
            while misses < 2:
                V += direction * step
                if not (0.25 * v_ref <= V <= 4.0 * v_ref):
                    break
                r = solver.solve_from(level_spec(V), z)
                if r.converged:
                    rows[V] = z = solver.unknowns(r)
                    misses = 0
                else:
                    misses += 1
    Vs = np.array(sorted(rows))
    Z = np.array([rows[v] for v in Vs]).reshape(-1, 6)
    return LevelPolar(altitude_m=POLAR_ALTITUDE_M, rho=rho, v_ref=v_ref, airspeed_mps=Vs, z=Z,
                      build_s=time.perf_counter() - t0)


def polar_guess(pol: LevelPolar, spec: TrimSpec, sa: eq.SpecArrays, rho: float) -> np.ndarray:
    """Initial guess (1, 6) for ``spec`` from the level polar: the same equivalent airspeed
    flies the same angle of attack; theta from the air-relative path angle; the crab
    heading into the wind."""
    if pol.airspeed_mps.size == 0:
        return crude_guess(spec.airspeed_mps, pol.v_ref)[None, :]
    Ve = spec.airspeed_mps * math.sqrt(rho / pol.rho)
    z = interp_columns(float(Ve), pol.airspeed_mps.tolist(), pol.z.T.tolist())
    air = (sa.v_ground_ned_mps[0] - sa.wind_ned_mps[0]).tolist()
    gamma_air = math.atan2(-air[2], math.hypot(air[0], air[1]))
    heading = spec.track_rad + float(wrap_angle(math.atan2(air[1], air[0]) - spec.track_rad))
    z[0] = gamma_air + z[0]
    z[1] = heading if spec.lateral == "crab" else 0.0
    return np.array([z])


def interp_columns(x: float, xp: list[float], columns: list[list[float]]) -> list[float]:
    """``[np.interp(x, xp, c) for c in columns]`` at one float ``x`` on Python floats, the same
    bits (numpy's ``arr_interp`` for one value: NaN kept (one node: its value), the end
    values outside ``xp``, a node's value at a node, else ``slope * (x - xp[j]) + fp[j]``
    with the slope ``(fp[j+1] - fp[j]) / (xp[j+1] - xp[j])``, from the other end where that
    is NaN; IEEE ``+ - * /`` alike): 6 calls of np.interp on a scalar cost ~20 us a trim.
    ``xp`` increasing, at least one node."""
    if len(xp) == 1 or x <= xp[0]:   # (one node: numpy's fp[0] for any x, NaN too)
        return [c[0] for c in columns]
    if x != x:
        return [x for _ in columns]
    if x >= xp[-1]:
        return [c[-1] for c in columns]
    j = bisect.bisect_right(xp, x) - 1
    if xp[j] == x:
        return [c[j] for c in columns]
    out = []
    for c in columns:
        slope = (c[j + 1] - c[j]) / (xp[j + 1] - xp[j])
        v = slope * (x - xp[j]) + c[j]
        if v != v:
            v = slope * (x - xp[j + 1]) + c[j + 1]
            if v != v and c[j] == c[j + 1]:
                v = c[j]
        out.append(v)
    return out


def limit_search(solver: "JSBSimSolver", make_spec: Callable[[float], TrimSpec], values: Iterable[float],
                 z0: np.ndarray | None = None) -> tuple[float | None, np.ndarray | None]:
    """Continuation over ``values`` (spec = make_spec(value)): the last value that
    trims before the first that does not, and its unknowns."""
    last = None
    for v in values:
        r = solver.solve_from(make_spec(v), z0)
        if not r.converged:
            break
        last, z0 = v, solver.unknowns(r)
    return last, z0


def default_envelope(solver: "JSBSimSolver", altitude_range_m: tuple[float, float] = (100.0, 2000.0)) -> dict:
    """A sampling envelope in which the solver's airframe trims, from quick trim sweeps (SI
    and degrees, SamplingConfig keys, plus 'notes' saying how each was found):

    - airspeed: the level band of `level_polar` (mid altitude), less 10 % of its width
      at the slow end and 25 % at the fast end (less power higher up);
    - flight-path angle: the steepest climb (full throttle) at the top altitude and the
      steepest descent (throttle 0) at either altitude, each at the slow, middle and
      fast airspeed of the band, the tightest of them x 0.8, less what the vertical
      wind adds to the air-relative angle at the slowest airspeed;
    - horizontal wind: 0.6 x the strongest crosswind (as a fraction of the airspeed)
      that trims at the slowest airspeed with the nose on the track, at most 0.5 of it;
    - vertical wind: at most 2 m/s, at most a quarter of the usable climb-to-descent
      span and half of the climb or descent margin at the slowest airspeed."""
    pol = solver.level_polar()
    band = pol.band_mps
    if band is None:
        raise ValueError(f"aircraft {solver.model!r}: no level trim found at {POLAR_ALTITUDE_M:g} m "
                         f"(airspeeds {0.25 * pol.v_ref:.0f}-{4 * pol.v_ref:.0f} m/s tried)")
    width = band[1] - band[0]
    v_lo, v_hi = band[0] + 0.1 * width, band[1] - 0.25 * width
    v_mid = 0.5 * (v_lo + v_hi)
    h_lo, h_hi = (float(x) for x in altitude_range_m)
    step = math.radians(0.5)
    ups, downs = [], []
    for V in (v_lo, v_mid, v_hi):
        up, _ = limit_search(solver, lambda g, V=V: level_spec(V, h_hi, g), [k * step for k in range(0, 41)])
        ups.append(up if up is not None else -math.inf)
        for h in (h_lo, h_hi):
            down, _ = limit_search(solver, lambda g, V=V, h=h: level_spec(V, h, g),
                                   [-k * step for k in range(0, 41)])
            downs.append(down if down is not None else math.inf)
    g_up, g_down = 0.8 * min(ups), 0.8 * max(downs)
    if not g_up > g_down:
        raise ValueError(f"aircraft {solver.model!r}: no flight-path angle trims at every airspeed "
                         f"of {v_lo:.0f}-{v_hi:.0f} m/s and altitude of {h_lo:g}-{h_hi:g} m")
    # the vertical wind takes at most half of the climb and of the descent margin
    w_v = min(2.0, 0.25 * (g_up - g_down) * v_lo, 0.5 * max(g_up, 0.0) * v_lo,
              0.5 * max(-g_down, 0.0) * v_lo)
    g_lo, g_hi = g_down + w_v / v_lo, g_up - w_v / v_lo
    hm = 0.5 * (h_lo + h_hi)
    xw, _ = limit_search(
        solver, lambda f: TrimSpec(airspeed_mps=v_lo, altitude_m=hm, wind_ned_mps=(0.0, f * v_lo, 0.0)),
        [0.025 * k for k in range(0, 21)])
    w_h = 0.6 * (xw or 0.0) * v_lo
    return {
        "airspeed_range_mps": (round(v_lo, 2), round(v_hi, 2)),
        "altitude_range_m": (h_lo, h_hi),
        "gamma_range_deg": (round(math.degrees(g_lo), 2), round(math.degrees(g_hi), 2)),
        "wind_h_max_mps": round(w_h, 2),
        "wind_v_max_mps": round(w_v, 2),
        "notes": {
            "level_band_mps": [round(band[0], 2), round(band[1], 2)],
            "level_band_altitude_m": POLAR_ALTITUDE_M,
            "climb_limit_deg": [None if not math.isfinite(u) else round(math.degrees(u), 2) for u in ups],
            "descent_limit_deg": [None if not math.isfinite(d) else round(math.degrees(d), 2) for d in downs],
            "crosswind_limit_fraction": xw,
            "rule": "airspeed: level band less 10 %/25 % of its width (slow/fast end); gamma: "
                    "0.8 x the tightest climb/descent limit at the band's slow/mid/fast "
                    "airspeed and top/bottom altitude, less the vertical wind's share; wind_h: "
                    "0.6 x the crosswind limit at the slowest airspeed; wind_v: <= 2 m/s and "
                    "<= 1/4 of the gamma span, <= 1/2 the climb or descent margin, at the slowest airspeed",
        },
    }
