"""The parts folder of an unfinished build: ``<out>.parts/`` holds ``manifest.json`` (the
build's config and its hash) and one ``part-NNNNNN.parquet`` per finished chunk, each
written atomically by the client and tagged with the config hash and its chunk id.

`scan` keeps only parts of this build that hold exactly their chunk's sample ids (and
removes anything else it recognises: stray temp files, foreign or damaged parts), so a
resumed build redoes what is missing and nothing else. `assemble` concatenates the parts
in sample order into the dataset frame.
"""

from __future__ import annotations

import contextlib
import json
import re
from pathlib import Path
from typing import Any

from .. import dataset as ds
from ..errors import BuildFailed
from ..fileio import atomic_path, atomic_write_text, is_temp_name
from .config import FactoryError
from .work import ChunkJob

#: polars, imported at its first use (`dataset.pl`): in a build on worker processes, when the
#: first chunk comes back, while the workers solve on, not before they are started
pl = ds.pl
MANIFEST_NAME = "manifest.json"
PART_RE = re.compile(r"^part-(\d{6})\.parquet$")
PART_META_KEY = "wind_factory.part"


def parts_dir_for(out: str | Path) -> Path:
    out = Path(out)
    return out.with_name(out.name + ".parts")


def part_path(parts_dir: str | Path, chunk_id: int) -> Path:
    return Path(parts_dir) / f"part-{chunk_id:06d}.parquet"


def write_manifest(parts: Path, manifest: dict[str, Any]) -> None:
    atomic_write_text(parts / MANIFEST_NAME, json.dumps(manifest, indent=1, sort_keys=True))


def read_manifest(parts: Path) -> dict[str, Any]:
    try:
        return json.loads((parts / MANIFEST_NAME).read_text())
    except FileNotFoundError:
        raise FactoryError(f"parts in {parts} have no {MANIFEST_NAME}; cannot tell which config "
                           f"made them (use --overwrite to start over)", field="resume") from None
    except (OSError, ValueError) as e:
        raise FactoryError(f"unreadable manifest in {parts}: {e}", field="resume") from None


def diff_keys(a: Any, b: Any, prefix: str = "") -> list[str]:
    """The dotted keys where two nested dicts differ."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            out += diff_keys(a.get(k), b.get(k), f"{prefix}{k}.")
        return out
    return [] if a == b else [prefix.rstrip(".")]


def write_part(parts: Path, chunk_id: int, df: pl.DataFrame, config_hash: str) -> None:
    """Chunk `chunk_id`'s frame as its part, atomically; uncompressed (a part lives until
    the build ends: ~2.5x faster to write than zstd, ~0.4 MB a 250-row chunk)."""
    meta = {PART_META_KEY: json.dumps({"config_hash": config_hash, "chunk": chunk_id})}
    with atomic_path(part_path(parts, chunk_id)) as tmp:
        df.write_parquet(tmp, metadata=meta, compression="uncompressed")


def _valid_part(path: Path, chunk_id: int, job: ChunkJob, config_hash: str) -> bool:
    try:
        meta = json.loads(pl.read_parquet_metadata(path).get(PART_META_KEY, "{}"))
        if meta.get("config_hash") != config_hash or meta.get("chunk") != chunk_id:
            return False
        ds.validate_schema(pl.read_parquet_schema(path), where=str(path))
        ids = pl.read_parquet(path, columns=["sample_id"])["sample_id"].to_list()
        return ids == list(job.sample_ids(chunk_id))
    except Exception:
        return False


def scan(parts: Path, job: ChunkJob, config_hash: str) -> set[int]:
    """Chunks with a valid part on disk; stray temp files and invalid parts are removed."""
    done: set[int] = set()
    if not parts.is_dir():
        return done
    for p in parts.iterdir():
        m = PART_RE.match(p.name)
        if m:
            c = int(m.group(1))
            if c < job.n_chunks and _valid_part(p, c, job, config_hash):
                done.add(c)
            else:
                with contextlib.suppress(OSError):
                    p.unlink()
        elif is_temp_name(p.name):
            with contextlib.suppress(OSError):
                p.unlink()
    return done


def converged_count(parts: Path, chunks: set[int]) -> int:
    if not chunks:
        return 0
    return int(pl.concat([pl.read_parquet(part_path(parts, c), columns=["converged"])
                          for c in sorted(chunks)])["converged"].sum())


def assemble(parts: Path, job: ChunkJob, frames: dict[int, pl.DataFrame] | None = None) -> pl.DataFrame:
    """All parts, in sample order, cast to the dataset schema; BuildFailed unless they hold
    exactly the sample ids 0..samples-1. `frames`: chunks already in memory (those solved
    in this run, equal to their parts), read from disk otherwise."""
    frames = frames or {}
    # diagonal: a chunk whose every trim raised has no per-engine columns (NaN-filled below)
    df = pl.concat([frames[c] if c in frames else pl.read_parquet(part_path(parts, c))
                    for c in range(job.n_chunks)], how="diagonal").sort("sample_id")
    ids, n = df["sample_id"], job.samples
    if df.height != n or ids.n_unique() != n or ids.min() != 0 or ids.max() != n - 1:
        raise BuildFailed(f"parts in {parts} do not add up to sample ids 0..{n - 1}")
    return df.select([pl.col(c).cast(t) for c, t in ds.dataset_schema(df.columns).items()]).with_columns(
        [pl.col(c).fill_null(float("nan")) for c in ds.engine_columns(df.columns)])
