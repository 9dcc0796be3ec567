"""Generic logs: a CSV or Parquet file, in the log schema's names and units (no mapping
needed) or with a mapping file that names, for each schema column, the file's column and a
linear conversion (``value = scale * source + offset``), and optionally the attitude as a
quaternion. The format is documented in ``wind_factory/flight/README.md`` ("Generic logs").

    df, info = read_generic("flight.csv")
    df, info = read_generic("flight.parquet", mapping="my_logger.toml", rate_hz=10)

Every column is resampled onto one uniform grid (`resample`): ``rate_hz`` or the log's
median rate; angles unwrapped before interpolation; GNSS velocities held, not interpolated,
when the log marks its fixes (a column, 0/1 or boolean, true on the rows where a new fix
arrived: ``gnss_new_fix`` in the file, or ``[gnss] new_fix = "name"`` in the mapping). A file
is one flight unless it has a ``flight_id`` column. Bad input (`GenericLogError`, one line):
an unknown mapping key, a mapped column the file lacks, time not strictly increasing, a log
shorter than ``min_duration_s``, a column that is all NaN, a quaternion that is not unit.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from ...errors import InputError
from .. import log as flog
from ..ulog import _euler_from_q
from .resample import ANGLE_COLUMNS, GNSS_COLUMNS, median_rate_hz, mode_of, resample, time_grid

SUFFIXES = (".csv", ".parquet")
TOP_KEYS = {"columns", "attitude", "gnss"}
COLUMN_KEYS = {"source", "scale", "offset"}
ATTITUDE_KEYS = {"quaternion"}
GNSS_KEYS = {"new_fix"}
GNSS_MARK = "gnss_new_fix"
#: the schema's float columns a generic log may carry (the derived ones are recomputed)
TAKEN: tuple[str, ...] = tuple(c for c, d in flog.SCHEMA.items()
                               if d == pl.Float64 and c not in flog.DERIVED_COLUMNS)
MAPPABLE: tuple[str, ...] = ("flight_id",) + TAKEN
#: |q| may differ from 1 by this much (a logged float32 quaternion is unit to ~1e-7)
QUATERNION_TOLERANCE = 1e-3


class GenericLogError(InputError):
    """A generic log or mapping that cannot be read as asked (one line)."""


@dataclass(frozen=True)
class ColumnMap:
    source: str
    scale: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True)
class Mapping:
    columns: dict[str, ColumnMap] = field(default_factory=dict)
    quaternion: tuple[str, str, str, str] | None = None
    gnss_new_fix: str | None = None


def _number(v: Any, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise GenericLogError(f"{where}: must be a finite number, got {v!r}")
    return float(v)


def load_mapping(path: str | Path) -> Mapping:
    path = Path(path)
    if not path.is_file():
        raise GenericLogError(f"mapping file {path}: no such file")
    try:
        raw = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise GenericLogError(f"mapping file {path}: not valid TOML ({' '.join(str(exc).split())})") from None
    where = f"mapping file {path}"
    unknown = sorted(set(raw) - TOP_KEYS)
    if unknown:
        raise GenericLogError(f"{where}: unknown key(s) {', '.join(unknown)} "
                              f"(allowed: {', '.join(sorted(TOP_KEYS))})")
    cols: dict[str, ColumnMap] = {}
    for name, spec in (raw.get("columns") or {}).items():
        w = f"{where}: [columns.{name}]"
        if name not in MAPPABLE:
            raise GenericLogError(f"{w}: not a log column (see `simulate_flight.py --schema`)")
        if not isinstance(spec, dict):
            raise GenericLogError(f"{w}: must be a table with source, scale, offset")
        bad = sorted(set(spec) - COLUMN_KEYS)
        if bad:
            raise GenericLogError(f"{w}: unknown key(s) {', '.join(bad)} (allowed: source, scale, offset)")
        if not isinstance(spec.get("source"), str):
            raise GenericLogError(f"{w}: needs source = \"the file's column\"")
        cols[name] = ColumnMap(spec["source"], _number(spec.get("scale", 1.0), f"{w} scale"),
                               _number(spec.get("offset", 0.0), f"{w} offset"))
    att = raw.get("attitude")
    quat = None
    if att is not None:
        if not isinstance(att, dict) or sorted(set(att) - ATTITUDE_KEYS):
            raise GenericLogError(f"{where}: [attitude] takes only quaternion = [\"w\", \"x\", \"y\", \"z\"]")
        q = att.get("quaternion")
        if not (isinstance(q, list) and len(q) == 4 and all(isinstance(s, str) for s in q)):
            raise GenericLogError(f"{where}: [attitude] quaternion must name 4 columns (w, x, y, z)")
        clash = [c for c in ANGLE_COLUMNS if c in cols]
        if clash:
            raise GenericLogError(f"{where}: the attitude is given twice (quaternion and {', '.join(clash)})")
        quat = tuple(q)
    gnss = raw.get("gnss")
    mark = None
    if gnss is not None:
        if (not isinstance(gnss, dict) or sorted(set(gnss) - GNSS_KEYS)
                or not isinstance(gnss.get("new_fix"), str)):
            raise GenericLogError(f"{where}: [gnss] takes only new_fix = \"the file's fix-marker column\"")
        mark = gnss["new_fix"]
    return Mapping(cols, quat, mark)


def read_table(path: str | Path) -> pl.DataFrame:
    path = Path(path)
    if not path.is_file():
        raise GenericLogError(f"{path}: no such log file")
    try:
        if path.suffix.lower() == ".csv":
            return pl.read_csv(path, infer_schema_length=10000)
        return pl.read_parquet(path)
    except Exception as exc:  # polars raises its own error types for unreadable files
        msg = ' '.join(str(exc).split())[:120]
        raise GenericLogError(f"{path}: not a readable {path.suffix} table ({msg})") from None


def _float(raw: pl.DataFrame, col: str, where: str) -> np.ndarray:
    s = raw.get_column(col)
    if s.dtype in (pl.String, pl.Null):   # a CSV column with no number in it (empty, "nan") reads as text
        txt = s.cast(pl.String).str.strip_chars()
        x = txt.cast(pl.Float64, strict=False)
        if (x.is_null() & txt.is_not_null() & (txt != "")).any():
            raise GenericLogError(f"{where}: column {col!r} is not numeric ({s.dtype})")
        return x.fill_null(float("nan")).to_numpy()
    if not (s.dtype.is_numeric() or s.dtype == pl.Boolean):
        raise GenericLogError(f"{where}: column {col!r} is not numeric ({s.dtype})")
    return s.cast(pl.Float64).fill_null(float("nan")).to_numpy()


def _signals(raw: pl.DataFrame, m: Mapping, where: str) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """schema column -> values on the file's rows (converted), and where each came from."""
    for name, cm in m.columns.items():
        if cm.source not in raw.columns:
            raise GenericLogError(f"{where}: the mapping's column {name} names {cm.source!r}, "
                                  f"which the file lacks")
    for c in (m.quaternion or ()) + ((m.gnss_new_fix,) if m.gnss_new_fix else ()):
        if c not in raw.columns:
            raise GenericLogError(f"{where}: the mapping names column {c!r}, which the file lacks")
    vals: dict[str, np.ndarray] = {}
    src: dict[str, str] = {}
    for name in MAPPABLE:
        if name in m.columns:
            cm = m.columns[name]
            vals[name] = cm.scale * _float(raw, cm.source, where) + cm.offset
            src[name] = (cm.source if (cm.scale, cm.offset) == (1.0, 0.0)
                         else f"{cm.scale!r} * {cm.source} + {cm.offset!r}")
        elif name in raw.columns and not (m.quaternion and name in ANGLE_COLUMNS):
            vals[name] = _float(raw, name, where)
            src[name] = name
    if m.quaternion:
        q = np.stack([_float(raw, c, where) for c in m.quaternion])
        norm = np.sqrt((q * q).sum(0))
        ok = np.isfinite(norm)
        bad = np.flatnonzero(ok & (np.abs(norm - 1.0) > QUATERNION_TOLERANCE))
        if len(bad):
            raise GenericLogError(f"{where}: the quaternion ({', '.join(m.quaternion)}) is not unit: |q| = "
                                  f"{norm[bad[0]]:.6g} at row {bad[0]} (tolerance {QUATERNION_TOLERANCE:g})")
        for name, a in zip(ANGLE_COLUMNS, _euler_from_q(*q), strict=True):
            vals[name] = a
            src[name] = f"quaternion({', '.join(m.quaternion)})"
    mark_col = m.gnss_new_fix or (GNSS_MARK if GNSS_MARK in raw.columns else None)
    if mark_col is not None:
        vals[GNSS_MARK] = _float(raw, mark_col, where)
        src[GNSS_MARK] = mark_col
    return vals, src


