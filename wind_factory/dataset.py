"""The trim dataset's on-disk format: one Parquet file, one row per sampled trim.

`SCHEMA` is the single source of truth (column -> polars dtype), `COLUMN_DOCS` the unit
and meaning of every column; `ENGINE_COLUMNS` the per-engine columns a dataset of an
airframe with engine state carries besides them. Failed trims are kept (``converged`` False, trim columns
usually NaN, ``fail_reason`` set). Angles are radians, speeds m/s, accelerations SI.

File-level key-value metadata (Parquet footer) holds one JSON document under the key
`METADATA_KEY`: package version and git commit, library versions, the sampling config and
seed, the aircraft name and sha256 of its XML, backend, fidelity, creation time.

    df = read_dataset("data/maraal_jsbsim_full_sideslip_s0.parquet")
    meta = read_metadata("data/maraal_jsbsim_full_sideslip_s0.parquet")
"""

from __future__ import annotations

import json
import math
import operator
import os
import re
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from .fileio import atomic_path


class _LazyPolars:
    """polars, imported at its first use: a trim worker that hands its rows back as columns
    (`columns_from_rows`) never imports it (~0.2-0.4 s of a worker's start-up)."""

    def __getattr__(self, name: str) -> Any:
        import polars
        globals()["pl"] = polars
        return getattr(polars, name)


pl: Any = _LazyPolars()

SCHEMA_VERSION = 4
#: Columns renamed since earlier schema versions: old name -> new name (version 1 -> 2).
RENAMED_COLUMNS: dict[str, str] = {"heading_rad": "track_rad"}
#: Columns added in version 3 that a reader derives for older files: the ground velocity NED,
#: rotated out of the body velocity by the attitude (exactly what `TrimResult.as_row` writes).
GROUND_VELOCITY_COLUMNS: tuple[str, ...] = ("v_n_mps", "v_e_mps", "v_d_mps")
#: Columns added in version 4 (turning trims): a reader derives them for older files, whose
#: rows are all straight trims (turn rate and body rates 0, gamma_air from the velocities).
TURN_COLUMNS: tuple[str, ...] = ("gamma_air_rad", "turn_rate_radps", "p_radps", "q_radps", "r_radps")
METADATA_KEY = "wind_factory"

