"""Find an aircraft's JSBSim XML from a name or a path, hash it, check JSBSim loads it, and
give its default sampling envelope.

Resolution is `wind_factory.jsbsim.location.locate_aircraft` (the one implementation): a bare
NAME is this repository's ``aircraft/NAME/NAME.xml`` (e.g. ``maraal``), then JSBSim's
bundled ``aircraft/NAME/NAME.xml`` (e.g. ``c172x``); anything else is a user path: an
aircraft XML file, a folder ``.../NAME/`` holding ``NAME.xml``, or a JSBSim root with one
aircraft. This module keeps the factory's view of it (`ResolvedAircraft`: hash, solver
argument) and the load check.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

from ..jsbsim import engines as jeng
from ..jsbsim import fdmexec, loadcheck
from ..jsbsim.errors import AircraftLoadError
from ..jsbsim.fixed_wing import fixed_wing_problem
from ..jsbsim.location import (
    REPO_ROOT,
    AircraftLocation,
    available_aircraft,
    jsbsim_root_dir,
    locate_aircraft,
)
from . import loadcache

#: aircraft whose default sampling envelope is the paper's (SamplingConfig's defaults),
#: not one derived from trim sweeps
PAPER_ENVELOPE_AIRCRAFT = ("maraal", "maraal_paper")


@dataclass(frozen=True)
class ResolvedAircraft(AircraftLocation):
    """`wind_factory.jsbsim.location.AircraftLocation` (name, root_dir, xml_path, source) plus what the
    factory records and hands on: the file hash and the solver's aircraft argument."""

    @property
    def sha256(self) -> str:
        return file_sha256(self.xml_path)

    @property
    def solver_arg(self) -> str:
        """What to hand `make_solver(aircraft=...)`: the name for repo / JSBSim aircraft,
        the XML path for a user file."""
        return self.name if self.source in ("repo", "jsbsim") else str(self.xml_path)


def file_sha256(path: str | os.PathLike) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def resolve_aircraft(name_or_path: str | os.PathLike) -> ResolvedAircraft:
    """Resolve an aircraft name or path; ValueError (listing the available names) if unknown."""
    loc = locate_aircraft(name_or_path)
    return ResolvedAircraft(name=loc.name, root_dir=loc.root_dir, xml_path=loc.xml_path, source=loc.source)


def default_envelope_needed(ac: ResolvedAircraft) -> bool:
    """False for Maraal (the paper's envelope is SamplingConfig's defaults)."""
    return not (ac.name in PAPER_ENVELOPE_AIRCRAFT and ac.source == "repo")


def default_envelope(ac: ResolvedAircraft, *, fidelity: str = "full") -> dict[str, Any] | None:
    """The sampling envelope used when the user gives none: None (SamplingConfig's
    defaults, the paper's) for Maraal, else one derived from quick JSBSim trim sweeps
    (`wind_factory.trim.envelope.default_envelope`: SamplingConfig keys plus 'notes'; a few seconds,
    kept for the process). Raises ValueError for an airframe that is not a powered
    fixed-wing airplane or has no level trim."""
    if not default_envelope_needed(ac):
        return None
    return json.loads(json.dumps(_envelope(ac.solver_arg, ac.sha256, fidelity)))


@lru_cache(maxsize=16)
def _envelope(solver_arg: str, sha: str, fidelity: str) -> dict[str, Any]:
    from ..trim.envelope import default_envelope as sweep
    from ..trim.jsbsim_trim import JSBSimSolver
    return sweep(JSBSimSolver(aircraft=solver_arg, fidelity=fidelity, method="root"))


def split_envelope(env: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """(SamplingConfig keys, notes) of a `default_envelope`."""
    env = dict(env)
    notes = env.pop("notes", {})
    return env, notes


def aircraft_listing(*, check: bool = True) -> list[str]:
    """Lines describing every aircraft a bare ``--aircraft NAME`` accepts, by source; with
    ``check``, each is loaded in JSBSim and said to be trimmable (its engines) or why not."""
    lines: list[str] = []
    for source, names in available_aircraft().items():
        where = REPO_ROOT / "aircraft" if source == "repo" else jsbsim_root_dir() / "aircraft"
        lines.append(f"{source}: {where}")
        for name in names:
            if not check:
                lines.append(f"  {name}")
                continue
            try:
                fdm = fdmexec.open_fdm(name)
            except AircraftLoadError as e:
                lines.append(f"  {name:18s} does not load: {str(e).split(': ', 1)[-1][:100]}")
                continue
            engines = jeng.propulsion_info(fdm)
            problem = fixed_wing_problem(fdm, engines)
            if problem:
                lines.append(f"  {name:18s} not trimmable: {problem}")
            else:
                kinds = sorted({f"{e.kind}/{e.thruster}" for e in engines})
                lines.append(f"  {name:18s} fixed-wing, {len(engines)} engine(s): {', '.join(kinds)}")
    lines.append("or a path: an aircraft XML, its folder, or a JSBSim root with one aircraft")
    return lines


def check_jsbsim_loads(ac: ResolvedAircraft, *, timeout_s: float = 120.0, cache: bool = True) -> None:
    """Load the aircraft in a fresh JSBSim (in a subprocess: JSBSim chatters on stdout and
    may abort on a bad file). Raises ValueError with JSBSim's last complaint on failure.
    cache: skip the subprocess when the same files passed before (`loadcache`: keyed by the
    sha256 of every file JSBSim is pointed at and the installed JSBSim; only passes are kept)."""
    loc = AircraftLocation(name=ac.name, root_dir=ac.root_dir, xml_path=ac.xml_path, source=ac.source)
    args = [str(ac.root_dir), str(ac.xml_path.parent), ac.name, str(loc.support_dir("engine")),
            str(loc.support_dir("systems"))]  # the folders open_fdm gives JSBSim
    key = loadcache.verdict_key(args, [Path(a) for a in (args[1], args[3], args[4])]) if cache else None
    if loadcache.known_to_load(key):
        return
    _run_load_check(ac, args, timeout_s)
    loadcache.remember_loads(key, ac.name)


def _run_load_check(ac: ResolvedAircraft, args: list[str], timeout_s: float) -> None:
    """The subprocess check itself (`wind_factory.jsbsim.loadcheck`); ValueError on failure."""
    cmd = [sys.executable, "-m", loadcheck.__name__, *args]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s,
                              stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        raise ValueError(f"aircraft: JSBSim did not load {ac.xml_path.name} within "
                         f"{timeout_s:.0f} s") from None
    out = proc.stdout + "\n" + proc.stderr
    if proc.returncode == 0 and loadcheck.OK in proc.stdout:
        return
    # JSBSim's own complaints come first; keep the most telling line
    lines = [ln.strip() for ln in out.splitlines() if ln.strip()]
    why = next((ln.split(":", 1)[1].strip() for ln in lines if ln.startswith(loadcheck.ERROR)), "")
    hints = [ln for ln in lines if any(w in ln.lower() for w in ("error", "could not", "problem",
                                                                   "incompatible", "no metrics"))]
    detail = hints[0] if hints else (why or f"exit code {proc.returncode}")
    raise ValueError(f"aircraft: JSBSim cannot load {ac.xml_path.name}: {detail}")
