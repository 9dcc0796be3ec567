"""The flight log: one Parquet file per flight (or many flights in one frame), one row per
sample at the log rate. `SCHEMA` is the single source of truth (column -> polars dtype),
`COLUMN_DOCS` the unit and meaning of every column.

Three kinds of columns:

- **measured** (`MEASURED_COLUMNS`, the names the trim datasets and the CNN input sets
  use): what an autopilot logs, passed through the sensor noise profile; plus the
  columns derived from them (`DERIVED_COLUMNS`: ground track, ground-referenced flight-path
  angle, ground speed, earth-relative body velocity), computed *after* the noise by the
  sensor module's own definition (`flight.noise.with_derived`);
- **truth**, prefixed ``true_``: the simulator's state, never for an estimator;
- **mission**, prefixed ``mission_``: what the autopilot was asked to fly, and the truth
  label of the settled part of each straight leg (``mission_settled``), for scoring a
  segment detector; never for a detector or an estimator.

Wind is NED, the velocity of the air (direction it blows toward). Angles rad, speeds m/s.
File-level metadata (footer key `METADATA_KEY`, JSON): aircraft, fidelity, mission, wind,
turbulence, noise, seeds, rates, autopilot gains, package version.
"""

from __future__ import annotations

import io
import json
import os
from pathlib import Path
from typing import Any, Iterable, Mapping

import polars as pl

from ..errors import InputError
from ..fileio import atomic_path, is_temp_name
from ..sensors.profile import PERTURBABLE_COLUMNS

METADATA_KEY = "wind_factory_flight"
LOG_VERSION = 2   # 2: true_pos_*, mission_kind, mission_orbit_* (orbit legs)

_F, _I, _B, _S = pl.Float64, pl.Int64, pl.Boolean, pl.Utf8
_COLUMNS: dict[str, tuple[Any, str]] = {
    "flight_id": (_I, "flight index k (its random draws depend only on the seed and k)"),
    "time_s": (_F, "simulation time [s]"),
    # measured
    "airspeed_mps": (_F, "true airspeed, pitot [m/s]"),
    "v_n_mps": (_F, "GNSS ground velocity north [m/s]"),
    "v_e_mps": (_F, "GNSS ground velocity east [m/s]"),
    "v_d_mps": (_F, "GNSS ground velocity down [m/s]"),
    "phi_rad": (_F, "roll angle (AHRS) [rad]"),
    "theta_rad": (_F, "pitch angle (AHRS) [rad]"),
    "psi_rad": (_F, "heading of the nose, true (AHRS/magnetometer) [rad], in [-pi, pi)"),
    "altitude_m": (_F, "barometric altitude above sea level [m]"),
    "p_radps": (_F, "roll rate, gyro [rad/s]"),
    "q_radps": (_F, "pitch rate, gyro [rad/s]"),
    "r_radps": (_F, "yaw rate, gyro [rad/s]"),
    "elevator_cmd": (_F, "normalised elevator command the autopilot wrote [-1, 1]"),
    "aileron_cmd": (_F, "normalised aileron command [-1, 1]"),
    "rudder_cmd": (_F, "normalised rudder command [-1, 1]"),
    "throttle": (_F, "throttle command [0, 1]"),
    "elevator_rad": (_F, "elevator deflection the command gives (servo calibration) [rad]"),
    "aileron_rad": (_F, "aileron deflection [rad]"),
    "rudder_rad": (_F, "rudder deflection [rad]"),
    # derived from the measured columns (after noise)
    "track_rad": (_F, "ground track atan2(v_e, v_n), in [0, 2 pi) [rad]"),
    "gamma_rad": (_F, "ground-referenced flight-path angle atan2(-v_d, |v_ne|) [rad]"),
    "ground_speed_mps": (_F, "ground speed |v|, 3-D [m/s]"),
    "u_b_mps": (_F, "ground velocity in body axes x, from v and the attitude [m/s]"),
    "v_b_mps": (_F, "ground velocity in body axes y [m/s]"),
    "w_b_mps": (_F, "ground velocity in body axes z [m/s]"),
    # truth
    "true_airspeed_mps": (_F, "true airspeed [m/s]"),
    "true_alpha_rad": (_F, "angle of attack [rad]"),
    "true_beta_rad": (_F, "sideslip [rad]"),
    "true_phi_rad": (_F, "roll [rad]"),
    "true_theta_rad": (_F, "pitch [rad]"),
    "true_psi_rad": (_F, "heading [rad], in [-pi, pi)"),
    "true_v_n_mps": (_F, "ground velocity north [m/s]"),
    "true_v_e_mps": (_F, "ground velocity east [m/s]"),
    "true_v_d_mps": (_F, "ground velocity down [m/s]"),
    "true_altitude_m": (_F, "geometric altitude above sea level [m]"),
    "true_pos_n_m": (_F, "position north of the start (true ground velocity integrated at the sim step) [m]"),
    "true_pos_e_m": (_F, "position east of the start [m]"),
    "true_p_radps": (_F, "roll rate [rad/s]"),
    "true_q_radps": (_F, "pitch rate [rad/s]"),
    "true_r_radps": (_F, "yaw rate [rad/s]"),
    "true_elevator_rad": (_F, "elevator deflection [rad]"),
    "true_aileron_rad": (_F, "aileron deflection [rad]"),
    "true_rudder_rad": (_F, "rudder deflection [rad]"),
    "true_throttle_pos": (_F, "throttle position of engine 0 [0, 1]"),
    "true_specific_force_x_mps2": (_F, "specific force, body x (accelerometer truth) [m/s^2]"),
    "true_specific_force_y_mps2": (_F, "specific force, body y [m/s^2]"),
    "true_specific_force_z_mps2": (_F, "specific force, body z [m/s^2]"),
    "true_wind_n_mps": (_F, "total wind north: steady + turbulence [m/s]"),
    "true_wind_e_mps": (_F, "total wind east [m/s]"),
    "true_wind_d_mps": (_F, "total wind down [m/s]"),
    "true_wind_steady_n_mps": (_F, "steady wind north [m/s]"),
    "true_wind_steady_e_mps": (_F, "steady wind east [m/s]"),
    "true_wind_steady_d_mps": (_F, "steady wind down [m/s]"),
    "true_turb_p_radps": (_F, "rotational turbulence, body p [rad/s]"),
    "true_turb_q_radps": (_F, "rotational turbulence, body q [rad/s]"),
    "true_turb_r_radps": (_F, "rotational turbulence, body r [rad/s]"),
    # mission
    "mission_leg_index": (_I, "index of the mission leg being flown (its turn belongs to it)"),
    "mission_track_rad": (_F, "ground track asked for [rad]"),
    "mission_airspeed_mps": (_F, "airspeed asked for [m/s]"),
    "mission_altitude_m": (_F, "altitude held (NaN on a climb leg) [m]"),
    "mission_climb_rate_mps": (_F, "climb rate asked for (0 on a level leg) [m/s]"),
    "mission_settled": (_B, "truth label: inside the settled part of a straight leg (see flight.settled)"),
    "mission_kind": (_S, "truth label: straight (= settled), orbit, turn, manoeuvre (flight.settled)"),
    "mission_orbit_radius_m": (_F, "radius of the circle an orbit leg flies (NaN on a straight leg) [m]"),
    "mission_orbit_centre_n_m": (_F, "its centre, north of the start (NaN on a straight leg) [m]"),
    "mission_orbit_centre_e_m": (_F, "its centre, east of the start (NaN on a straight leg) [m]"),
}