#: column -> (polars dtype name, unit / meaning)
_COLUMNS: dict[str, tuple[Any, str]] = {
    # identity
    "sample_id": ("Int64", "index of the sample, 0..N-1; its random draws depend only on (seed, sample_id)"),
    "aircraft": ("String", "aircraft name (e.g. 'maraal')"),
    "backend": ("String", "'jsbsim' or 'inhouse'"),
    "fidelity": ("String", "'full' or 'paper'"),
    "lateral_mode": ("String", "'sideslip' (nose on track, bank free), 'crab' (wings level, beta = 0) "
                     "or 'coordinated' (a steady coordinated turn: beta = 0, bank free; since schema "
                     "version 4)"),
    # spec (what was asked)
    "airspeed_mps": ("Float64", "true airspeed V [m/s]"),
    "altitude_m": ("Float64", "geometric altitude above sea level h [m]"),
    "gamma_rad": ("Float64", "ground-referenced flight-path angle [rad] (asked for a straight trim; the "
                  "result for a turn)"),
    "gamma_air_rad": ("Float64", "air-relative flight-path angle [rad] (asked for a turn; the result for a "
                      "straight trim). Since schema version 4"),
    "turn_rate_radps": ("Float64", "heading rate omega of a coordinated turn [rad/s], positive turning "
                        "right (0: straight). Since schema version 4"),
    "track_rad": ("Float64", "ground track chi, clockwise from north [rad] (= psi_rad in sideslip "
                  "mode; in crab mode psi_rad differs; a turn's results). Named heading_rad in schema "
                  "version 1"),
    "wind_n_mps": ("Float64", "wind north component, direction the air moves [m/s]"),
    "wind_e_mps": ("Float64", "wind east component, direction the air moves [m/s]"),
    "wind_d_mps": ("Float64", "wind down component (positive = sinking air) [m/s]"),
    # trim (what came back)
    "elevator_rad": ("Float64", "elevator deflection [rad]"),
    "aileron_rad": ("Float64", "aileron deflection [rad]"),
    "rudder_rad": ("Float64", "rudder deflection [rad]"),
    "throttle": ("Float64", "throttle setting [0..1]"),
    "elevator_cmd": ("Float64", "normalised elevator command [-1..1]"),
    "aileron_cmd": ("Float64", "normalised aileron command [-1..1]"),
    "rudder_cmd": ("Float64", "normalised rudder command [-1..1]"),
    "alpha_rad": ("Float64", "angle of attack [rad]"),
    "beta_rad": ("Float64", "sideslip angle [rad]"),
    "theta_rad": ("Float64", "pitch angle [rad]"),
    "phi_rad": ("Float64", "bank angle [rad]"),
    "psi_rad": ("Float64", "yaw angle (true heading of the nose) [rad]"),
    "u_b_mps": ("Float64", "body-axis velocity relative to the ground (JSBSim u/v/w), x [m/s]"),
    "v_b_mps": ("Float64", "body-axis velocity relative to the ground (JSBSim u/v/w), y [m/s]"),
    "w_b_mps": ("Float64", "body-axis velocity relative to the ground (JSBSim u/v/w), z [m/s]"),
    "ground_speed_mps": ("Float64", "ground speed |V_ground|, 3-D magnitude [m/s]"),
    "p_radps": ("Float64", "body roll rate, omega (-sin theta) [rad/s] (0 for straight trims). Since schema "
                "version 4"),
    "q_radps": ("Float64", "body pitch rate, omega sin phi cos theta [rad/s]. Since schema version 4"),
    "r_radps": ("Float64", "body yaw rate, omega cos phi cos theta [rad/s]. Since schema version 4"),
    "v_n_mps": ("Float64", "ground velocity north (GNSS velocity; C_nb (u_b, v_b, w_b)) [m/s]. "
                            "Since schema version 3"),
    "v_e_mps": ("Float64", "ground velocity east [m/s]. Since schema version 3"),
    "v_d_mps": ("Float64", "ground velocity down (positive = descending) [m/s]. Since schema version 3"),
    "latitude_deg": ("Float64", "geodetic latitude of the trim [deg]"),
    "longitude_deg": ("Float64", "longitude of the trim [deg]"),
    # diagnostics
    "converged": ("Boolean", "trim met the solver's tolerance"),
    "residual_max": ("Float64", "max |residual| over the six accelerations (inf if any is NaN)"),
    "fail_reason": ("String", "why the trim failed; null when converged"),
    "solve_time_s": ("Float64", "wall time of the solve [s] (the only non-reproducible column)"),
    "residual_udot_mps2": ("Float64", "residual body x acceleration [m/s^2]"),
    "residual_vdot_mps2": ("Float64", "residual body y acceleration [m/s^2]"),
    "residual_wdot_mps2": ("Float64", "residual body z acceleration [m/s^2]"),
    "residual_pdot_radps2": ("Float64", "residual roll acceleration [rad/s^2]"),
    "residual_qdot_radps2": ("Float64", "residual pitch acceleration [rad/s^2]"),
    "residual_rdot_radps2": ("Float64", "residual yaw acceleration [rad/s^2]"),
    "iterations": ("Int64", "solver iterations (0 if the solver does not count them)"),
    "method": ("String", "trim algorithm actually used (e.g. 'root', 'jsbsim')"),
}

#: Per-engine columns, ``i`` the engine's index (0, 1, ...): what replaying a trim needs
#: besides its controls and state, for airframes whose engines have a state of their own
#: (a propeller's speed, a variable-pitch propeller's blade angle; `TrimResult.engines`).
#: Such a dataset has them in every row (NaN where the trim failed); others (Maraal: a
#: motor on a 'direct' thruster, no state) have none. How the engines were flown (mixture,
#: propeller lever, start-up) is in the metadata under 'engines'.
ENGINE_COLUMNS: dict[str, tuple[Any, str]] = {
    "rpm": ("Float64", "engine {i}'s propeller speed at the trim [rpm] (propeller engines)"),
    "thrust_n": ("Float64", "engine {i}'s thrust along its thruster axis at the trim [N]"),
    "blade_angle_deg": ("Float64", "engine {i}'s propeller blade angle at the trim [deg] "
                                    "(variable-pitch propellers)"),
}
_ENGINE_COLUMN_RE = re.compile(r"^engine(\d+)_(" + "|".join(ENGINE_COLUMNS) + r")$")


