"""The two datasets a domain-shift check compares: reading, validating and pairing them.

A and B are datasets of the factory's schema (`wind_factory.dataset`, the one definition).
Paired mode needs them built from the same specs (same seed and sampling config, the same
sample ids, the spec columns equal row by row); `check_same_specs` refuses anything else.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from cnn.columns import INPUT_COLUMNS, OUTPUT_COLUMNS
from wind_factory import dataset as ds
from wind_factory.errors import InputError

__all__ = ["ShiftInputError", "one_line", "Source", "SourceInfo", "load_source", "check_same_specs",
           "FEATURES", "TARGETS", "SPEC_FLOAT_COLUMNS", "SPEC_COLUMNS", "META_SPEC_KEYS"]

#: The CNN's inputs, in its order.
FEATURES: tuple[str, ...] = tuple(INPUT_COLUMNS)
#: The CNN's targets.
TARGETS: tuple[str, ...] = tuple(OUTPUT_COLUMNS)
#: Columns that hold the spec (what was asked); equal row by row in paired datasets.
SPEC_FLOAT_COLUMNS: tuple[str, ...] = ("airspeed_mps", "altitude_m", "gamma_rad", "track_rad",
                                       "wind_n_mps", "wind_e_mps", "wind_d_mps", "latitude_deg",
                                       "longitude_deg")
SPEC_COLUMNS: tuple[str, ...] = SPEC_FLOAT_COLUMNS + ("lateral_mode",)
#: Metadata keys that fix the specs (the factory writes them).
META_SPEC_KEYS: tuple[str, ...] = ("seed", "samples", "sampling")
#: Spec columns of paired datasets agree to this relative tolerance (they are written from
#: the same float64 draws; the tolerance only absorbs a CSV round trip).
SPEC_ATOL = 1e-9


class ShiftInputError(InputError):
    """Bad input (missing file, schema, specs that differ, options); exit 2, one line."""


def one_line(exc: BaseException | str) -> str:
    """An exception (or text) as one line: white space folded, the type name if empty."""
    text = " ".join(str(exc).split())
    return text or (type(exc).__name__ if isinstance(exc, BaseException) else "")


@dataclass
class Source:
    """One dataset: the frame sorted by sample_id, its metadata (or None), and which rows
    are usable (converged, with finite inputs and outputs)."""

    key: str  # "A" or "B"
    path: Path
    df: pl.DataFrame
    meta: dict[str, Any] | None
    usable: np.ndarray  # bool [N]
    name: str = ""

    @property
    def ids(self) -> np.ndarray:
        return self.df["sample_id"].to_numpy()

    def x(self, mask: np.ndarray | None = None) -> np.ndarray:
        x = self.df.select(FEATURES).to_numpy().astype(np.float64)
        return x if mask is None else x[mask]

    def y(self, mask: np.ndarray | None = None) -> np.ndarray:
        y = self.df.select(TARGETS).to_numpy().astype(np.float64)
        return y if mask is None else y[mask]

    def column(self, name: str) -> np.ndarray:
        return self.df[name].to_numpy().astype(np.float64)


@dataclass
class SourceInfo:
    """What the report says about one source."""

    name: str
    path: str
    rows: int
    usable: int
    backend: str | None
    fidelity: str | None
    seed: int | None
    samples: int | None

    @classmethod
    def of(cls, s: Source) -> "SourceInfo":
        meta = s.meta or {}
        return cls(name=s.name, path=str(s.path), rows=int(s.df.height), usable=int(s.usable.sum()),
                   backend=meta.get("backend"), fidelity=meta.get("fidelity"),
                   seed=meta.get("seed"), samples=meta.get("samples"))


def _source_name(df: pl.DataFrame, meta: dict[str, Any] | None, path: Path) -> str:
    parts = []
    for col in ("backend", "fidelity"):
        val = (meta or {}).get(col)
        if val is None and col in df.columns:
            vals = df[col].drop_nulls().unique().to_list()
            val = vals[0] if len(vals) == 1 else None
        if val is not None:
            parts.append(str(val))
    return "/".join(parts) if parts else path.stem


def load_source(path: str | Path, key: str) -> Source:
    """Read and validate one dataset (`wind_factory.dataset.read_dataset`); any problem is a
    `ShiftInputError` with a one-line message naming the option."""
    path = Path(path)
    opt = f"--{key.lower()}"
    try:
        df = ds.read_dataset(path)
    except (FileNotFoundError, ValueError) as e:
        raise ShiftInputError(f"{opt}: {one_line(e)}") from None
    except Exception as e:  # polars raises several types for unreadable files
        raise ShiftInputError(f"{opt}: {path}: cannot read dataset ({one_line(e)})") from None
    if df.height == 0:
        raise ShiftInputError(f"{opt}: {path}: dataset has no rows")
    if df["sample_id"].null_count():
        raise ShiftInputError(f"{opt}: {path}: sample_id has null values")
    if df["sample_id"].n_unique() != df.height:
        raise ShiftInputError(f"{opt}: {path}: sample_id is not unique "
                              f"({df.height - df['sample_id'].n_unique()} duplicate rows)")
    try:
        meta = ds.read_metadata(path)
    except Exception:
        meta = None
    df = df.sort("sample_id")
    usable = df.select(
        pl.col("converged").fill_null(False)
        & pl.all_horizontal([pl.col(c).is_finite().fill_null(False) for c in FEATURES + TARGETS])
    ).to_series().to_numpy()
    if not usable.any():
        raise ShiftInputError(f"{opt}: {path}: no converged rows with finite inputs and outputs "
                              f"(of {df.height})")
    return Source(key=key, path=path, df=df, meta=meta, usable=usable,
                  name=_source_name(df, meta, path))


def _metadata_differences(a: dict[str, Any], b: dict[str, Any]) -> list[str]:
    diffs = []
    for k in META_SPEC_KEYS:
        va, vb = a.get(k), b.get(k)
        if va == vb:
            continue
        if isinstance(va, dict) and isinstance(vb, dict):
            sub = sorted(s for s in set(va) | set(vb) if va.get(s) != vb.get(s))
            diffs.append(f"{k}.{','.join(sub)}: "
                         + "; ".join(f"{va.get(s)!r} vs {vb.get(s)!r}" for s in sub[:3]))
        else:
            diffs.append(f"{k} {va!r} vs {vb!r}")
    return diffs


def check_same_specs(a: Source, b: Source) -> list[str]:
    """Refuse (ShiftInputError) two datasets that were not built from the same specs:
    metadata seed / samples / sampling config, the set of sample ids, and the spec
    columns row by row. Returns notes (e.g. metadata missing)."""
    notes: list[str] = []
    hint = " (use --unpaired to compare datasets of different specs)"
    if a.meta is not None and b.meta is not None:
        diffs = _metadata_differences(a.meta, b.meta)
        if diffs:
            raise ShiftInputError("specs differ: metadata " + "; ".join(diffs) + hint)
    else:
        which = [s.key for s in (a, b) if s.meta is None]
        notes.append(f"no factory metadata in {' and '.join(which)}: specs checked from the "
                     f"spec columns only")
    ia, ib = a.ids, b.ids
    if ia.shape != ib.shape or not np.array_equal(ia, ib):
        common = np.intersect1d(ia, ib).size
        raise ShiftInputError(f"specs differ: sample ids differ (A {ia.size}, B {ib.size}, "
                              f"{common} in common)" + hint)
    for c in SPEC_FLOAT_COLUMNS:
        va, vb = a.column(c), b.column(c)
        bad = ~((np.abs(va - vb) <= SPEC_ATOL * (1.0 + np.abs(va))) | (np.isnan(va) & np.isnan(vb)))
        if bad.any():
            d = np.nanmax(np.abs(va - vb)[bad]) if np.isfinite((va - vb)[bad]).any() else float("nan")
            raise ShiftInputError(f"specs differ: column {c} differs on {int(bad.sum())} of "
                                  f"{va.size} rows (max |B - A| = {d:.3g})" + hint)
    la, lb = a.df["lateral_mode"].to_list(), b.df["lateral_mode"].to_list()
    if la != lb:
        n = sum(x != y for x, y in zip(la, lb, strict=False))
        raise ShiftInputError(f"specs differ: lateral_mode differs on {n} rows" + hint)
    aa, ab = set(a.df["aircraft"].unique().to_list()), set(b.df["aircraft"].unique().to_list())
    if aa != ab:
        notes.append(f"aircraft differ: A {sorted(aa)}, B {sorted(ab)}")
    return notes