def _check(vals: dict[str, np.ndarray], src: dict[str, str], where: str, min_duration_s: float) -> None:
    if "time_s" not in vals:
        raise GenericLogError(f"{where}: no time_s column (name one in a mapping)")
    for name, x in vals.items():
        if len(x) and not np.isfinite(x).any():
            raise GenericLogError(f"{where}: column {name} (from {src[name]}) is all NaN")
    fid = vals.get("flight_id", np.zeros(len(vals["time_s"])))
    for k in np.unique(fid[np.isfinite(fid)]):
        t = vals["time_s"][fid == k]
        if len(t) < 2:
            raise GenericLogError(f"{where}: flight {k:g} has fewer than two samples")
        if not np.isfinite(t).all():
            raise GenericLogError(f"{where}: time_s has a missing value (flight {k:g})")
        d = np.diff(t)
        if (d <= 0).any():
            i = int(np.flatnonzero(d <= 0)[0])
            raise GenericLogError(f"{where}: time is not strictly increasing (flight {k:g}, row {i + 1}: "
                                  f"{t[i + 1]!r} s after {t[i]!r} s)")
        if t[-1] - t[0] < min_duration_s - 1e-9:
            raise GenericLogError(f"{where}: the log spans {t[-1] - t[0]:.3g} s, shorter than one piece "
                                  f"({min_duration_s:g} s)")


