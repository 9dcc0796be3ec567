"""Reading and validating trim tables for the CNN, and the train/val/test split.

The dataset factory writes one Parquet row per steady trim; :data:`TRIM_SCHEMA` is its
schema (`wind_factory.dataset.SCHEMA`). Only the columns the CNN needs are read and checked: a missing column,
a column of the wrong type or an unreadable file raise :class:`DataError`, whose message
is one line meant for the user (the command-line tools print it and exit with code 2).

The split is by ``sample_id`` (all rows of one sample land in the same part), seeded, and
follows the paper (Section 4.2, docs/paper-departures.md §8): 15 % of the samples for test, then 15 % of
the rest for validation.
"""
from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import polars as pl

from cnn.columns import CONVERGED_COLUMN, ID_COLUMN, INPUT_COLUMNS, OUTPUT_COLUMNS
from wind_factory.dataset import GROUND_VELOCITY_COLUMNS, SCHEMA, ground_velocity_exprs
from wind_factory.errors import InputError

__all__ = [
    "TRIM_SCHEMA",
    "DataError",
    "TrimTable",
    "Split",
    "read_table",
    "check_columns",
    "load_trim_frame",
    "load_trim_table",
    "split_by_sample_id",
    "write_split",
    "read_split",
    "content_sha256",
    "draws_sha256",
]

#: The dataset factory's columns and their types: `wind_factory.dataset.SCHEMA` itself (the
#: one definition; units in the names, floats are float64).
TRIM_SCHEMA: dict[str, pl.DataType] = dict(SCHEMA)

#: Columns a training table may be filtered on (``--aircraft`` etc.).
FILTER_COLUMNS: tuple[str, ...] = ("aircraft", "backend", "fidelity", "lateral_mode")


class DataError(InputError):
    """A problem with an input table; the message is a single line for the user."""


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def _kind_ok(dtype: pl.DataType, kind: str) -> bool:
    if kind == "numeric":  # floats, or integers that cast to float exactly enough
        return dtype.is_float() or dtype.is_integer()
    if kind == "integer":
        return dtype.is_integer()
    if kind == "boolean":
        return dtype == pl.Boolean
    if kind == "string":
        return dtype == pl.String or isinstance(dtype, (pl.Categorical, pl.Enum))
    raise ValueError(f"unknown column kind {kind!r}")


def _scan(path: Path) -> pl.LazyFrame:
    suffix = path.suffix.lower()
    if suffix in (".parquet", ".pq"):
        return pl.scan_parquet(path)
    if suffix == ".csv":
        return pl.scan_csv(path, infer_schema_length=10_000)
    raise DataError(f"{path}: unsupported file type {path.suffix!r} (expected .parquet or .csv)")


def read_table(path: str | Path, *, required: Mapping[str, str],
               optional: Sequence[str] = ()) -> pl.DataFrame:
    """Read the ``required`` (and present ``optional``) columns of a Parquet or CSV file.

    ``required`` maps column name to kind: ``"numeric"``, ``"integer"``, ``"boolean"`` or
    ``"string"``. Raises :class:`DataError` naming every missing column and every column of
    the wrong type.
    """
    path = Path(path)
    if not path.exists():
        raise DataError(f"{path}: no such file")
    if not path.is_file():
        raise DataError(f"{path}: not a file")
    try:
        lazy = _scan(path)
        schema = lazy.collect_schema()
    except DataError:
        raise
    except Exception as exc:  # polars raises several types for unreadable files
        raise DataError(f"{path}: cannot read table ({_one_line(exc)})") from None
    wanted = set(required) | set(optional)
    derivable = [c for c in GROUND_VELOCITY_COLUMNS if c in wanted and c not in schema]
    if derivable and all(c in schema
                         for c in ("u_b_mps", "v_b_mps", "w_b_mps", "phi_rad", "theta_rad", "psi_rad")):
        # a dataset older than schema version 3: its ground velocity from body velocity and attitude
        lazy = lazy.with_columns([e for e in ground_velocity_exprs() if e.meta.output_name() in derivable])
        schema = lazy.collect_schema()
    check_columns(schema, required=required, source=str(path))
    columns = list(dict.fromkeys(list(required) + [c for c in optional if c in schema and c not in required]))
    try:
        return lazy.select(columns).collect()
    except Exception as exc:
        raise DataError(f"{path}: cannot read table ({_one_line(exc)})") from None


def check_columns(schema: Mapping[str, pl.DataType], *, required: Mapping[str, str],
                  source: str = "table") -> None:
    """Raise :class:`DataError` listing missing columns and columns of the wrong kind."""
    missing = [c for c in required if c not in schema]
    wrong = [f"{c} ({schema[c]}, expected {kind})" for c, kind in required.items()
             if c in schema and not _kind_ok(schema[c], kind)]
    problems = []
    if missing:
        problems.append("missing columns: " + ", ".join(missing))
    if wrong:
        problems.append("wrong dtypes: " + ", ".join(wrong))
    if problems:
        raise DataError(f"{source}: " + "; ".join(problems))


