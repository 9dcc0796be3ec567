"""The trim contract shared by every backend: what is asked (`TrimSpec`) and what comes
back (`TrimResult`; for a batch also as columns, `TrimTable`, the same fields).

SI units and radians throughout. Wind is NED, the velocity of the air mass ("blowing
toward"). The flight-path angle of a straight trim is **ground-referenced**
(docs/paper-departures.md §5); that of a turn (lateral mode 'coordinated') is air-relative
(`TrimSpec.gamma_air_rad`), the ground one resulting (`wind_factory.trim.turning`).
"""

from __future__ import annotations

import contextlib
import gc
import itertools
import math
from dataclasses import dataclass, field, fields
from typing import Any, Literal, Sequence

import numpy as np

from ..dataset import engine_column
from ..errors import TrimError  # noqa: F401  (trim's own error, re-exported by wind_factory.trim)
from ..model.frames import body_to_ned_components

LateralMode = Literal["sideslip", "crab", "coordinated"]
LATERAL_MODES: tuple[str, ...] = ("sideslip", "crab", "coordinated")
#: Altitudes a trim may be asked for [m]; the one definition (TrimSpec and the factory's
#: sampling check it)
ALTITUDE_RANGE_M: tuple[float, float] = (-1000.0, 30000.0)


@dataclass(frozen=True)
class TrimSpec:
    """One steady trim to solve: straight (lateral 'sideslip' or 'crab') or a steady
    coordinated turn (lateral 'coordinated', `wind_factory.trim.turning`).

    airspeed_mps  true airspeed V [m/s], > 0
    altitude_m    geometric altitude above sea level h [m]
    gamma_rad     ground-referenced flight-path angle [rad], |gamma| < pi/2
    track_rad     ground track chi (direction of the ground velocity, clockwise from north)
                  [rad]; in sideslip mode the heading psi equals it, in crab mode the
                  trimmed heading differs (nose into the wind)
    wind_ned_mps  steady wind (W_n, W_e, W_d), direction the air moves [m/s]
    lateral       'sideslip' (nose on track, bank free), 'crab' (wings level, beta = 0) or
                  'coordinated' (beta = 0, bank free, turning at ``turn_rate_radps``: a
                  steady turn relative to the air mass). In coordinated mode ``gamma_rad``
                  and ``track_rad`` are not inputs (they result; leave them 0): the inputs
                  are ``gamma_air_rad`` and ``heading_rad``
    turn_rate_radps  heading rate omega [rad/s], positive turning right (coordinated only)
    gamma_air_rad air-relative flight-path angle [rad] (coordinated only)
    heading_rad   heading psi at this instant of the turn [rad] (coordinated only)
    params        airframe parameters of this trim, (property path, value) pairs
                  (`wind_factory.randomise`): every solver trims the airframe with these set
                  (JSBSim: at run time before the trim; in-house: `randomise.airframe_with`);
                  () is the nominal airframe
    """

    airspeed_mps: float
    altitude_m: float
    gamma_rad: float = 0.0
    track_rad: float = 0.0
    wind_ned_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    lateral: LateralMode = "sideslip"
    latitude_deg: float = 0.0
    longitude_deg: float = 0.0
    params: tuple[tuple[str, float], ...] = ()
    turn_rate_radps: float = 0.0
    gamma_air_rad: float = 0.0
    heading_rad: float = 0.0

    def __post_init__(self) -> None:
        params = tuple((str(k), float(v)) for k, v in self.params)
        if not all(math.isfinite(v) for _, v in params) or len({k for k, _ in params}) != len(params):
            raise ValueError(f"params: expected distinct property paths with finite values, got {params}")
        object.__setattr__(self, "params", params)
        w = tuple(float(x) for x in self.wind_ned_mps)
        if len(w) != 3:
            raise ValueError(f"wind_ned_mps: expected 3 components, got {len(w)}")
        object.__setattr__(self, "wind_ned_mps", w)
        for name in ("airspeed_mps", "altitude_m", "gamma_rad", "track_rad",
                     "latitude_deg", "longitude_deg", "turn_rate_radps", "gamma_air_rad", "heading_rad"):
            v = float(getattr(self, name))
            if not math.isfinite(v):
                raise ValueError(f"{name}: must be finite, got {v}")
            object.__setattr__(self, name, v)
        if not all(math.isfinite(x) for x in w):
            raise ValueError(f"wind_ned_mps: must be finite, got {w}")
        if self.airspeed_mps <= 0.0:
            raise ValueError(f"airspeed_mps: must be > 0, got {self.airspeed_mps}")
        lo, hi = ALTITUDE_RANGE_M
        if not lo <= self.altitude_m <= hi:
            raise ValueError(f"altitude_m: must be in [{lo:g}, {hi:g}] m, got {self.altitude_m}")
        if abs(self.gamma_rad) >= math.pi / 2:
            raise ValueError(f"gamma_rad: must satisfy |gamma| < pi/2, got {self.gamma_rad}")
        if not -90.0 <= self.latitude_deg <= 90.0:
            raise ValueError(f"latitude_deg: must be in [-90, 90], got {self.latitude_deg}")
        if self.lateral not in LATERAL_MODES:
            raise ValueError(f"lateral: must be one of {LATERAL_MODES}, got {self.lateral!r}")
        if self.lateral == "coordinated":
            if self.gamma_rad != 0.0 or self.track_rad != 0.0:
                raise ValueError("gamma_rad, track_rad: not inputs of a coordinated turn (they result); "
                                 "set gamma_air_rad and heading_rad")
            if abs(self.gamma_air_rad) >= math.pi / 2:
                raise ValueError(f"gamma_air_rad: must satisfy |gamma| < pi/2, got {self.gamma_air_rad}")
            if abs(self.turn_rate_radps) > 1.0:
                raise ValueError(f"turn_rate_radps: must be within +-1 rad/s, got {self.turn_rate_radps}")
        elif (self.turn_rate_radps, self.gamma_air_rad, self.heading_rad) != (0.0, 0.0, 0.0):
            raise ValueError(f"turn_rate_radps, gamma_air_rad, heading_rad: only for lateral 'coordinated', "
                             f"not {self.lateral!r}")

    @property
    def turning(self) -> bool:
        """Lateral mode 'coordinated' (a turn, or at turn rate 0 a straight trim at beta = 0,
        bank free, solved by `wind_factory.trim.turning`)."""
        return self.lateral == "coordinated"

    @property
    def wind(self) -> np.ndarray:
        """Wind, NED [m/s]."""
        return np.asarray(self.wind_ned_mps, dtype=float)


