import hashlib
import shutil

import pytest

from wind_factory.factory.aircraft import REPO_ROOT, available_aircraft, check_jsbsim_loads, resolve_aircraft
from wind_factory.jsbsim.location import jsbsim_root_dir


def test_maraal_resolves_to_the_repo_file():
    ac = resolve_aircraft("maraal")
    assert ac.name == "maraal" and ac.source == "repo"
    assert ac.xml_path == REPO_ROOT / "aircraft" / "maraal" / "maraal.xml"
    assert ac.root_dir == REPO_ROOT and ac.standard_layout and ac.solver_arg == "maraal"
    assert ac.sha256 == hashlib.sha256(ac.xml_path.read_bytes()).hexdigest()


def test_jsbsim_stock_aircraft_and_user_paths(tmp_path):
    ac = resolve_aircraft("c172x")
    assert ac.source == "jsbsim" and ac.root_dir == jsbsim_root_dir()
    folder = tmp_path / "aircraft" / "myplane"
    folder.mkdir(parents=True)
    shutil.copy(ac.xml_path, folder / "myplane.xml")
    for arg in (folder / "myplane.xml", str(folder / "myplane.xml"), str(folder)):
        u = resolve_aircraft(arg)
        assert u.name == "myplane" and u.source == "path" and u.root_dir == tmp_path
        assert u.solver_arg == str(folder / "myplane.xml")
    odd = tmp_path / "odd.xml"
    odd.write_text("<x/>")
    u = resolve_aircraft(str(odd))
    assert u.name == "odd" and u.root_dir == tmp_path and not u.standard_layout


def test_unknown_aircraft_lists_the_available_ones(tmp_path):
    with pytest.raises(ValueError) as e:
        resolve_aircraft("no_such_plane")
    msg = str(e.value)
    assert "no_such_plane" in msg and "maraal" in msg and "c172x" in msg and "\n" not in msg
    with pytest.raises(ValueError, match="no such aircraft file"):
        resolve_aircraft(str(tmp_path / "missing.xml"))
    av = available_aircraft()
    assert "maraal" in av["repo"] and "c172x" in av["jsbsim"]


def test_jsbsim_load_check(tmp_path):
    check_jsbsim_loads(resolve_aircraft("maraal"))
    bad = tmp_path / "aircraft" / "junk" / "junk.xml"
    bad.parent.mkdir(parents=True)
    bad.write_text("this is not xml")
    with pytest.raises(ValueError, match="JSBSim cannot load junk.xml") as e:
        check_jsbsim_loads(resolve_aircraft(str(bad)))
    assert "\n" not in str(e.value)
    bad.write_text("<?xml version='1.0'?><fdm_config name='junk' version='2.0'></fdm_config>")
    with pytest.raises(ValueError, match="JSBSim cannot load"):
        check_jsbsim_loads(resolve_aircraft(str(bad)))
