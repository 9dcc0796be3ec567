"""PX4 ULog -> the flight log schema (`flight.log`), with ``pyulog`` (the field's reader).

    df = read_ulog("flight.ulg")                          # default fixed-wing mapping
    df = read_ulog("vtol.ulg", mapping="vtol_mapping.toml", rate_hz=50)

Which topic and field feeds each column, with its scale and sign, is not in the code: it is
the mapping file (TOML; the default, `DEFAULT_MAPPING`, documents the format and PX4's
conventions). Every mapped signal is resampled linearly onto one uniform grid at ``rate_hz``
over the span of the attitude topic (``time_s`` from the log's start); outside a topic's
own span a column is NaN. The derived columns (track, flight-path angle, ground speed,
body-axis ground velocity) are computed from the mapped ones as for simulated logs. A real
log has no truth: no ``true_*`` nor ``mission_*`` columns (read it with
``read_log(..., require_truth=False)``). EKF2's own wind, when logged, becomes the method
columns ``wind_n_mps_ekf2_log``, ``wind_e_mps_ekf2_log`` (``wind_d_mps_ekf2_log`` NaN: EKF2
has no vertical wind state).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from ..errors import InputError
from ..fileio import NOT_VALID_TOML, atomic_path, read_toml
from . import log as flog
from .noise import with_derived

DEFAULT_MAPPING = Path(__file__).with_name("data") / "ulog_mapping.toml"
TRANSFORMS = ("roll", "pitch", "yaw", "pwm")
SOURCE_KEYS = {"topic", "field", "instance", "scale", "offset", "transform", "pwm_trim", "pwm_max",
               "max_deflection_deg"}
EKF2_METHOD = "ekf2_log"


class ULogError(InputError):
    """A ULog or mapping file that cannot be read as asked (one line)."""


@dataclass(frozen=True)
class Source:
    topic: str
    field: str | None = None
    instance: int = 0
    scale: float = 1.0
    offset: float = 0.0
    transform: str | None = None
    pwm_trim: float = 1500.0
    pwm_max: float = 2000.0
    max_deflection_deg: float = 0.0


def load_mapping(path: str | Path | None = None) -> dict[str, list[Source]]:
    """column -> its candidate sources, in order."""
    path = Path(path) if path is not None else DEFAULT_MAPPING
    raw = read_toml(path, error=ULogError, where=f"mapping file {path}", messages=NOT_VALID_TOML,
                    require_file=True)
    cols = raw.get("columns")
    if not isinstance(cols, dict) or not cols:
        raise ULogError(f"mapping file {path}: no [columns.NAME] tables")
    allowed = set(flog.MEASURED_COLUMNS) | {f"wind_{c}_mps_{EKF2_METHOD}" for c in "ne"}
    out: dict[str, list[Source]] = {}
    for name, spec in cols.items():
        where = f"mapping file {path}: column {name}"
        if name not in allowed:
            raise ULogError(f"{where}: not a measured log column (one of {', '.join(sorted(allowed))})")
        sources = spec.get("source") if isinstance(spec, dict) else None
        if not isinstance(sources, list) or not sources:
            raise ULogError(f"{where}: needs [[columns.{name}.source]] tables")
        parsed = []
        for s in sources:
            unknown = sorted(set(s) - SOURCE_KEYS)
            if unknown:
                raise ULogError(f"{where}: unknown source key(s) {', '.join(unknown)}")
            if "topic" not in s:
                raise ULogError(f"{where}: a source needs a topic")
            tr = s.get("transform")
            if tr is not None and tr not in TRANSFORMS:
                raise ULogError(f"{where}: transform must be one of {', '.join(TRANSFORMS)}, got {tr!r}")
            if tr in (None, "pwm") and "field" not in s:
                raise ULogError(f"{where}: a source needs a field (or a quaternion transform)")
            parsed.append(Source(**{k: s[k] for k in s}))
        out[name] = parsed
    return out


def _euler_from_q(w, x, y, z):
    """3-2-1 Euler angles (roll, pitch, yaw) of a body -> NED Hamilton quaternion."""
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def _interp(t_grid, t, x, *, angle: bool = False):
    """Linear interpolation inside [t[0], t[-1]], NaN outside; angles unwrapped first."""
    if len(t) == 0:
        return np.full(len(t_grid), np.nan)
    x = np.unwrap(x) if angle else x
    y = np.interp(t_grid, t, x)
    y[(t_grid < t[0]) | (t_grid > t[-1])] = np.nan
    return (y + math.pi) % (2 * math.pi) - math.pi if angle else y


class _Topics:
    def __init__(self, ulog) -> None:
        self.t0 = ulog.start_timestamp
        self._d = {(d.name, d.multi_id): d for d in ulog.data_list}

    def get(self, topic: str, instance: int):
        return self._d.get((topic, instance))

    def times(self, d) -> np.ndarray:
        return (d.data["timestamp"].astype(np.int64) - self.t0) * 1e-6


def _signal(topics: _Topics, src: Source) -> tuple[np.ndarray, np.ndarray, bool] | None:
    d = topics.get(src.topic, src.instance)
    if d is None:
        return None
    t = topics.times(d)
    if src.transform in ("roll", "pitch", "yaw"):
        if not all(f"q[{i}]" in d.data for i in range(4)):
            return None
        e = _euler_from_q(*(d.data[f"q[{i}]"].astype(float) for i in range(4)))
        x = e[("roll", "pitch", "yaw").index(src.transform)]
        return t, src.scale * x + src.offset, src.transform == "yaw"
    if src.field not in d.data:
        return None
    x = d.data[src.field].astype(float)
    if src.transform == "pwm":
        span = src.pwm_max - src.pwm_trim
        if span == 0:
            raise ULogError(f"source {src.topic}.{src.field}: pwm_max equals pwm_trim")
        x = (x - src.pwm_trim) / span * math.radians(src.max_deflection_deg)
    return t, src.scale * x + src.offset, False


def read_ulog(path: str | Path, *, mapping: str | Path | None = None, rate_hz: float = 50.0,
              flight_id: int = 0) -> tuple[pl.DataFrame, dict[str, Any]]:
    """The log as a frame of the flight-log schema's measured columns (NaN where the mapping
    finds no source) plus the EKF2 method columns, and what was mapped from where."""
    try:
        from pyulog import ULog
    except ImportError:  # pragma: no cover - pyulog is a dependency
        raise ULogError("reading ULog needs pyulog (pip install pyulog)") from None
    path = Path(path)
    if not path.is_file():
        raise ULogError(f"{path}: no such ULog file")
    if not rate_hz > 0:
        raise ULogError(f"rate must be > 0 Hz, got {rate_hz}")
    maps = load_mapping(mapping)
    try:
        ulog = ULog(str(path))
    except Exception as exc:  # pyulog raises bare exceptions on a bad file
        raise ULogError(f"{path}: not a readable ULog file ({' '.join(str(exc).split())[:120]})") from None
    topics = _Topics(ulog)
    # the grid: the span of the attitude source of psi_rad (or the first column that maps)
    span = None
    for name in ("psi_rad", "phi_rad", *maps):
        for src in maps.get(name, []):
            sig = _signal(topics, src)
            if sig is not None and len(sig[0]) > 1:
                span = (sig[0][0], sig[0][-1])
                break
        if span:
            break
    if span is None:
        raise ULogError(f"{path}: none of the mapped topics is in this log")
    n = int(math.floor((span[1] - span[0]) * rate_hz)) + 1
    grid = span[0] + np.arange(n) / rate_hz
    cols: dict[str, np.ndarray] = {"flight_id": np.full(n, flight_id, dtype=np.int64), "time_s": grid}
    used: dict[str, str | None] = {}
    for name in list(flog.MEASURED_COLUMNS) + [f"wind_{c}_mps_{EKF2_METHOD}" for c in "ne"]:
        cols[name] = np.full(n, np.nan)
        used[name] = None
        for src in maps.get(name, []):
            sig = _signal(topics, src)
            if sig is None:
                continue
            t, x, is_angle = sig
            cols[name] = _interp(grid, t, x, angle=is_angle)
            used[name] = f"{src.topic}[{src.instance}].{src.field or src.transform}"
            break
    cols[f"wind_d_mps_{EKF2_METHOD}"] = np.full(n, np.nan)
    for c in flog.DERIVED_COLUMNS:
        cols[c] = np.zeros(n)
    df = pl.DataFrame({k: cols[k] for k in ["flight_id", "time_s", *flog.MEASURED_COLUMNS,
                                            *flog.DERIVED_COLUMNS,
                                            *(f"wind_{c}_mps_{EKF2_METHOD}" for c in "ned")]})
    df = with_derived(df)
    info = {"source": str(path), "mapping": str(Path(mapping) if mapping else DEFAULT_MAPPING),
            "rate_hz": rate_hz,
            "columns": used, "sys_name": ulog.msg_info_dict.get("sys_name"),
            "ver_hw": ulog.msg_info_dict.get("ver_hw"), "start_timestamp_us": int(ulog.start_timestamp)}
    return df, info


def write_ulog_log(df: pl.DataFrame, info: dict, out: str | Path) -> Path:
    """Write a ULog-derived log (no truth columns) with its mapping info in the footer."""
    import json
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(out) as tmp:
        df.write_parquet(tmp, metadata={flog.METADATA_KEY: json.dumps(
            {"log_version": flog.LOG_VERSION, "ulog": info}, sort_keys=True)})
    return Path(out)