@dataclass(frozen=True)
class EngineState:
    """One engine at a trim, what replaying the trim needs besides its controls and state:
    rpm, the propeller speed [rpm] (None: no propeller); thrust_n [N]; blade_angle_deg, a
    variable-pitch propeller's blade angle [deg] (None: fixed pitch). Columns
    ``engine{i}_rpm``, ``engine{i}_thrust_n``, ``engine{i}_blade_angle_deg``."""
    rpm: float | None
    thrust_n: float
    blade_angle_deg: float | None = None

    def as_row(self, i: int) -> dict[str, float]:
        out = {engine_column(i, "rpm"): self.rpm, engine_column(i, "thrust_n"): self.thrust_n,
               engine_column(i, "blade_angle_deg"): self.blade_angle_deg}
        return {k: float(v) for k, v in out.items() if v is not None}


@dataclass
class TrimResult:
    """Outcome of one trim. Angles [rad], speeds [m/s], accelerations SI
    (udot, vdot, wdot [m/s^2]; pdot, qdot, rdot [rad/s^2]). ``engines``: the state of each
    engine that has one of its own (empty for the in-house model and for Maraal)."""

    spec: TrimSpec
    method: str
    converged: bool
    fail_reason: str | None
    elevator_rad: float = math.nan
    aileron_rad: float = math.nan
    rudder_rad: float = math.nan
    throttle: float = math.nan
    elevator_cmd: float = math.nan
    aileron_cmd: float = math.nan
    rudder_cmd: float = math.nan
    alpha_rad: float = math.nan
    beta_rad: float = math.nan
    theta_rad: float = math.nan
    phi_rad: float = math.nan
    psi_rad: float = math.nan
    u_b_mps: float = math.nan
    v_b_mps: float = math.nan
    w_b_mps: float = math.nan
    ground_speed_mps: float = math.nan
    p_radps: float = 0.0
    q_radps: float = 0.0
    r_radps: float = 0.0
    residuals: tuple[float, float, float, float, float, float] = (math.nan,) * 6
    iterations: int = 0
    solve_time_s: float = 0.0
    engines: tuple[EngineState, ...] = ()
    solver_result: Any = field(default=None, repr=False, compare=False)

    @property
    def residual_max(self) -> float:
        return max_abs_residual(self.residuals)

    @property
    def controls_rad(self) -> np.ndarray:
        return np.array([self.elevator_rad, self.aileron_rad, self.rudder_rad])

    def as_row(self) -> dict[str, Any]:
        """A flat dict with the dataset's column names (units in the names), `result_row`."""
        return result_row(self.spec, self.method, self.converged, self.fail_reason,
                          [getattr(self, k) for k in STATE_FIELDS], self.residuals, self.iterations,
                          self.solve_time_s, self.engines)