@dataclass(frozen=True)
class TrimTable:
    """Converged trims as float64 arrays, inputs and outputs in the paper's order."""

    sample_id: np.ndarray  # int64 [N]
    inputs: np.ndarray  # float64 [N, 8]
    outputs: np.ndarray  # float64 [N, 3]
    input_columns: tuple[str, ...]
    output_columns: tuple[str, ...]
    n_rows_read: int
    n_not_converged: int
    n_filtered_out: int
    n_non_finite: int
    notes: tuple[str, ...] = ()

    def __len__(self) -> int:
        return int(self.sample_id.shape[0])


def load_trim_frame(
    path: str | Path,
    *,
    input_columns: Sequence[str] = INPUT_COLUMNS,
    output_columns: Sequence[str] = OUTPUT_COLUMNS,
    filters: Mapping[str, str | None] | None = None,
    optional: Sequence[str] = (),
) -> tuple[pl.DataFrame, dict]:
    """Converged trims as a polars frame: ``sample_id``, the inputs and outputs (float64,
    finite), the present ``optional`` columns (as read) and the filter columns. Returns the
    frame and the counts and notes `TrimTable` carries (keys ``n_rows_read``,
    ``n_not_converged``, ``n_filtered_out``, ``n_non_finite``, ``notes``).

    Keeps rows with ``converged`` true, then applies ``filters`` (column -> required
    value, e.g. ``{"aircraft": "maraal"}``; ``None`` values are ignored), then drops rows
    with a non-finite input or output (counted in ``n_non_finite``). Raises
    :class:`DataError` if no row is left.
    """
    filters = {k: v for k, v in (filters or {}).items() if v is not None}
    required: dict[str, str] = {ID_COLUMN: "integer", CONVERGED_COLUMN: "boolean"}
    required.update({c: "numeric" for c in input_columns})
    required.update({c: "numeric" for c in output_columns})
    required.update({c: "string" for c in filters})
    df = read_table(path, required=required, optional=tuple(FILTER_COLUMNS) + tuple(optional))
    n_rows = df.height
    df = df.filter(pl.col(CONVERGED_COLUMN).fill_null(False))
    n_not_converged = n_rows - df.height
    if df.height == 0:
        raise DataError(f"{path}: no converged rows (of {n_rows})")
    n_before = df.height
    for column, value in filters.items():
        df = df.filter(pl.col(column).cast(pl.String) == value)
    n_filtered = n_before - df.height
    if df.height == 0:
        raise DataError(f"{path}: no converged rows match "
                        + ", ".join(f"{k}={v}" for k, v in filters.items()))
    notes = []
    for column in FILTER_COLUMNS:
        if column in df.columns and column not in filters:
            values = sorted(str(v) for v in df.get_column(column).unique().to_list())
            if len(values) > 1:
                notes.append(f"{column} has {len(values)} values ({', '.join(values[:5])}); "
                             f"training on all of them (filter with --{column.replace('_', '-')})")
    numeric = list(dict.fromkeys(list(input_columns) + list(output_columns)))
    df = df.with_columns([pl.col(c).cast(pl.Float64) for c in numeric])
    finite = pl.all_horizontal([pl.col(c).is_finite().fill_null(False) for c in numeric])
    n_before = df.height
    df = df.filter(finite & pl.col(ID_COLUMN).is_not_null())
    n_non_finite = n_before - df.height
    if df.height == 0:
        raise DataError(f"{path}: no converged rows with finite inputs and outputs")
    if n_non_finite:
        notes.append(f"dropped {n_non_finite} converged rows with non-finite or null values")
    df = df.with_columns(pl.col(ID_COLUMN).cast(pl.Int64))
    info = {"n_rows_read": n_rows, "n_not_converged": n_not_converged, "n_filtered_out": n_filtered,
            "n_non_finite": n_non_finite, "notes": tuple(notes)}
    return df, info


def load_trim_table(
    path: str | Path,
    *,
    input_columns: Sequence[str] = INPUT_COLUMNS,
    output_columns: Sequence[str] = OUTPUT_COLUMNS,
    filters: Mapping[str, str | None] | None = None,
) -> TrimTable:
    """Load converged trims for training as arrays (`load_trim_frame`, then the input and
    output columns as float64)."""
    df, info = load_trim_frame(path, input_columns=input_columns, output_columns=output_columns,
                               filters=filters)
    return TrimTable(
        sample_id=df.get_column(ID_COLUMN).to_numpy(),
        inputs=df.select(list(input_columns)).to_numpy().astype(np.float64, copy=False),
        outputs=df.select(list(output_columns)).to_numpy().astype(np.float64, copy=False),
        input_columns=tuple(input_columns),
        output_columns=tuple(output_columns),
        **info,
    )


