"""Tests of `wind_factory.jsbsim.outputs`: `open_fdm` loads an aircraft without its own
``<output>`` elements (JSBSim re-initialises them, and re-opens their files, at every
run_ic), leaving every other byte of the aircraft as it is and the user's files untouched.

Run: .venv/bin/python -m pytest tests/test_jsbsim_outputs.py -q
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import jsbsim
import numpy as np
import pytest

from wind_factory.jsbsim import fdmexec
from wind_factory.jsbsim.errors import AircraftLoadError
from wind_factory.jsbsim.location import locate_aircraft
from wind_factory.jsbsim.outputs import aircraft_dir_without_outputs, output_spans, strip_outputs
from wind_factory.jsbsim.properties import P

C172X_XML = Path(jsbsim.get_default_root_dir()) / "aircraft" / "c172x" / "c172x.xml"


def _raw_c172x(output_dir: Path):
    """c172x loaded by JSBSim from the wheel's own file, as open_fdm did before: output
    disabled, then the same first run_ic."""
    fdmexec._quiet()   # JSBSim's messages to the capturing logger, not the console
    fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
    fdm.set_debug_level(0)
    fdm.set_output_path(str(output_dir))
    assert fdm.load_model("c172x")
    fdm.disable_output()
    fdm.set_dt(fdmexec.DT)
    fdm[P.ic_vt.name] = 100.0
    fdm[P.ic_h.name] = 3000.0
    fdm.run_ic()
    return fdm


def test_strip_cuts_top_level_outputs_only():
    """Hand-written expectation: the two top-level <output> elements (one empty-element tag,
    one with content) go, byte for byte; a flight-control component's <output> property,
    the comment and all the whitespace between elements stay."""
    text = ('<?xml version="1.0"?>\n<fdm_config name="x">\n'
            '  <flight_control><channel><pure_gain name="g"><input>a</input>'
            '<output>fcs/g</output></pure_gain></channel></flight_control>\n'
            '  <output name="f.csv" type="CSV" rate="10"/>\n'
            '  <!-- <output> in a comment -->\n'
            '  <output name="localhost" type="SOCKET" port="1138"><property>a/b</property>'
            '</output>\n</fdm_config>\n')
    expected = ('<?xml version="1.0"?>\n<fdm_config name="x">\n'
                '  <flight_control><channel><pure_gain name="g"><input>a</input>'
                '<output>fcs/g</output></pure_gain></channel></flight_control>\n'
                '  \n'
                '  <!-- <output> in a comment -->\n'
                '  \n</fdm_config>\n')
    assert strip_outputs(text.encode()) == expected.encode()
    assert strip_outputs(expected.encode()) is None          # nothing left to cut
    assert strip_outputs(b"<fdm_config><metrics>\n</fdm_config\n") is None   # not XML: as it is


def test_stripped_c172x_is_the_original_less_its_outputs():
    """Against ElementTree (another parser): the stripped c172x's tree is the original's
    with exactly the top-level <output> children removed (1 in JSBSim 1.3's c172x: the CSV
    file; its two socket outputs are inside a comment), every other element, attribute and
    text equal."""
    data = C172X_XML.read_bytes()
    stripped = strip_outputs(data)
    assert stripped is not None and len(output_spans(data)) == 1
    orig, new = ET.fromstring(data), ET.fromstring(stripped)
    kept = [c for c in orig if c.tag != "output"]
    assert len(kept) == len(orig) - 1
    for c in [*kept, *new]:
        c.tail = None                  # the whitespace after an element (a cut changes one)
    assert [ET.tostring(c) for c in new] == [ET.tostring(c) for c in kept]
    assert new.attrib == orig.attrib
    # Maraal's file has none (its flight_control.xml's <output>s are component outputs)
    assert aircraft_dir_without_outputs(locate_aircraft("maraal").xml_path) is None


def test_c172x_run_ic_writes_no_output_file(tmp_path):
    """Independent of our code: JSBSim's own list of output files, and the file system. The
    c172x that open_fdm loads has no output file (JSBSim names none) and writes nothing to
    an output folder that exists, over run_ic()s and steps. The check can fail: JSBSim
    loading the wheel's c172x.xml itself names JSBout172B.csv and writes it there."""
    fdm = fdmexec.open_fdm("c172x")
    assert fdm.get_output_filename(0) == ""
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    fdm.set_output_path(str(out_dir))
    for _ in range(3):
        fdm.run_ic()
        for _ in range(20):
            fdm.run()
    assert list(out_dir.iterdir()) == []

    raw_dir = tmp_path / "raw"
    raw_dir.mkdir()
    raw = _raw_c172x(raw_dir)
    assert raw.get_output_filename(0).endswith("JSBout172B.csv")
    raw.run_ic()
    assert [p.name for p in raw_dir.iterdir()] == ["JSBout172B.csv"]


