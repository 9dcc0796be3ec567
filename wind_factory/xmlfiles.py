"""The one reader of an airframe's JSBSim XML files: the aircraft file with its ``file=``
includes, and the engine and thruster files of its propulsion, looked up the way JSBSim
looks them up. Used by `wind_factory.model.airframe` (the in-house model's numbers) and by the
JSBSim boundary (`wind_factory.jsbsim.engines`: what the engines are; the factory: which
files shaped a dataset). Imports nothing from ``jsbsim``.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence

from .jsbsim.errors import AircraftLoadError


def read_xml(path: str | os.PathLike) -> ET.Element:
    """The root element of an XML file; AircraftLoadError naming the file if it is missing
    or malformed."""
    try:
        return ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise AircraftLoadError(f"aircraft file {path}: {exc}") from None


def read_xml_or_none(path: str | os.PathLike | None) -> ET.Element | None:
    """`read_xml`, or None for a missing or unreadable file (or no path)."""
    if path is None:
        return None
    try:
        return read_xml(path)
    except AircraftLoadError:
        return None


def find_file(name: str, dirs: Iterable[str | os.PathLike]) -> Path | None:
    """The first ``DIR/NAME`` or ``DIR/NAME.xml`` that exists, in the order of ``dirs``
    (JSBSim appends ``.xml`` to a name without it)."""
    for d in dirs:
        for cand in (Path(d) / name, Path(d) / f"{name}.xml"):
            if cand.is_file():
                return cand
    return None


def aircraft_elements(xml: str | os.PathLike, *, only: Sequence[str] | None = None,
                      strict: bool = True) -> dict[str, ET.Element]:
    """Top-level elements of an aircraft file by tag (the first of each), ``file=``
    includes resolved relative to the aircraft folder as JSBSim does; every ``<system>`` is
    also collected under ``'_systems'``. ``only``: resolve and return just these tags.
    ``strict``: an include that is missing, unreadable or of another root tag raises
    AircraftLoadError; otherwise the including element itself is kept (JSBSim finds some
    includes, such as systems, in folders of its own)."""
    xml = Path(xml)
    root = read_xml(xml)
    out: dict[str, ET.Element] = {}
    for el in root:
        if not isinstance(el.tag, str) or (only is not None and el.tag not in only):
            continue
        fname = el.get("file")
        if fname:
            path = find_file(fname, [xml.parent])
            inc = read_xml(path) if path is not None and strict else read_xml_or_none(path)
            if inc is None and strict:
                raise AircraftLoadError(f"aircraft file {xml.parent / fname}: no such file")
            if inc is not None and inc.tag != el.tag:
                if strict:
                    raise AircraftLoadError(f"aircraft file {path}: root <{inc.tag}>, expected <{el.tag}>")
                inc = None
            el = inc if inc is not None else el
        out.setdefault(el.tag, el)
        if el.tag == "system":
            out.setdefault("_systems", ET.Element("_systems")).append(el)
    return out


@dataclass(frozen=True)
class EngineXML:
    """One ``<engine>`` of an aircraft's propulsion: the element in the aircraft file
    (``spec``), the root of the engine file it names (None: none named, or not found) and
    the same for its ``<thruster>``; the files' paths (None where inline or not found)."""
    spec: ET.Element
    engine: ET.Element | None
    engine_path: Path | None
    thruster_spec: ET.Element | None
    thruster: ET.Element | None
    thruster_path: Path | None


def engine_search_dirs(xml: str | os.PathLike, engine_dir: str | os.PathLike) -> list[Path]:
    """Where JSBSim looks for engine and thruster files: the aircraft folder, its Engines/
    folder, the engine path."""
    acdir = Path(xml).parent
    return [acdir, acdir / "Engines", Path(engine_dir)]


def engine_elements(xml: str | os.PathLike, engine_dir: str | os.PathLike) -> list[EngineXML]:
    """The engines of an aircraft file, in order, with their engine and thruster files
    (lenient: a file that cannot be found or read gives None, not an error)."""
    xml = Path(xml)
    prop = aircraft_elements(xml, only=("propulsion",), strict=False).get("propulsion")
    dirs = engine_search_dirs(xml, engine_dir)
    out: list[EngineXML] = []
    for eng in (prop.findall("engine") if prop is not None else []):
        e_path = find_file(eng.get("file", ""), dirs) if eng.get("file") else None
        th = eng.find("thruster")
        t_path = find_file(th.get("file", ""), dirs) if th is not None and th.get("file") else None
        out.append(EngineXML(spec=eng, engine=read_xml_or_none(e_path), engine_path=e_path,
                             thruster_spec=th, thruster=read_xml_or_none(t_path), thruster_path=t_path))
    return out