def to_grid(vals: dict[str, np.ndarray], rate_hz: float | None) -> tuple[pl.DataFrame, float]:
    """Per flight, every signal on one uniform grid; derived columns from the result."""
    fid = vals.get("flight_id", np.zeros(len(vals["time_s"])))
    if rate_hz is None:
        rate_hz = median_rate_hz(vals["time_s"][fid == fid[0]])
    mark = vals.get(GNSS_MARK)
    parts = []
    for k in np.unique(fid):
        sel = fid == k
        t = vals["time_s"][sel]
        grid = time_grid(t[0], t[-1], rate_hz)
        cols: dict[str, Any] = {"flight_id": np.full(len(grid), int(k), dtype=np.int64), "time_s": grid}
        fix = None if mark is None else (mark[sel] != 0) & np.isfinite(mark[sel])
        for name, x in vals.items():
            if name in ("flight_id", "time_s", GNSS_MARK):
                continue
            xs = x[sel]
            if fix is not None and name in GNSS_COLUMNS:
                cols[name] = resample(grid, t[fix], xs[fix], mode_of(name, True))
            else:
                cols[name] = resample(grid, t, xs, mode_of(name, False))
        parts.append(pl.DataFrame(cols))
    return with_derived_present(pl.concat(parts, how="vertical")), rate_hz


def with_derived_present(df: pl.DataFrame) -> pl.DataFrame:
    """``df`` with the derived columns its measured ones allow (and no others)."""
    from ...sensors.noise import rederive
    have = set(df.columns)
    want = []
    if all(c in have for c in GNSS_COLUMNS):
        want += ["track_rad", "gamma_rad", "ground_speed_mps"]
        if all(c in have for c in ANGLE_COLUMNS):
            want += ["u_b_mps", "v_b_mps", "w_b_mps"]
    if not want:
        return df
    df = df.with_columns([pl.lit(0.0).alias(c) for c in want])
    return rederive(df, set(GNSS_COLUMNS + ANGLE_COLUMNS))


def read_generic(path: str | Path, *, mapping: str | Path | None = None, rate_hz: float | None = None,
                 min_duration_s: float = 0.0) -> tuple[pl.DataFrame, dict[str, Any]]:
    """(log frame on one grid, info: source of each column, rate)."""
    path = Path(path)
    if path.suffix.lower() not in SUFFIXES:
        raise GenericLogError(f"{path}: a generic log is a .csv or .parquet file")
    m = load_mapping(mapping) if mapping is not None else Mapping()
    raw = read_table(path)
    where = str(path)
    vals, src = _signals(raw, m, where)
    _check(vals, src, where, min_duration_s)
    df, rate = to_grid(vals, rate_hz)
    info = {"source": str(path), "mapping": None if mapping is None else str(mapping), "rate_hz": rate,
            "columns": src, "gnss_held": GNSS_MARK in vals, "rows_in": raw.height}
    return df, info