def max_abs_residual(residuals: Sequence[float]) -> float:
    """max |residual| over the six accelerations, inf if any is not finite."""
    r = [abs(float(v)) for v in residuals]
    return max(r) if all(math.isfinite(v) for v in r) else math.inf


def _quiet_nan(x: float) -> float:
    """x, or the one quiet NaN (``math.nan``, sign bit clear) where x is any NaN."""
    return x if x == x else math.nan


def result_row(s: TrimSpec, method: str, converged: bool, fail_reason: str | None, state: Sequence[float],
               residuals: Sequence[float], iterations: int, solve_time_s: float,
               engines: Sequence[EngineState] = ()) -> dict[str, Any]:
    """The dataset row of one trim (`TrimResult.as_row`; ``state``: the values of
    `STATE_FIELDS` in order). A turn's ``gamma_rad`` and ``track_rad`` (ground) are those
    its state results in; a straight trim's ``gamma_air_rad`` is the one its state results in."""
    st = dict(zip(STATE_FIELDS, (float(v) for v in state), strict=True))
    # (a NaN state, a spec with no trim, gives NaN velocities: written as the one quiet NaN,
    # as the state's own NaNs are. The sign bit of a NaN that arithmetic propagates is not a
    # value and was seen to change between identical calls in one process: CPython 3.11's
    # specialised float multiply, taken after a few calls of a function, keeps the other
    # operand's NaN than the generic one (-NaN * NaN: NaN for 7 calls, then -NaN), so
    # tests/test_trim_table.py once saw the table's row and the object's differ in v_d's bits)
    vn, ve, vd = (_quiet_nan(float(x)) for x in body_to_ned_components(
        st["u_b_mps"], st["v_b_mps"], st["w_b_mps"], st["phi_rad"], st["theta_rad"], st["psi_rad"]))
    wn, we, wd = s.wind_ned_mps
    ground = tuple(_quiet_nan(a) for a in (math.atan2(-vd, math.hypot(vn, ve)), math.atan2(ve, vn)))
    gamma_air = _quiet_nan(math.atan2(-(vd - wd), math.hypot(vn - wn, ve - we)))
    row = {
        "airspeed_mps": s.airspeed_mps,
        "altitude_m": s.altitude_m,
        "gamma_rad": ground[0] if s.turning else s.gamma_rad,
        "track_rad": ground[1] if s.turning else s.track_rad,
        "gamma_air_rad": s.gamma_air_rad if s.turning else gamma_air,
        "turn_rate_radps": s.turn_rate_radps,
        "wind_n_mps": wn,
        "wind_e_mps": we,
        "wind_d_mps": wd,
        "lateral_mode": s.lateral,
        "latitude_deg": s.latitude_deg,
        "longitude_deg": s.longitude_deg,
    }
    row.update(st)
    # ground velocity NED (what a GNSS receiver measures): the body velocity rotated out
    row["v_n_mps"], row["v_e_mps"], row["v_d_mps"] = vn, ve, vd
    names = ("udot_mps2", "vdot_mps2", "wdot_mps2", "pdot_radps2", "qdot_radps2", "rdot_radps2")
    for n, v in zip(names, residuals, strict=False):
        row[f"residual_{n}"] = float(v)
    row["converged"] = bool(converged)
    row["residual_max"] = max_abs_residual(residuals)
    row["fail_reason"] = None if converged else (fail_reason or "unknown")
    row["solve_time_s"] = float(solve_time_s)
    row["iterations"] = int(iterations)
    row["method"] = method
    for i, e in enumerate(engines):
        row.update(e.as_row(i))
    return row


#: TrimResult's numbers of the trimmed state and controls (elevator_rad .. r_radps), in its
#: field order: the float fields with a default, less the timing. The one list: a dataset
#: row's trim columns (`TrimResult.as_row`) and a `TrimTable`'s columns.
STATE_FIELDS: tuple[str, ...] = tuple(
    f.name for f in fields(TrimResult) if isinstance(f.default, float) and f.name != "solve_time_s")
#: TrimResult's fields in their order, as `TrimTable.results` passes them
_RESULT_ORDER = ("spec", "method", "converged", "fail_reason", *STATE_FIELDS, "residuals", "iterations",
                 "solve_time_s", "engines", "solver_result")
if _RESULT_ORDER != tuple(f.name for f in fields(TrimResult)):
    raise TypeError("TrimTable.results: TrimResult's fields changed; update _RESULT_ORDER")


