"""Aircraft files without JSBSim's own ``<output>`` elements.

An ``<output>`` element of an aircraft file (a child of ``<fdm_config>``: c172x has a CSV
file and two sockets) is re-initialised by JSBSim at every ``run_ic()``, whatever
``disable_output()`` says: the CSV file is opened again (and fails to open, under the
output path `fdmexec.open_fdm` sets) and an error is logged, every trim evaluation
(docs/jsbsim-behaviour.md §6). The tool never wants JSBSim's outputs, so `open_fdm` loads a
copy of the aircraft's folder in which the main XML has them cut out: the same bytes but for
the cut spans; every other entry of the folder is a symbolic link to the original (JSBSim
finds the files the aircraft refers to where it found them before), and the engine and
systems folders are the originals. The user's files are never touched.

The copies live in ``$XDG_CACHE_HOME/wind-factory/jsbsim-no-output/KEY/`` (else
``~/.cache/...``), KEY the sha256 of the original XML's place and bytes and of the names in
its folder: another file, another copy. A copy is made in a temporary folder and renamed
into place (two processes making it at once keep one). Where the cache cannot be written,
the copy goes in a temporary folder removed at exit. An aircraft without such elements (or
a file expat cannot parse: JSBSim then gives its own reason) is loaded as it is.
"""

from __future__ import annotations

import atexit
import hashlib
import os
import shutil
import tempfile
import xml.parsers.expat
from pathlib import Path

FORMAT = 1
CACHE_SUBDIR = "jsbsim-no-output"


def cache_dir() -> Path | None:
    """The project's cache folder (the XDG base directory rule: an absolute
    $XDG_CACHE_HOME, else ~/.cache, then ``wind-factory``); None without a home folder."""
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    try:
        base = Path(xdg) if xdg and os.path.isabs(xdg) else Path.home() / ".cache"
    except RuntimeError:  # no $HOME and no password entry
        return None
    return base / "wind-factory"


def output_spans(data: bytes) -> list[tuple[int, int]]:
    """Byte spans [start, end) of the ``<output>`` elements that are children of the root
    element (the ones JSBSim reads as output directives; an ``<output>`` deeper down, e.g. a
    flight-control component's output property, is not one). Raises ExpatError."""
    spans: list[tuple[int, int]] = []
    depth = [0]
    start = [-1]
    open_end = [False]   # an output element just ended: the next event's index ends it
    parser = xml.parsers.expat.ParserCreate()

    def mark(*_args) -> None:
        if open_end[0]:
            spans.append((start[0], parser.CurrentByteIndex))
            open_end[0] = False

    def on_start(tag, _attrs) -> None:
        mark()
        depth[0] += 1
        if depth[0] == 2 and tag == "output":
            start[0] = parser.CurrentByteIndex

    def on_end(tag) -> None:
        mark()
        if depth[0] == 2 and tag == "output":
            open_end[0] = True
        depth[0] -= 1

    parser.StartElementHandler = on_start
    parser.EndElementHandler = on_end
    for name in ("CharacterDataHandler", "CommentHandler", "ProcessingInstructionHandler",
                 "StartCdataSectionHandler", "EndCdataSectionHandler", "DefaultHandler"):
        setattr(parser, name, mark)
    parser.Parse(data, True)
    if open_end[0]:  # cannot happen: the root's end tag follows
        spans.append((start[0], len(data)))
    return spans


def strip_outputs(data: bytes) -> bytes | None:
    """`data` without its top-level ``<output>`` elements; None when it has none or is not
    XML expat parses (load the original: JSBSim reports what is wrong with it)."""
    try:
        spans = output_spans(data)
    except xml.parsers.expat.ExpatError:
        return None
    if not spans:
        return None
    out, pos = [], 0
    for a, b in spans:
        out.append(data[pos:a])
        pos = b
    out.append(data[pos:])
    return b"".join(out)


_TEMP_DIRS: list[str] = []


def _remove_temp_dirs() -> None:
    for d in _TEMP_DIRS:
        shutil.rmtree(d, ignore_errors=True)


def _fill(folder: Path, xml_path: Path, stripped: bytes) -> None:
    (folder / xml_path.name).write_bytes(stripped)
    for entry in sorted(os.listdir(xml_path.parent)):
        if entry == xml_path.name:
            continue
        src = xml_path.parent / entry
        try:
            os.symlink(src, folder / entry, target_is_directory=src.is_dir())
        except OSError:  # no symbolic links here: copy
            if src.is_dir():
                shutil.copytree(src, folder / entry)
            else:
                shutil.copy2(src, folder / entry)


def aircraft_dir_without_outputs(xml_path: str | os.PathLike) -> Path | None:
    """A folder holding ``xml_path``'s file name with its top-level ``<output>`` elements
    removed and the rest of its folder linked; None when there is nothing to remove (load
    the original). Raises OSError only when not even a temporary folder can be made."""
    xml_path = Path(xml_path).resolve()
    data = xml_path.read_bytes()
    stripped = strip_outputs(data)
    if stripped is None:
        return None
    h = hashlib.sha256(f"wind-factory no-output copy {FORMAT}\0{xml_path}\0".encode())
    h.update(hashlib.sha256(data).digest())
    h.update("\0".join(sorted(os.listdir(xml_path.parent))).encode())
    key = h.hexdigest()[:40]
    base = cache_dir()
    if base is not None:
        final = base / CACHE_SUBDIR / key
        try:
            if (final / xml_path.name).read_bytes() == stripped:
                return final
        except OSError:
            pass
        try:
            final.parent.mkdir(parents=True, exist_ok=True)
            tmp = Path(tempfile.mkdtemp(prefix=".tmp-", dir=final.parent))
            try:
                _fill(tmp, xml_path, stripped)
                os.rename(tmp, final)
            except OSError:
                shutil.rmtree(tmp, ignore_errors=True)
            if (final / xml_path.name).read_bytes() == stripped:
                return final
        except OSError:
            pass
    tmp = tempfile.mkdtemp(prefix="wind-factory-no-output-")
    if not _TEMP_DIRS:
        atexit.register(_remove_temp_dirs)
    _TEMP_DIRS.append(tmp)
    _fill(Path(tmp), xml_path, stripped)
    return Path(tmp)
