"""The JSBSim load check remembers a pass (`wind_factory.factory.loadcache`), and that never
lets a bad or changed aircraft through.

Each test counts the real subprocess checks (`aircraft._run_load_check`, wrapped) with the
cache in its own folder ($XDG_CACHE_HOME = tmp). The aircraft is a copy of Maraal's folder
(and the repository's engine folder) under tmp, so its files can be changed: an edit to an
included file (aerodynamics.xml), not only to the top XML, must re-run the check.
"""

import json
import shutil

import pytest

from wind_factory.factory import aircraft as acmod
from wind_factory.factory import cli, loadcache
from wind_factory.factory.aircraft import REPO_ROOT, check_jsbsim_loads, resolve_aircraft


@pytest.fixture
def counted(monkeypatch, tmp_path):
    """(list of subprocess checks run, a copy of Maraal as tmp/aircraft/myplane/myplane.xml)."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    runs = []
    real = acmod._run_load_check
    monkeypatch.setattr(acmod, "_run_load_check", lambda ac, *a: runs.append(ac.name) or real(ac, *a))
    folder = tmp_path / "plane" / "aircraft" / "myplane"
    shutil.copytree(REPO_ROOT / "aircraft" / "maraal", folder)
    (folder / "maraal.xml").rename(folder / "myplane.xml")
    shutil.copytree(REPO_ROOT / "engine", tmp_path / "plane" / "engine")
    return runs, folder / "myplane.xml"


def test_a_pass_is_remembered_and_a_change_checks_again(counted):
    runs, xml = counted
    check_jsbsim_loads(resolve_aircraft(str(xml)))
    assert runs == ["myplane"]
    assert loadcache.cache_path().is_file()
    check_jsbsim_loads(resolve_aircraft(str(xml)))       # remembered: no subprocess
    assert runs == ["myplane"]
    check_jsbsim_loads(resolve_aircraft(str(xml)), cache=False)
    assert runs == ["myplane"] * 2
    aero = xml.parent / "aerodynamics.xml"                # an included file changes
    aero.write_text(aero.read_text() + "\n<!-- edited -->\n")
    check_jsbsim_loads(resolve_aircraft(str(xml)))
    assert runs == ["myplane"] * 3
    check_jsbsim_loads(resolve_aircraft(str(xml)))
    assert runs == ["myplane"] * 3


def test_a_file_made_bad_after_a_pass_is_refused(counted):
    runs, xml = counted
    check_jsbsim_loads(resolve_aircraft(str(xml)))
    xml.write_text("this is not xml")
    for _ in range(2):                                   # failures are never remembered
        with pytest.raises(ValueError, match="JSBSim cannot load myplane.xml"):
            check_jsbsim_loads(resolve_aircraft(str(xml)))
    assert runs == ["myplane"] * 3


def test_a_corrupt_cache_is_ignored_and_rewritten(counted):
    runs, xml = counted
    path = loadcache.cache_path()
    path.parent.mkdir(parents=True)
    path.write_bytes(b"\x00{not json")
    check_jsbsim_loads(resolve_aircraft(str(xml)))
    assert runs == ["myplane"]
    doc = json.loads(path.read_text())
    (key,) = doc["ok"]
    doc["ok"][key] = {"verdict": "maybe"}                # a damaged entry: checked again
    path.write_text(json.dumps(doc))
    check_jsbsim_loads(resolve_aircraft(str(xml)))
    assert runs == ["myplane"] * 2
    path.write_text(json.dumps({"format": 99, "ok": json.loads(path.read_text())["ok"]}))
    check_jsbsim_loads(resolve_aircraft(str(xml)))       # another format: not trusted
    assert runs == ["myplane"] * 3


def test_the_command_refuses_a_bad_aircraft_in_one_line_with_a_warm_cache(counted, tmp_path, capsys):
    runs, xml = counted
    check_jsbsim_loads(resolve_aircraft(str(xml)))       # the good file's pass is cached
    xml.write_text("<?xml version='1.0'?><fdm_config name='myplane' version='2.0'></fdm_config>")
    out = tmp_path / "o.parquet"
    rc = cli.main(["--aircraft", str(xml), "--samples", "5", "--workers", "1", "--no-progress",
                   "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "JSBSim cannot load myplane.xml" in err, err
    assert not out.exists() and not (tmp_path / "o.parquet.parts").exists()
    assert runs == ["myplane"] * 2


def test_folders_too_big_to_hash_are_not_cached(tmp_path, monkeypatch):
    monkeypatch.setattr(loadcache, "MAX_FILES", 3)
    for i in range(5):
        (tmp_path / f"f{i}.xml").write_text("x")
    assert loadcache.verdict_key(["a"], [tmp_path]) is None
    monkeypatch.setattr(loadcache, "MAX_FILES", 10)
    key = loadcache.verdict_key(["a"], [tmp_path])
    assert key is not None and key != loadcache.verdict_key(["b"], [tmp_path])