@dataclass(frozen=True, eq=False)
class TrimTable:
    """The outcomes of N trims as columns: the fields of `TrimResult` with the same names,
    units and meanings, each an array over the trims (row i: ``specs[i]``). ``values`` holds
    one (N,) float array per name of `STATE_FIELDS`, read as attributes (``table.alpha_rad``);
    ``residuals`` is (N, 6) (udot, vdot, wdot [m/s^2], pdot, qdot, rdot [rad/s^2]).
    For solvers without engine state (``engines`` = () in every row) and without a
    per-trim ``solver_result``. `result` / `results` give the TrimResults (the same numbers,
    as Python floats), `as_rows` the dataset rows (`TrimResult.as_row`)."""

    specs: tuple[TrimSpec, ...]
    method: str
    converged: np.ndarray          # (N,) bool
    fail_reason: tuple[str | None, ...]
    values: dict[str, np.ndarray]  # STATE_FIELDS -> (N,) float
    residuals: np.ndarray          # (N, 6)
    iterations: np.ndarray         # (N,) int
    solve_time_s: np.ndarray       # (N,) float

    def __post_init__(self) -> None:
        n = len(self.specs)
        if set(self.values) != set(STATE_FIELDS):
            raise ValueError(f"values: expected the columns {STATE_FIELDS}, got {tuple(self.values)}")
        shapes = {"converged": self.converged.shape, "iterations": self.iterations.shape,
                  "solve_time_s": self.solve_time_s.shape, "residuals": self.residuals.shape,
                  **{k: v.shape for k, v in self.values.items()}}
        for k, shape in shapes.items():
            if shape != ((n, 6) if k == "residuals" else (n,)):
                raise ValueError(f"{k}: shape {shape} does not fit {n} specs")
        if len(self.fail_reason) != n:
            raise ValueError(f"fail_reason: {len(self.fail_reason)} entries for {n} specs")

    def __getattr__(self, name: str) -> np.ndarray:
        if name in STATE_FIELDS:
            return self.values[name]
        raise AttributeError(name)

    def __len__(self) -> int:
        return len(self.specs)

    @classmethod
    def from_results(cls, results: Sequence[TrimResult], *, method: str | None = None) -> "TrimTable":
        """The table of TrimResults of one method (``method``: that of an empty list);
        engines and solver results dropped."""
        results = list(results)
        methods = {r.method for r in results} | ({method} if method is not None else set())
        if len(methods) > 1:
            raise ValueError(f"from_results: one method per table, got {sorted(methods)}")
        return cls(specs=tuple(r.spec for r in results), method=methods.pop() if methods else "",
                   converged=np.array([bool(r.converged) for r in results], dtype=bool),
                   fail_reason=tuple(r.fail_reason for r in results),
                   values={k: np.array([getattr(r, k) for r in results], dtype=float) for k in STATE_FIELDS},
                   residuals=np.array([r.residuals for r in results], dtype=float).reshape(-1, 6),
                   iterations=np.array([r.iterations for r in results], dtype=int),
                   solve_time_s=np.array([r.solve_time_s for r in results], dtype=float))

    def results(self) -> list[TrimResult]:
        """One TrimResult per row, the columns' values as Python floats (positional
        arguments in `TrimResult`'s field order, `_RESULT_ORDER`: a third of the cost of
        keywords)."""
        with _collector_paused():
            return list(map(TrimResult, self.specs, itertools.repeat(self.method), self.converged.tolist(),
                            self.fail_reason, *(self.values[k].tolist() for k in STATE_FIELDS),
                            map(tuple, self.residuals.tolist()), self.iterations.tolist(),
                            self.solve_time_s.tolist(), itertools.repeat(()), itertools.repeat(None)))

    def result(self, i: int) -> TrimResult:
        """Row ``i`` as a TrimResult."""
        return TrimResult(spec=self.specs[i], method=self.method, converged=bool(self.converged[i]),
                          fail_reason=self.fail_reason[i], residuals=tuple(self.residuals[i].tolist()),
                          iterations=int(self.iterations[i]), solve_time_s=float(self.solve_time_s[i]),
                          **{k: float(self.values[k][i]) for k in STATE_FIELDS})

    def as_rows(self) -> list[dict[str, Any]]:
        """The dataset rows of every trim (`result_row`, what `TrimResult.as_row` gives)."""
        state = zip(*(self.values[k].tolist() for k in STATE_FIELDS), strict=True)
        with _collector_paused():
            return list(map(result_row, self.specs, itertools.repeat(self.method), self.converged.tolist(),
                            self.fail_reason, state, self.residuals.tolist(), self.iterations.tolist(),
                            self.solve_time_s.tolist()))


@contextlib.contextmanager
def _collector_paused():
    """Python's cyclic garbage collector off while a table becomes objects or rows: those
    containers hold no cycles, and the collections their allocations trigger cost as much as
    making them (measured on 20,000 TrimResults: 15 us a row with it, 6 without)."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()
