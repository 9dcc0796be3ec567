"""Where a dataset came from: the metadata document stored in its Parquet footer (package
and library versions, git commit, the resolved config and its hash, the aircraft files'
hashes, the sampling and where it came from). No developer paths: files are named
relative to their aircraft folder and identified by hash.
"""

from __future__ import annotations

import datetime as _dt
import functools
import hashlib
import shutil
import subprocess
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

from .. import dataset as ds
from ..jsbsim.engines import engine_record
from ..jsbsim.location import AircraftLocation, jsbsim_root_dir
from ..versions import versions
from .aircraft import REPO_ROOT, file_sha256

if TYPE_CHECKING:  # pragma: no cover
    from .config import BuildPlan

RNG_DOC = "numpy Generator(Philox(key=[seed, sample_id])), 7 uniforms per sample"


def factory_name(f: Callable[..., Any]) -> str:
    """A stable name of a solver factory for the manifest (``module:qualname``)."""
    if isinstance(f, functools.partial):
        return f"partial({factory_name(f.func)}, args={f.args!r}, kwargs={sorted(f.keywords.items())!r})"
    return f"{getattr(f, '__module__', '?')}:{getattr(f, '__qualname__', repr(f))}"


def hash_dir(d: Path) -> str:
    """sha256 over every file below `d` (relative names and contents, in sorted order)."""
    h = hashlib.sha256()
    for p in sorted(q for q in d.rglob("*") if q.is_file()):
        h.update(p.relative_to(d).as_posix().encode() + b"\0")
        h.update(hashlib.sha256(p.read_bytes()).digest())
    return h.hexdigest()


def git_info() -> dict[str, Any]:
    """The repository's commit and whether tracked files differ from it (None outside git)."""
    if not (REPO_ROOT / ".git").exists() or shutil.which("git") is None:
        return {"git_commit": None}
    try:
        commit = subprocess.run(["git", "-C", str(REPO_ROOT), "rev-parse", "HEAD"],
                                capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(REPO_ROOT), "status", "--porcelain",
                                "--untracked-files=no"], capture_output=True, text=True,
                               timeout=10).stdout.strip() != ""
        return {"git_commit": commit or None, "git_dirty": dirty if commit else None}
    except Exception:
        return {"git_commit": None}


def _file_name(path: Path, root: Path) -> str:
    """A file named without developer paths: relative to the aircraft's JSBSim root, or to
    JSBSim's bundled one (``jsbsim:``), else by its name."""
    for base, tag in ((root, ""), (jsbsim_root_dir(), "jsbsim:")):
        try:
            return tag + path.resolve().relative_to(base.resolve()).as_posix()
        except ValueError:
            pass
    return path.name


def engines_metadata(plan: "BuildPlan") -> dict[str, Any]:
    """The engines of the model the trims flew (the paper variant at fidelity 'paper', when
    there is one), the sha256 of their engine and thruster files, and how every trim flew
    them (`wind_factory.jsbsim.engines.ENGINE_SETTINGS`)."""
    ac, paper = plan.aircraft, plan.paper_variant
    loc = ac if paper is None else AircraftLocation(name=paper[0].stem, root_dir=ac.root_dir,
                                                    xml_path=paper[0], source=ac.source)
    rec = engine_record(loc)
    rec["files"] = {_file_name(p, ac.root_dir): file_sha256(p) for p in rec["files"]}
    return rec


def dataset_metadata(plan: "BuildPlan", converged: int, columns: list[str] | None = None) -> dict[str, Any]:
    """The metadata document of a finished build of `plan` with `converged` converged rows
    (``columns``: the dataset's, for their docs; default the schema's)."""
    c, ac = plan.config, plan.aircraft
    paper = plan.paper_variant
    return {
        "schema_version": ds.SCHEMA_VERSION,
        "created_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "package": "wind-factory",
        "versions": versions(),
        **git_info(),
        "samples": c.samples,
        "seed": c.seed,
        "rng": RNG_DOC,
        "sampling": plan.sampling.to_dict(),
        "backend": c.backend,
        "fidelity": plan.fidelity,
        "method_requested": plan.method,
        "method": plan.solver_method,
        "time_limit_s": c.time_limit_s,
        "lateral_mode": plan.sampling.lateral,
        "aircraft": {"name": ac.name, "source": ac.source, "xml_file": ac.xml_path.name,
                     "xml_sha256": ac.sha256, "dir_sha256": hash_dir(ac.xml_path.parent),
                     **({"paper_variant": paper[0].stem, "paper_variant_sha256": paper[1]}
                        if paper else {})},
        "chunk_size": c.chunk_size,
        "batch_size": c.batch_size,
        "config_hash": plan.config_hash,
        "solver_factory": factory_name(plan.solver_factory),
        "solver_scope": c.solver_scope,
        "converged": converged,
        "columns": ds.column_docs(columns) if columns is not None else ds.COLUMN_DOCS,
        **({"engines": engines_metadata(plan)} if c.backend == "jsbsim" else {}),
        "sampling_source": plan.sampling_source,
        # the airframe randomisation file: its contents, hash and every parameter's draw
        **({"randomise": plan.randomise.metadata()} if plan.randomise is not None else {}),
    }