def engine_column(i: int, quantity: str) -> str:
    """The column of engine ``i``'s ``quantity`` (a key of `ENGINE_COLUMNS`): engine0_rpm."""
    if quantity not in ENGINE_COLUMNS:
        raise KeyError(f"no per-engine column {quantity!r}")
    return f"engine{int(i)}_{quantity}"


def engine_columns(columns: Iterable[str]) -> list[str]:
    """The per-engine columns among ``columns``, by engine, then in `ENGINE_COLUMNS` order."""
    order = list(ENGINE_COLUMNS)
    hits = [(int(m.group(1)), order.index(m.group(2)), c) for c in columns
            for m in [_ENGINE_COLUMN_RE.match(c)] if m]
    return [c for *_, c in sorted(hits)]


#: Prefix of the airframe-randomisation columns: ``param:<property path>`` holds the value of
#: that airframe parameter the sample was trimmed with (SI; `wind_factory.randomise`).
PARAM_PREFIX = "param:"


def param_columns(columns: Iterable[str]) -> list[str]:
    """The ``param:`` columns among ``columns``, in their order."""
    return list(dict.fromkeys(c for c in columns if c.startswith(PARAM_PREFIX)))


def column_docs(columns: Iterable[str]) -> dict[str, str]:
    """Unit and meaning of ``columns`` (schema, per-engine and parameter ones), in that order."""
    cols = list(columns)
    out = {c: COLUMN_DOCS[c] for c in COLUMNS if c in cols}
    for c in engine_columns(cols):
        i, q = _ENGINE_COLUMN_RE.match(c).groups()
        out[c] = ENGINE_COLUMNS[q][1].format(i=i)
    for c in param_columns(cols):
        out[c] = (f"airframe parameter {c[len(PARAM_PREFIX):]} this sample was trimmed with "
                  f"(airframe randomisation; SI, as the property declares it)")
    return out


#: The dataset's columns, in file order (`SCHEMA` without polars)
COLUMNS: tuple[str, ...] = tuple(_COLUMNS)
#: column -> unit / meaning
COLUMN_DOCS: dict[str, str] = {k: v[1] for k, v in _COLUMNS.items()}
#: Columns that legitimately differ between two runs of the same config.
TIMING_COLUMNS: tuple[str, ...] = ("solve_time_s",)


def schema_dtypes() -> dict[str, Any]:
    """`SCHEMA` (column -> polars dtype, in file order), made at the first call (polars
    imported then)."""
    got = globals().get("SCHEMA")
    if got is None:
        got = globals()["SCHEMA"] = {k: getattr(pl, v[0]) for k, v in _COLUMNS.items()}
    return got


def __getattr__(name: str) -> Any:
    """``SCHEMA``: the dataset schema, column -> polars dtype, in file order (`schema_dtypes`)."""
    if name == "SCHEMA":
        return schema_dtypes()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _column_values(values: list, kind: str) -> Any:
    """A numpy array of a numeric or boolean column's values (a list where one is None,
    so that polars keeps it as a null, as from the list); string columns stay lists."""
    if kind == "String" or None in values:
        return values
    return np.array(values, dtype={"Float64": np.float64, "Int64": np.int64, "Boolean": np.bool_}[kind])


_SCHEMA_ITEMS = operator.itemgetter(*COLUMNS)