@dataclass(frozen=True)
class Split:
    """Disjoint sets of ``sample_id`` values (each sorted ascending)."""

    train_ids: np.ndarray
    val_ids: np.ndarray
    test_ids: np.ndarray
    seed: int
    test_fraction: float
    val_fraction: float

    def masks(self, sample_id: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Boolean row masks (train, val, test) for an array of row ``sample_id`` values."""
        return (np.isin(sample_id, self.train_ids), np.isin(sample_id, self.val_ids),
                np.isin(sample_id, self.test_ids))

    def to_dict(self) -> dict:
        return {
            "by": ID_COLUMN,
            "seed": self.seed,
            "test_fraction": self.test_fraction,
            "val_fraction_of_rest": self.val_fraction,
            "n_train": int(self.train_ids.size),
            "n_val": int(self.val_ids.size),
            "n_test": int(self.test_ids.size),
            "train": self.train_ids.tolist(),
            "val": self.val_ids.tolist(),
            "test": self.test_ids.tolist(),
        }


def split_by_sample_id(
    sample_id: np.ndarray, *, seed: int, test_fraction: float = 0.15, val_fraction: float = 0.15
) -> Split:
    """Split the distinct ``sample_id`` values: ``test_fraction`` for test, then
    ``val_fraction`` of the remainder for validation, the rest for training.

    Counts are rounded to the nearest integer; each part gets at least one sample.
    Deterministic for a given seed and set of ids (the row order does not matter).
    """
    if not (0.0 < test_fraction < 1.0 and 0.0 < val_fraction < 1.0):
        raise ValueError("fractions must lie strictly between 0 and 1")
    ids = np.unique(np.asarray(sample_id, dtype=np.int64))
    n = ids.size
    if n < 3:
        raise DataError(f"need at least 3 distinct sample_id values to split, got {n}")
    n_test = min(max(1, int(math.floor(test_fraction * n + 0.5))), n - 2)
    n_val = min(max(1, int(math.floor(val_fraction * (n - n_test) + 0.5))), n - n_test - 1)
    perm = np.random.default_rng(seed).permutation(n)
    test = np.sort(ids[perm[:n_test]])
    val = np.sort(ids[perm[n_test:n_test + n_val]])
    train = np.sort(ids[perm[n_test + n_val:]])
    return Split(train, val, test, seed=int(seed), test_fraction=float(test_fraction),
                 val_fraction=float(val_fraction))


def write_split(split: Split, path: str | Path) -> None:
    Path(path).write_text(json.dumps(split.to_dict()) + "\n")


def read_split(path: str | Path) -> Split:
    d = json.loads(Path(path).read_text())
    return Split(np.asarray(d["train"], dtype=np.int64), np.asarray(d["val"], dtype=np.int64),
                 np.asarray(d["test"], dtype=np.int64), seed=int(d["seed"]),
                 test_fraction=float(d["test_fraction"]), val_fraction=float(d["val_fraction_of_rest"]))


def content_sha256(df: pl.DataFrame, input_columns: Sequence[str]) -> str:
    """sha256 of what a model learns from a trim frame: ``sample_id``, the wind and
    ``input_columns`` (each as float64 bytes under its name, columns in sorted order), rows
    sorted by all of them, so that the hash depends on the rows' content only (not on row
    order, file format, timing columns or creation time). `cnn.train` records it for the
    rows it trained on; `evaluation.report` compares it to tell the training data from a
    held-out dataset."""
    import hashlib

    cols = sorted({ID_COLUMN, *OUTPUT_COLUMNS, *input_columns})
    frame = df.select([pl.col(c).cast(pl.Float64) for c in cols]).sort(cols)
    h = hashlib.sha256()
    for c in cols:
        h.update(c.encode() + b"\0")
        h.update(np.ascontiguousarray(frame.get_column(c).to_numpy(), dtype="<f8").tobytes())
    return h.hexdigest()


#: the dataset metadata that fixes which sample a ``sample_id`` is (`draws_sha256`)
DRAW_KEYS = ("seed", "sampling", "aircraft", "backend", "fidelity", "randomise", "lateral_mode")


def draws_sha256(path: str | Path) -> str | None:
    """sha256 of the factory metadata that decides what sample ``i`` is (`DRAW_KEYS`: the
    seed, the sampling ranges, the airframe, backend, level and randomisation): two datasets
    with the same value hold the same sample under the same ``sample_id`` (sample i depends
    only on seed and i), whatever their sizes. None for a file without factory metadata."""
    import hashlib

    from wind_factory.dataset import read_metadata

    try:
        meta = read_metadata(path)
    except (ValueError, OSError):
        return None
    key = {k: meta.get(k) for k in DRAW_KEYS}
    return hashlib.sha256(json.dumps(key, sort_keys=True, default=str).encode()).hexdigest()
