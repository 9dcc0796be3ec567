"""Any log a user has, read the one way `estimate_wind` needs: a simulated log (or a folder
of them), a log written from a real flight (`flight.ulog.write_ulog_log`), a PX4 ULog, an
ArduPilot DataFlash ``.bin``, or a generic CSV / Parquet file (`generic`).

A log's own noise is never doubled: a simulated log records its noise profile and seed in its
metadata; noise can be added (`with_requested_noise`) only to a noise-free simulated log.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import polars as pl

from ...errors import InputError
from .. import log as flog

SIMULATED, REAL = "simulated", "real"


@dataclass
class LoadedLog:
    df: pl.DataFrame
    kind: str                                   # SIMULATED or REAL
    reader: str                                 # simulated | ulog | dataflash | generic | written
    noise: list[tuple[str, str | None, int | None]] = field(default_factory=list)  # (file, profile, seed)
    info: dict[str, Any] = field(default_factory=dict)


def _metadata(path: Path) -> dict | None:
    try:
        return flog.read_log_metadata(path)
    except Exception:  # no footer key (LogError), or polars' own error types for a file that is not Parquet
        return None


def _with_flight_id(df: pl.DataFrame) -> pl.DataFrame:
    if "flight_id" in df.columns:
        return df
    return df.with_columns(pl.lit(0, dtype=pl.Int64).alias("flight_id")).select(["flight_id", *df.columns])


def load_any(path: str | Path, *, mapping: str | Path | None = None, rate_hz: float | None = None,
             min_duration_s: float = 0.0) -> LoadedLog:
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".ulg":
        from ..ulog import read_ulog
        df, info = read_ulog(path, mapping=mapping, **({} if rate_hz is None else {"rate_hz": rate_hz}))
        return LoadedLog(df, REAL, "ulog", [(str(path), None, None)], info)
    if suffix == ".bin":
        if mapping is not None:
            raise InputError(f"--mapping: a DataFlash log ({path}) is read by its own reader, "
                             f"without a mapping")
        from .dataflash import read_dataflash
        df, info = read_dataflash(path, rate_hz=rate_hz)
        return LoadedLog(df, REAL, "dataflash", [(str(path), None, None)], info)
    if suffix == ".csv" or (suffix == ".parquet" and path.is_file()
                            and (mapping is not None or _metadata(path) is None)):
        from .generic import read_generic
        df, info = read_generic(path, mapping=mapping, rate_hz=rate_hz, min_duration_s=min_duration_s)
        return LoadedLog(df, REAL, "generic", [(str(path), None, None)], info)
    if mapping is not None:
        raise InputError(f"--mapping: {path} is a log of this project's schema; a mapping is for a .csv, "
                         f".parquet of other names, or .ulg")
    files = flog.log_files(path)
    noise = []
    simulated = True
    for f in files:
        meta = _metadata(f) or {}
        if "noise" in meta and "seed" in meta and "ulog" not in meta:
            noise.append((str(f), str(meta["noise"]), int(meta["seed"])))
        else:
            simulated = False
            noise.append((str(f), None, None))
    df = _with_flight_id(flog.read_log(path, require_truth=False))
    simulated = simulated and "true_wind_n_mps" in df.columns
    return LoadedLog(df, SIMULATED if simulated else REAL, "simulated" if simulated else "written", noise, {})


def with_requested_noise(log: LoadedLog, profile: str | None, seed: int) -> LoadedLog:
    """The log with ``profile``'s noise added, which only a noise-free simulated log may get
    (`InputError` otherwise, one line); ``None`` (or 'none'): the log as it is."""
    if profile is None or profile == "none":
        return log
    from ..noise import apply_noise, check_profile
    check_profile(profile)
    if log.kind != SIMULATED:
        raise InputError(f"--noise {profile}: {log.noise[0][0]} is a real log (no simulator metadata): "
                         f"its own noise is used as it is; leave --noise out")
    for f, p, s in log.noise:
        if p != "none":
            raise InputError(f"--noise {profile}: {f} already carries noise {p!r} (seed {s}): a log's own "
                             f"noise is never doubled; leave --noise out")
    return LoadedLog(apply_noise(log.df, profile, seed=seed), log.kind, log.reader, log.noise,
                     {**log.info, "noise_added": {"profile": profile, "seed": seed}})
