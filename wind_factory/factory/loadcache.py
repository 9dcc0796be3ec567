"""The JSBSim load check's remembered verdicts: an aircraft whose files JSBSim loaded once is
not loaded again in a subprocess on the next build (about 0.3 s of a small build's start-up).

The verdict is keyed by what JSBSim read and what read it: the sha256 of every file under
the aircraft's folder and the engine and systems folders JSBSim is given (relative names
and contents), the folders and model name passed to it, and the installed JSBSim (its
place and its compiled module's size and time). Any change to any of these is a new key,
so the check runs again. Only "loads" is remembered: an aircraft that fails is checked
(and refused with JSBSim's own complaint) every time.

The file: ``$XDG_CACHE_HOME/wind-factory/jsbsim-load-checks.json`` (else
``~/.cache/wind-factory/``), a JSON object written atomically (`fileio.atomic_write_text`;
two builds writing at once lose at most the other's entry). A file or entry that cannot be
read as written here is ignored (the check runs and the file is rewritten); a cache that
cannot be written is skipped silently. Folders too big to hash quickly (more than
`MAX_FILES` files or `MAX_BYTES` bytes, e.g. an aircraft XML lying in a home folder) are
not cached: the check runs every time.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import importlib.util
import json
import os
from pathlib import Path
from typing import Sequence

from ..fileio import atomic_write_text
from ..jsbsim.outputs import cache_dir

FORMAT = 1
CACHE_FILE = "jsbsim-load-checks.json"
MAX_ENTRIES = 256
MAX_FILES = 5000
MAX_BYTES = 64 << 20


def cache_path() -> Path | None:
    """Where the verdicts live (the project's cache folder, `jsbsim.outputs.cache_dir`: the
    XDG base directory rule); None when there is no home folder to put it in (no caching)."""
    base = cache_dir()
    return None if base is None else base / CACHE_FILE


def _jsbsim_identity() -> str:
    """The JSBSim that checks, without importing it or reading its package metadata
    (importlib.metadata costs ~15-40 ms of a small build's start-up): where its package is
    installed and the size and modification time of every compiled module there (a new
    version or a reinstall is a new identity, so the check runs again)."""
    spec = importlib.util.find_spec("jsbsim")
    if spec is None or not spec.submodule_search_locations:
        return "jsbsim not installed"
    where = Path(list(spec.submodule_search_locations)[0])
    parts = [str(where)]
    for p in sorted(where.glob("*.so")) + sorted(where.glob("*.pyd")):
        try:
            st = p.stat()
        except OSError:
            continue
        parts.append(f"{p.name}:{st.st_size}:{st.st_mtime_ns}")
    return " ".join(parts)


def _hash_tree(h: "hashlib._Hash", root: Path, budget: list[int]) -> bool:
    """Feed every file under `root` (sorted relative names, contents) into `h`; False when
    the budget (files, bytes left) runs out."""
    if root.is_file():
        files = [root]
        root = root.parent
    elif root.is_dir():
        files = []
        for d, dirs, names in os.walk(root):
            dirs.sort()
            files.extend(Path(d) / n for n in sorted(names))
            if len(files) > budget[0]:
                return False
    else:
        h.update(b"missing\0" + str(root).encode() + b"\0")
        return True
    for p in files:
        try:
            size = p.stat().st_size
            budget[0] -= 1
            budget[1] -= size
            if budget[0] < 0 or budget[1] < 0:
                return False
            h.update(p.relative_to(root).as_posix().encode() + b"\0")
            h.update(hashlib.sha256(p.read_bytes()).digest())
        except OSError:
            return False
    return True


def verdict_key(args: Sequence[str], folders: Sequence[Path]) -> str | None:
    """The key of a load check run with command-line `args` that reads the files under
    `folders`; None when they are too big to hash (no caching)."""
    h = hashlib.sha256(f"wind-factory load check {FORMAT}\0{_jsbsim_identity()}\0".encode())
    h.update("\0".join(args).encode() + b"\0")
    budget = [MAX_FILES, MAX_BYTES]
    for folder in folders:
        h.update(b"\1" + str(folder).encode() + b"\0")
        if not _hash_tree(h, Path(folder), budget):
            return None
    return h.hexdigest()


def _read() -> dict[str, dict]:
    path = cache_path()
    try:
        doc = json.loads(path.read_text(encoding="utf-8")) if path is not None else None
    except (OSError, ValueError):
        return {}
    ok = doc.get("ok") if isinstance(doc, dict) and doc.get("format") == FORMAT else None
    return ok if isinstance(ok, dict) else {}


def known_to_load(key: str | None) -> bool:
    """True when `key`'s check passed before (a well-formed entry in the cache file)."""
    if key is None:
        return False
    entry = _read().get(key)
    return isinstance(entry, dict) and entry.get("verdict") == "loads"


def remember_loads(key: str | None, aircraft: str) -> None:
    """Record that the check of `key` passed (best effort: an unwritable cache is skipped)."""
    if key is None:
        return
    entries = _read()
    entries.pop(key, None)
    entries[key] = {"verdict": "loads", "aircraft": aircraft,
                    "checked_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")}
    keep = dict(list(entries.items())[-MAX_ENTRIES:])
    path = cache_path()
    if path is None:
        return
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(path, json.dumps({"format": FORMAT, "ok": keep}, indent=1, sort_keys=False))
    except OSError:
        pass