def columns_from_rows(rows: Iterable[Mapping[str, Any]]) -> dict[str, Any]:
    """Rows (dicts with at least the schema's columns) -> the dataset's columns (numpy
    arrays; lists for strings), in schema order, then the per-engine and parameter columns
    any row has (NaN in rows without them), without polars: what a worker hands back
    (`frame_from_columns` makes the frame). Raises ValueError naming a missing column."""
    rows = list(rows)
    if rows:
        missing = [c for c in COLUMNS if c not in rows[0]]
        if missing:
            raise ValueError(f"row is missing column(s): {', '.join(missing)}")
    nan = math.nan
    try:  # every row has every schema column (as_row's rows): one C-level pass per row
        values = list(zip(*map(_SCHEMA_ITEMS, rows), strict=True)) if rows else [()] * len(COLUMNS)
    except KeyError:
        values = [[r.get(c, nan) for r in rows] for c in COLUMNS]
    cols = {c: _column_values(list(v), _COLUMNS[c][0]) for c, v in zip(COLUMNS, values, strict=True)}
    extra: list[str] = []
    n = len(COLUMNS)
    if any(len(r) != n for r in rows):  # per-engine or parameter columns (or a row short of one)
        extra = engine_columns({c for r in rows for c in r}) + param_columns(c for r in rows for c in r)
    cols.update({c: _column_values([r.get(c, nan) for r in rows], "Float64") for c in extra})
    return cols


def frame_from_columns(columns: Mapping[str, Any]) -> pl.DataFrame:
    """`columns_from_rows`'s columns -> a DataFrame with the dataset's dtypes, in that order."""
    return pl.DataFrame(dict(columns), schema=dataset_schema(columns))


def frame_from_rows(rows: Iterable[Mapping[str, Any]]) -> pl.DataFrame:
    """Rows (dicts with at least the schema's columns) -> a DataFrame with exactly the
    schema's columns and dtypes, in schema order, then the per-engine columns any row has
    (NaN in rows without them). Raises ValueError naming a missing column."""
    return frame_from_columns(columns_from_rows(rows))


def dataset_schema(columns: Iterable[str]) -> dict[str, Any]:
    """Column -> dtype of a dataset with these columns: the schema, then its per-engine ones."""
    columns = list(columns)
    return {**schema_dtypes(), **{c: pl.Float64 for c in engine_columns(columns) + param_columns(columns)}}


def validate_schema(schema: Mapping[str, Any], *, where: str = "dataset") -> None:
    """Raise ValueError naming the first missing or mistyped column (per-engine columns
    are optional, but Float64 where present)."""
    for col, dtype in dataset_schema(schema).items():
        if col not in schema:
            raise ValueError(f"{where}: missing column {col!r}")
        got = schema[col]
        if got != dtype:
            raise ValueError(f"{where}: column {col!r} has dtype {got}, expected {dtype}")