SCHEMA: dict[str, Any] = {k: v[0] for k, v in _COLUMNS.items()}
COLUMN_DOCS: dict[str, str] = {k: v[1] for k, v in _COLUMNS.items()}
#: measured and logged, but no noise profile perturbs them: the gyro rates, the commands
RATE_AND_COMMAND_COLUMNS: tuple[str, ...] = ("p_radps", "q_radps", "r_radps", "elevator_cmd", "aileron_cmd",
                                             "rudder_cmd")
#: every measured signal of a log, in the log's column order: those a noise profile may
#: perturb (`sensors.profile.PERTURBABLE_COLUMNS`) and the rates and commands
MEASURED_COLUMNS: tuple[str, ...] = tuple(c for c in SCHEMA
                                          if c in PERTURBABLE_COLUMNS or c in RATE_AND_COMMAND_COLUMNS)
#: the autopilot's commands and the deflections they give: what a user's log often lacks. A log
#: may be written without them (``without_controls``: a simulated log thinned to what such a
#: log holds, benchmarks/thin_logs.py) and read without them; of the methods only the trim CNN
#: needs them (`flight.logs.requirements`)
CONTROL_COLUMNS: tuple[str, ...] = ("elevator_cmd", "aileron_cmd", "rudder_cmd", "throttle", "elevator_rad",
                                    "aileron_rad", "rudder_rad")
DERIVED_COLUMNS: tuple[str, ...] = ("track_rad", "gamma_rad", "ground_speed_mps", "u_b_mps", "v_b_mps",
                                    "w_b_mps")
TRUTH_COLUMNS: tuple[str, ...] = tuple(c for c in SCHEMA if c.startswith("true_"))
MISSION_COLUMNS: tuple[str, ...] = tuple(c for c in SCHEMA if c.startswith("mission_"))
#: measured column -> the truth it measures (what a noise-free log copies)
TRUTH_OF: dict[str, str] = {
    "airspeed_mps": "true_airspeed_mps", "v_n_mps": "true_v_n_mps", "v_e_mps": "true_v_e_mps",
    "v_d_mps": "true_v_d_mps", "phi_rad": "true_phi_rad", "theta_rad": "true_theta_rad",
    "psi_rad": "true_psi_rad", "altitude_m": "true_altitude_m", "p_radps": "true_p_radps",
    "q_radps": "true_q_radps", "r_radps": "true_r_radps", "elevator_rad": "true_elevator_rad",
    "aileron_rad": "true_aileron_rad", "rudder_rad": "true_rudder_rad"}


class LogError(InputError):
    """A file that is not a flight log of this schema (one line)."""


