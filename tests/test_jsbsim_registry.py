"""The JSBSim boundary's structure: no property name outside the typed registry, the
airframe reader free of ``jsbsim``, one resolver root.

Run: .venv/bin/python -m pytest tests/test_jsbsim_registry.py -q
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

from wind_factory.jsbsim import properties
from wind_factory.jsbsim.location import REPO_ROOT, jsbsim_root_dir
from wind_factory.jsbsim.properties import ENGINE_FCS_LEAVES, ENGINE_LEAVES, P, Prop

#: first components of JSBSim's property tree (FGFDMExec and its models bind these), and
#: the prefix Maraal declares its own properties under
ROOTS = ("accelerations", "aero", "atmosphere", "attitude", "external_reactions", "fcs",
         "flight-path", "forces", "gear", "ic", "inertia", "metrics", "moments", "position",
         "propulsion", "simulation", "systems", "velocities", "maraal")
REGISTRY = Path(properties.__file__).resolve()


def _property_literals(path: Path) -> list[tuple[int, str]]:
    """String constants (f-string parts included) that start like a property name."""
    tree = ast.parse(path.read_text(), filename=str(path))
    hits = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            text = node.value
            if any(text.startswith(r + "/") for r in ROOTS):
                hits.append((node.lineno, text))
    return hits


def _python_files() -> list[Path]:
    out = []
    for sub in ("wind_factory", "cnn", "tests", "benchmarks", "scripts", "shift", "evaluation"):
        d = REPO_ROOT / sub
        if d.is_dir():
            out += [p for p in d.rglob("*.py") if ".venv" not in p.parts]
    return sorted(out)


def test_no_property_name_outside_the_registry():
    """Every JSBSim property is written once, in `wind_factory.jsbsim.properties`."""
    files = _python_files()
    assert len(files) > 30                       # the scan really covers the repository
    mine = {REGISTRY, Path(__file__).resolve()}     # this file holds deliberate raw names
    hits = {str(p.relative_to(REPO_ROOT)): h for p in files if p.resolve() not in mine
            for h in [_property_literals(p)] if h}
    assert hits == {}


def test_the_scan_finds_a_raw_property_name(tmp_path):
    """The check of the check: a raw name, plain or in an f-string, is found."""
    f = tmp_path / "x.py"
    f.write_text('a = fdm["ic/h-sl-ft"]\nb = f"propulsion/engine[{i}]/propeller-rpm"\nc = "ice/x"\n')
    assert [t for _, t in _property_literals(f)] == ["ic/h-sl-ft", "propulsion/engine["]
    assert _property_literals(REGISTRY)          # and the registry itself holds them


_IMPORTS_JSBSIM = re.compile(r"^\s*(from\s+jsbsim\b|import\s+([\w.]+\s*,\s*)*jsbsim\b)", re.M)


def test_only_the_boundary_imports_jsbsim():
    """In the packages, ``jsbsim`` is imported by wind_factory/jsbsim/fdmexec.py and
    loadcheck.py alone (code run in a subprocess counts: it is searched as text)."""
    boundary = {Path(properties.__file__).with_name(n).resolve() for n in ("fdmexec.py", "loadcheck.py")}
    found = sorted(str(p.relative_to(REPO_ROOT)) for p in _python_files()
                   if p.parts[len(REPO_ROOT.parts)] not in ("tests", "benchmarks")
                   and _IMPORTS_JSBSIM.search(p.read_text()) and p.resolve() not in boundary)
    assert found == []
    assert all(_IMPORTS_JSBSIM.search(p.read_text()) for p in boundary)      # the check sees them
    assert _IMPORTS_JSBSIM.search('code = """\nimport sys, jsbsim\n"""')


def test_engine_properties_are_typed():
    assert P.engine(1, "propeller-rpm") == Prop("propulsion/engine[1]/propeller-rpm", 1.0,
                                                 "engine 1: " + ENGINE_LEAVES["propeller-rpm"][1])
    assert P.engine_fcs(0, "throttle-cmd-norm").name == "fcs/throttle-cmd-norm[0]"
    assert "advance-cmd-norm" in ENGINE_FCS_LEAVES
    with pytest.raises(KeyError):
        P.engine(0, "propeller-rmp")             # a misspelt leaf is an error, not a new property


def test_reading_an_airframe_does_not_import_jsbsim():
    """The in-house model's airframe comes from the XML files alone (fresh interpreter, so
    nothing imported by other tests counts)."""
    code = ("import sys\n"
            "from wind_factory.model.airframe import load_airframe\n"
            "a = load_airframe('maraal')\n"
            "assert a.aero.CL0 > 0, a\n"
            "print('jsbsim' in sys.modules, a.name)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["False", "maraal_paper"]
    # the check of the check: the JSBSim boundary proper does import it
    r = subprocess.run([sys.executable, "-c", "import sys, wind_factory.jsbsim.fdmexec; "
                        "print('jsbsim' in sys.modules)"], capture_output=True, text=True, timeout=120)
    assert r.stdout.split() == ["True"], r.stderr


def test_bundled_root_found_without_importing_jsbsim_is_jsbsims_own():
    import jsbsim
    assert jsbsim_root_dir() == Path(jsbsim.get_default_root_dir())
    assert (jsbsim_root_dir() / "aircraft" / "c172x" / "c172x.xml").is_file()