def read_dataset(path: str | os.PathLike, *, lazy: bool = False) -> pl.DataFrame | pl.LazyFrame:
    """Read a dataset written by the factory and validate its schema (missing or mistyped
    column -> ValueError naming it). Extra columns are kept. ``lazy=True`` returns a
    LazyFrame (schema checked from the file footer, nothing else read). Files of an earlier
    schema version are read under today's column names (`RENAMED_COLUMNS`), with the
    ground velocity derived where they lack it (`GROUND_VELOCITY_COLUMNS`)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no dataset at {path}")
    schema = dict(pl.read_parquet_schema(path))
    renames = {old: new for old, new in RENAMED_COLUMNS.items() if old in schema and new not in schema}
    schema = {renames.get(c, c): t for c, t in schema.items()}
    frame = pl.scan_parquet(path).rename(renames)
    missing_v = [c for c in GROUND_VELOCITY_COLUMNS if c not in schema]
    if missing_v and all(c in schema for c in _BODY_VELOCITY_AND_ATTITUDE):
        frame = frame.with_columns(ground_velocity_exprs())
        schema.update({c: pl.Float64 for c in missing_v})
    missing_t = [c for c in TURN_COLUMNS if c not in schema]
    needed = (*GROUND_VELOCITY_COLUMNS, "wind_n_mps", "wind_e_mps", "wind_d_mps")
    if missing_t and all(c in schema for c in needed):
        frame = frame.with_columns(straight_turn_exprs())
        schema.update({c: pl.Float64 for c in missing_t})
    validate_schema(schema, where=str(path))
    return frame if lazy else frame.collect()


_BODY_VELOCITY_AND_ATTITUDE = ("u_b_mps", "v_b_mps", "w_b_mps", "phi_rad", "theta_rad", "psi_rad")


def ground_velocity_exprs() -> list[pl.Expr]:
    """Polars expressions for `GROUND_VELOCITY_COLUMNS` from the body velocity and the
    attitude: v_ned = C_nb v_b (3-2-1 Euler angles, `frames.body_to_ned_components`)."""
    u, v, w = (pl.col(c) for c in ("u_b_mps", "v_b_mps", "w_b_mps"))
    cf, sf = pl.col("phi_rad").cos(), pl.col("phi_rad").sin()
    ct, st = pl.col("theta_rad").cos(), pl.col("theta_rad").sin()
    cs, ss = pl.col("psi_rad").cos(), pl.col("psi_rad").sin()
    return [(ct * cs * u + (sf * st * cs - cf * ss) * v + (cf * st * cs + sf * ss) * w).alias("v_n_mps"),
            (ct * ss * u + (sf * st * ss + cf * cs) * v + (cf * st * ss - sf * cs) * w).alias("v_e_mps"),
            (-st * u + sf * ct * v + cf * ct * w).alias("v_d_mps")]


def straight_turn_exprs() -> list[pl.Expr]:
    """`TURN_COLUMNS` of a straight trim (what `TrimResult.as_row` writes for one): rates 0,
    gamma_air = atan2(-(v_d - W_d), |(v_n - W_n, v_e - W_e)|)."""
    an, ae = pl.col("v_n_mps") - pl.col("wind_n_mps"), pl.col("v_e_mps") - pl.col("wind_e_mps")
    ad = pl.col("v_d_mps") - pl.col("wind_d_mps")
    return [pl.arctan2(-ad, (an * an + ae * ae).sqrt()).alias("gamma_air_rad"),
            *(pl.lit(0.0).alias(c) for c in TURN_COLUMNS[1:])]


def read_metadata(path: str | os.PathLike) -> dict[str, Any]:
    """The dataset's file-level metadata (the JSON document the factory wrote) as a dict.
    Raises ValueError when the file carries no wind-factory metadata."""
    raw = pl.read_parquet_metadata(Path(path))
    if METADATA_KEY not in raw:
        raise ValueError(f"{path}: no {METADATA_KEY!r} metadata in the Parquet footer")
    return json.loads(raw[METADATA_KEY])


def write_dataset(df: pl.DataFrame, path: str | os.PathLike, metadata: Mapping[str, Any]) -> None:
    """Write `df` (validated against `SCHEMA`; its per-engine columns kept) to `path` with
    `metadata` (JSON-serialisable)
    in the footer, atomically (`fileio.atomic_path`: an existing file is replaced only by a
    complete one)."""
    validate_schema(df.schema, where="frame to write")
    footer = {METADATA_KEY: json.dumps(dict(metadata), sort_keys=True)}
    with atomic_path(path) as tmp:
        df.select(list(dataset_schema(df.columns))).write_parquet(tmp, metadata=footer)


def comparable(df: pl.DataFrame, *, ignore: Iterable[str] = TIMING_COLUMNS) -> pl.DataFrame:
    """`df` sorted by sample_id without the timing columns: two runs of one config give
    frames for which ``comparable(a).equals(comparable(b))``."""
    ignore = set(ignore)
    return df.sort("sample_id").select([c for c in df.columns if c not in ignore])


def schema_doc() -> str:
    """A text table of the schema (column, dtype, meaning), the per-engine columns last."""
    rows = [(c, schema_dtypes()[c], COLUMN_DOCS[c]) for c in COLUMNS]
    rows += [(f"engine{{i}}_{q}", t, doc.format(i="i") + " (airframes with engine state)")
             for q, (t, doc) in ENGINE_COLUMNS.items()]
    w = max(len(r[0]) for r in rows)
    return "\n".join(f"{c:<{w}}  {str(t):<8}  {doc}" for c, t, doc in rows)