def validate(schema: Mapping[str, Any], *, where: str, without_controls: bool = False) -> None:
    """`LogError` unless ``schema`` holds every `SCHEMA` column with its dtype (but for
    `CONTROL_COLUMNS` with ``without_controls``, which must then be absent, all of them)."""
    if without_controls:
        kept = [c for c in CONTROL_COLUMNS if c in schema]
        if kept:
            raise LogError(f"{where}: a log without controls holds control column(s) {', '.join(kept)}")
    for col, dtype in SCHEMA.items():
        if without_controls and col in CONTROL_COLUMNS:
            continue
        if col not in schema:
            raise LogError(f"{where}: not a flight log: missing column {col!r}")
        if schema[col] != dtype:
            raise LogError(f"{where}: column {col!r} has dtype {schema[col]}, expected {dtype}")


def frame(columns: Mapping[str, Any]) -> pl.DataFrame:
    """A log frame with exactly the schema's columns, in schema order."""
    missing = [c for c in SCHEMA if c not in columns]
    if missing:
        raise ValueError(f"log is missing column(s): {', '.join(missing)}")
    return pl.DataFrame({c: columns[c] for c in SCHEMA}, schema=SCHEMA)


def log_bytes(df: pl.DataFrame, metadata: Mapping[str, Any], *, without_controls: bool = False) -> bytes:
    """The Parquet file of the log, in memory: what `write_log` writes (a worker's result,
    written by the client as it is: 7 MB for a default-mission flight where the frame
    pickles to 11 MB, and no encoding left for the client to do). ``without_controls``: a log
    that has none of `CONTROL_COLUMNS` (`validate`)."""
    validate(df.schema, where="log to write", without_controls=without_controls)
    meta = {"log_version": LOG_VERSION, **dict(metadata)}
    buf = io.BytesIO()
    df.select([c for c in SCHEMA if c in df.columns]).write_parquet(
        buf, metadata={METADATA_KEY: json.dumps(meta, sort_keys=True)})
    return buf.getvalue()


def write_log_bytes(data: bytes, path: str | os.PathLike) -> Path:
    """Write a log file's bytes (`log_bytes`) atomically (`wind_factory.fileio.atomic_path`:
    a file that exists is complete)."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        Path(tmp).write_bytes(data)
    return Path(path)


def write_log(df: pl.DataFrame, path: str | os.PathLike, metadata: Mapping[str, Any], *,
              without_controls: bool = False) -> Path:
    """Write atomically (`wind_factory.fileio.atomic_path`: a file that exists is complete)."""
    return write_log_bytes(log_bytes(df, metadata, without_controls=without_controls), path)


def log_files(path: str | os.PathLike) -> list[Path]:
    """A log file, or the ``*.parquet`` logs of a folder (sorted)."""
    path = Path(path)
    if path.is_dir():
        files = sorted(p for p in path.glob("*.parquet")
                       if not is_temp_name(p.name) and not p.name.startswith("."))
        if not files:
            raise LogError(f"{path}: no .parquet flight logs in this folder")
        return files
    if not path.is_file():
        raise LogError(f"{path}: no such log file or folder")
    return [path]


def read_log(path: str | os.PathLike, *, require_truth: bool = True) -> pl.DataFrame:
    """One or many flight logs (a file or a folder of them) as one frame. A log from a real
    flight (`flight.ulog`) lacks the truth: ``require_truth=False`` accepts that, checking
    the measured columns only, of which `CONTROL_COLUMNS` may be missing (a log that lacks
    them, `log_bytes`'s ``without_controls``)."""
    frames = []
    for f in log_files(path):
        try:
            schema = dict(pl.read_parquet_schema(f))
        except Exception as exc:  # polars raises its own error types for a non-Parquet file
            raise LogError(f"{f}: not a Parquet file ({' '.join(str(exc).split())[:120]})") from None
        if require_truth:
            validate(schema, where=str(f))
        else:
            for col in ("flight_id", "time_s") + MEASURED_COLUMNS:
                if col not in schema and col not in CONTROL_COLUMNS:
                    raise LogError(f"{f}: not a flight log: missing column {col!r}")
        frames.append(pl.read_parquet(f))
    return pl.concat(frames, how="diagonal_relaxed") if len(frames) > 1 else frames[0]


def read_log_metadata(path: str | os.PathLike) -> dict[str, Any]:
    raw = pl.read_parquet_metadata(Path(path))
    if METADATA_KEY not in raw:
        raise LogError(f"{path}: no {METADATA_KEY!r} metadata in the Parquet footer")
    return json.loads(raw[METADATA_KEY])


def schema_doc() -> str:
    w = max(len(c) for c in SCHEMA)
    return "\n".join(f"{c:<{w}}  {str(SCHEMA[c]):<8}  {COLUMN_DOCS[c]}" for c in SCHEMA)


def flights(df: pl.DataFrame) -> Iterable[tuple[int, pl.DataFrame]]:
    """(flight_id, that flight's rows sorted by time) for every flight in ``df``."""
    for fid in sorted(df["flight_id"].unique().to_list()):
        yield int(fid), df.filter(pl.col("flight_id") == fid).sort("time_s")