def test_c172x_without_outputs_flies_bit_for_bit_as_the_original(tmp_path):
    """Outputs only read properties: removing them changes no value. At several initial
    conditions and after steps, the accelerations, forces and engine state of open_fdm's
    c172x equal those of JSBSim's load of the original file exactly (0 difference)."""
    ours = fdmexec.open_fdm("c172x")
    raw = _raw_c172x(tmp_path)
    props = [p.name for p in (P.udot, P.wdot, P.qdot, P.pdot, P.fx_aero, P.fz_aero, P.m_aero,
                              P.engine(0, "propeller-rpm"), P.alpha)]
    for vt, theta, thr in [(100.0, 0.02, 0.6), (150.0, -0.03, 0.9), (80.0, 0.12, 0.3)]:
        rows = []
        for fdm in (ours, raw):
            fdm[P.ic_vt.name] = vt
            fdm[P.ic_theta.name] = theta
            fdm[P.throttle_cmd.name] = thr
            fdm.run_ic()
            for _ in range(12):
                fdm.run()
            rows.append(np.array([fdm[p] for p in props]))
        assert np.array_equal(rows[0], rows[1]), (vt, rows[0] - rows[1])


def test_copies_are_kept_by_content_and_never_touch_the_user_files(tmp_path, monkeypatch):
    """One copy per content (the same folder twice), another for changed content; the
    user's folder is unchanged; with a cache that cannot be written, a temporary copy still
    loads; a broken aircraft with outputs still names the user's file."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    ac = tmp_path / "root" / "aircraft" / "c172x"
    ac.mkdir(parents=True)
    for p in C172X_XML.parent.iterdir():
        if p.is_file():
            (ac / p.name).write_bytes(p.read_bytes())
    before = {p.name: p.read_bytes() for p in ac.iterdir()}
    a = aircraft_dir_without_outputs(ac / "c172x.xml")
    assert a is not None and aircraft_dir_without_outputs(ac / "c172x.xml") == a
    assert str(a).startswith(str(tmp_path / "cache" / "wind-factory"))
    assert {p.name for p in a.iterdir()} == set(before)
    fdm = fdmexec.open_fdm(str(ac / "c172x.xml"))
    assert fdm.get_output_filename(0) == ""
    assert {p.name: p.read_bytes() for p in ac.iterdir()} == before

    text = (ac / "c172x.xml").read_text()
    (ac / "c172x.xml").write_text(text.replace('rate="10"', 'rate="5"'))
    b = aircraft_dir_without_outputs(ac / "c172x.xml")
    assert b is not None and b != a

    (tmp_path / "blocked").write_text("a file, not a folder")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "blocked"))
    c = aircraft_dir_without_outputs(ac / "c172x.xml")
    assert c is not None and not str(c).startswith(str(tmp_path))
    assert fdmexec.open_fdm(str(ac / "c172x.xml")).get_output_filename(0) == ""

    (ac / "c172x.xml").write_text(text.replace('file="eng_io320"', 'file="no_such_engine"'))
    with pytest.raises(AircraftLoadError) as exc:
        fdmexec.open_fdm(str(ac / "c172x.xml"))
    assert str(ac / "c172x.xml") in str(exc.value)
    assert os.fspath(tmp_path / "cache") not in str(exc.value)
