"""Tests of wind_factory.jsbsim, the JSBSim boundary: it is quiet (no console output, no
files), `evaluate` does not depend on the cases evaluated before, and bad aircraft give an
AircraftLoadError that says what is wrong (never a crash, a None or a JSBSim exception).

Run: .venv/bin/python -m pytest tests/test_jsbsim_boundary.py -q
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from wind_factory.jsbsim.errors import AircraftLoadError
from wind_factory.jsbsim.fdmexec import open_fdm, simple_trim
from wind_factory.jsbsim.location import REPO_ROOT, locate_aircraft
from wind_factory.jsbsim.properties import P, get, put
from wind_factory.jsbsim.state import FrozenState, InitialState, evaluate, set_ic, snapshot
from wind_factory.jsbsim.units import FT_TO_M

STATE_A = FrozenState(phi_rad=0.2, theta_rad=0.05, psi_rad=1.0, u_b_mps=26.0, v_b_mps=1.0, w_b_mps=2.0,
                          p_radps=0.05, q_radps=-0.02, r_radps=0.1, altitude_m=700.0,
                          wind_ned_mps=(5.0, -3.0, 1.0), elevator_cmd=-0.1, aileron_cmd=0.05, rudder_cmd=0.02,
                          throttle=0.6)
# everything different: attitude, speed, rates, altitude, wind (incl. vertical), commands
STATE_B = FrozenState(phi_rad=-0.4, theta_rad=-0.2, psi_rad=4.0, u_b_mps=33.0, v_b_mps=-4.0, w_b_mps=-3.0,
                          p_radps=-0.3, q_radps=0.25, r_radps=-0.2, altitude_m=1900.0,
                          wind_ned_mps=(-12.0, 8.0, -3.0), elevator_cmd=0.8, aileron_cmd=-0.8, rudder_cmd=0.7,
                          throttle=0.0)


def _run_python(code: str, cwd: Path) -> subprocess.CompletedProcess:
    """A fresh interpreter (so the first FGFDMExec, the one that would print JSBSim's
    banner, is created inside the test), default environment for JSBSim's debug level."""
    env = {k: v for k, v in os.environ.items() if k != "JSBSIM_DEBUG"}
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)


# ----------------------------------------------------------------------------------------
# Quiet
def test_open_fdm_prints_nothing_and_writes_no_files(tmp_path, monkeypatch, capfd):
    monkeypatch.chdir(tmp_path)
    aircraft_dir = REPO_ROOT / "aircraft"
    before_aircraft = {p for p in aircraft_dir.rglob("*")}
    before_root = set(REPO_ROOT.glob("JSBout*"))
    capfd.readouterr()
    fdm = open_fdm("maraal")
    evaluate(fdm, STATE_A)
    for _ in range(60):          # integrate half a second: output files would be written now
        fdm.run()
    fdm2 = open_fdm("maraal_paper")
    evaluate(fdm2, STATE_B)
    out, err = capfd.readouterr()
    assert out == ""
    assert err == ""
    assert list(tmp_path.iterdir()) == []
    assert {p for p in aircraft_dir.rglob("*")} == before_aircraft
    assert set(REPO_ROOT.glob("JSBout*")) == before_root


def test_quiet_in_a_fresh_process(tmp_path):
    """Same in a new interpreter, including JSBSim's constructor banner and a failed load."""
    r = _run_python("""
        from wind_factory.jsbsim.errors import AircraftLoadError
        from wind_factory.jsbsim.fdmexec import open_fdm, simple_trim
        from wind_factory.jsbsim.state import FrozenState, evaluate
        fdm = open_fdm('maraal')
        evaluate(fdm, FrozenState(phi_rad=0, theta_rad=0.05, psi_rad=0, u_b_mps=28.0, v_b_mps=0, w_b_mps=1.0,
                                  throttle=0.5))
        for _ in range(60):
            fdm.run()
        try:
            open_fdm('no_such_aircraft_xyz')
        except AircraftLoadError:
            pass
    """, tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout == ""
    assert r.stderr == ""
    assert list(tmp_path.iterdir()) == []


def test_aircraft_output_element_writes_no_file(tmp_path, monkeypatch, capfd):
    """An aircraft with an <output> element (notes: it makes JSBSim write a CSV file):
    open_fdm promises 'output files disabled'."""
    m = REPO_ROOT / "aircraft" / "maraal"
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    root = tmp_path / "root"
    _write_aircraft(root, "outplane", f"""<?xml version="1.0"?>
<fdm_config name="outplane" version="2.0">
  <metrics file="{m / 'metrics.xml'}"/>
  <mass_balance file="{m / 'mass_balance.xml'}"/>
  <ground_reactions file="{m / 'ground_reactions.xml'}"/>
  <system name="fidelity"><property value="0">maraal/fidelity/full</property></system>
  <flight_control file="{m / 'flight_control.xml'}"/>
  <aerodynamics file="{m / 'aerodynamics.xml'}"/>
  <output name="JSBout_outplane.csv" type="CSV" rate="20"><property>velocities/vt-fps</property></output>
</fdm_config>
""")
    before = sorted(tmp_path.rglob("*"))
    monkeypatch.chdir(cwd)
    capfd.readouterr()
    fdm = open_fdm("outplane", root=root)
    for _ in range(30):
        fdm.run()
    out, err = capfd.readouterr()
    assert out == "" and err == ""
    assert sorted(tmp_path.rglob("*")) == before


# ----------------------------------------------------------------------------------------
# Order independence of evaluate
SNAPSHOT = dict(alpha=P.alpha, beta=P.beta, vt=P.vt, alphadot=P.alphadot, betadot=P.betadot,
                phi=P.phi, theta=P.theta, psi=P.psi, h=P.h, p=P.p, q=P.q, r=P.r,
                de=P.elevator_pos, da=P.aileron_pos, dr=P.rudder_pos, thr=P.throttle_pos,
                wn=P.wind_n_total, we=P.wind_e_total, wd=P.wind_d_total,
                fx=P.fx_aero, fz=P.fz_aero, l=P.l_aero, n=P.n_aero, t=P.fx_ext)

# Repetition is bit for bit: JSBSim's initial-condition code is path dependent at
# round-off (Euler angles round-trip through its quaternion, the zeroed IC wind is a
# difference of two velocities), which set_ic/evaluate neutralise with a canonical IC
# (loaded from a file: the only way to zero the IC wind's vertical part), a zero IC baseline
# and by zeroing the IC-derived wind. Before the baseline (commit 5d05975) A after B differed
# by up to 1.9e-12 m/s^2; any real leak (command, trim command, gust, IC wind) shows at 1e-3.


def _eval_with_snapshot(fdm, st):
    acc = evaluate(fdm, st)
    snap = snapshot(fdm, SNAPSHOT)
    return acc, np.array(list(snap.values()))


@pytest.mark.parametrize("model", ["maraal_paper", "maraal"])
def test_evaluate_is_order_independent(model):
    fdm = open_fdm(model)
    a1, s1 = _eval_with_snapshot(fdm, STATE_A)
    b, _ = _eval_with_snapshot(fdm, STATE_B)
    a2, s2 = _eval_with_snapshot(fdm, STATE_A)
    a_fresh, s_fresh = _eval_with_snapshot(open_fdm(model), STATE_A)
    assert np.abs(b - a1).max() > 1.0                 # B really is a different case
    np.testing.assert_array_equal(a1, a_fresh)
    np.testing.assert_array_equal(a2, a1)
    np.testing.assert_array_equal(s2, s1)
    np.testing.assert_array_equal(s2, s_fresh)
    # the wind JSBSim flies is the state's, not B's (total wind read back, 1e-12 m/s)
    total_wind = [get(fdm, P.wind_n_total), get(fdm, P.wind_e_total), get(fdm, P.wind_d_total)]
    np.testing.assert_allclose(total_wind, STATE_A.wind_ned_mps, rtol=0, atol=1e-12)


def test_evaluate_is_order_independent_after_integration_and_a_trim():
    """Leaks the notes list (trim commands, IC wind, gusts) after free integration and a
    (failing) trim with trim commands set by hand."""
    fdm = open_fdm("maraal_paper")
    a_fresh, s_fresh = _eval_with_snapshot(open_fdm("maraal_paper"), STATE_A)
    evaluate(fdm, STATE_B)
    for _ in range(50):
        fdm.run()
    put(fdm, P.pitch_trim_cmd, 0.3)
    put(fdm, P.roll_trim_cmd, -0.1)
    put(fdm, P.yaw_trim_cmd, -0.2)
    put(fdm, P.ic_wind_mag, 20.0 * FT_TO_M)
    put(fdm, P.gust_n, 7.0 * FT_TO_M)
    simple_trim(fdm, 1)                              # whatever it leaves behind
    a, s = _eval_with_snapshot(fdm, STATE_A)
    np.testing.assert_array_equal(a, a_fresh)
    np.testing.assert_array_equal(s, s_fresh)


def test_evaluate_repeats_over_random_pairs():
    """Bit for bit over many pairs of random states (attitude, speed, rates, altitude, wind,
    commands all different), on both fidelity levels."""
    rng = np.random.default_rng(11)

    def rand():
        return FrozenState(phi_rad=rng.uniform(-0.5, 0.5), theta_rad=rng.uniform(-0.3, 0.3),
                               psi_rad=rng.uniform(0, 2 * np.pi), u_b_mps=rng.uniform(20, 35),
                               v_b_mps=rng.uniform(-5, 5), w_b_mps=rng.uniform(-3, 5),
                               p_radps=rng.uniform(-0.3, 0.3), q_radps=rng.uniform(-0.3, 0.3),
                               r_radps=rng.uniform(-0.3, 0.3), altitude_m=rng.uniform(100, 2000),
                               wind_ned_mps=tuple(rng.uniform(-10, 10, 2)) + (rng.uniform(-3, 3),),
                               elevator_cmd=rng.uniform(-0.8, 0.8), aileron_cmd=rng.uniform(-0.8, 0.8),
                               rudder_cmd=rng.uniform(-0.8, 0.8), throttle=rng.uniform(0, 1))

    for model in ("maraal_paper", "maraal"):
        ref, fdm = open_fdm(model), open_fdm(model)
        for _ in range(40):
            a, b = rand(), rand()
            evaluate(fdm, b)
            np.testing.assert_array_equal(evaluate(fdm, a), evaluate(ref, a))


def test_a_canonical_start_zeroes_the_ic_wind_exactly():
    """FGInitialCondition re-derives its wind from the air and the ground velocity at every
    IC setter and keeps the round-off (no property can zero its vertical part): set without
    a canonical start, 300 cases leave it non-zero (the check of the check, and why item 11
    of issue 10 leaked); `set_ic`'s canonical start makes it exactly zero again."""
    fdm = open_fdm("maraal_paper")
    rng = np.random.default_rng(4)
    wind_ic = (P.ic_wind_n, P.ic_wind_e, P.ic_wind_d)
    for _ in range(300):
        set_ic(fdm, InitialState(altitude_m=rng.uniform(100, 2000), latitude_deg=52.07, longitude_deg=-0.63,
                                 phi_rad=rng.uniform(-0.5, 0.5), theta_rad=rng.uniform(-0.3, 0.3),
                                 psi_rad=rng.uniform(0, 6.28), u_b_mps=rng.uniform(20, 35),
                                 v_b_mps=rng.uniform(-5, 5), w_b_mps=rng.uniform(-3, 5)), canonical=False)
    assert max(abs(get(fdm, p)) for p in wind_ic) > 0.0
    set_ic(fdm, InitialState(500.0, 52.07, -0.63, 0.0, 0.0, 0.0, v_ned_mps=(0.0, 0.0, 0.0)))
    assert [get(fdm, p) for p in wind_ic] == [0.0, 0.0, 0.0]


# ----------------------------------------------------------------------------------------
# Bad input
def test_unknown_aircraft_names_it_and_lists_the_available_ones():
    with pytest.raises(AircraftLoadError) as exc:
        open_fdm("no_such_aircraft_xyz")
    msg = str(exc.value)
    assert "no_such_aircraft_xyz" in msg
    assert "available" in msg
    for name in ("maraal", "maraal_paper", "c172x"):       # repo's own and JSBSim's bundled
        assert name in msg
    with pytest.raises(AircraftLoadError, match="no_such_aircraft_xyz"):
        locate_aircraft("no_such_aircraft_xyz")


def test_missing_folder_names_the_path(tmp_path):
    missing = tmp_path / "nowhere" / "aircraft" / "ghost"
    with pytest.raises(AircraftLoadError) as exc:
        open_fdm(str(missing))
    assert str(missing) in str(exc.value)
    # the same through an explicit root
    with pytest.raises(AircraftLoadError) as exc:
        open_fdm("ghost", root=tmp_path / "nowhere")
    assert "ghost" in str(exc.value) and str(tmp_path / "nowhere") in str(exc.value)


def _write_aircraft(root: Path, name: str, text: str) -> Path:
    folder = root / "aircraft" / name
    folder.mkdir(parents=True)
    xml = folder / f"{name}.xml"
    xml.write_text(text)
    return xml


def test_malformed_xml_names_the_file_and_jsbsims_reason(tmp_path, monkeypatch, capfd):
    monkeypatch.chdir(tmp_path)
    root = tmp_path / "tmp"
    xml = _write_aircraft(root, "broken",
                          '<?xml version="1.0"?>\n<fdm_config name="broken">\n<metrics>\n</fdm_config\n')
    capfd.readouterr()
    for call in (lambda: open_fdm(str(root / "aircraft" / "broken")),
                 lambda: open_fdm("broken", root=root),
                 lambda: open_fdm(str(xml))):
        with pytest.raises(AircraftLoadError) as exc:
            call()
        msg = str(exc.value)
        assert str(xml) in msg
        assert "XML parse error" in msg
    out, err = capfd.readouterr()
    assert out == "" and err == ""                           # the reason is in the error only


INVALID_MODELS = {
    # parses, but no metrics / mass balance / ground reactions: JSBSim refuses it
    "empty": ('<fdm_config name="empty"></fdm_config>', "metrics"),
    "wrongroot": ('<?xml version="1.0"?><notanfdm/>', "metrics"),
    "nomass": ('<?xml version="1.0"?><fdm_config name="nomass" version="2.0">'
               '<metrics><wingarea unit="M2">1</wingarea><wingspan>3</wingspan><chord>0.3</chord></metrics>'
               '</fdm_config>', "mass_balance"),
    "nogear": ('<?xml version="1.0"?><fdm_config name="nogear" version="2.0">'
               '<metrics><wingarea unit="M2">1</wingarea><wingspan>3</wingspan><chord>0.3</chord></metrics>'
               '<mass_balance><ixx>1</ixx><iyy>1</iyy><izz>1</izz><emptywt>10</emptywt>'
               '<location name="CG" unit="IN"><x>0</x><y>0</y><z>0</z></location></mass_balance>'
               '</fdm_config>', "ground_reactions"),
}


@pytest.mark.parametrize("name", sorted(INVALID_MODELS))
def test_parsable_but_invalid_model_is_an_aircraft_load_error(tmp_path, name):
    text, reason = INVALID_MODELS[name]
    xml = _write_aircraft(tmp_path, name, text)
    with pytest.raises(AircraftLoadError) as exc:
        open_fdm(str(xml.parent))
    msg = str(exc.value)
    assert str(xml) in msg
    assert reason in msg


def test_invalid_models_do_not_crash_the_interpreter(tmp_path):
    """In a fresh process (a segfault would show as a negative return code there, instead
    of killing the test session), every invalid model raises AircraftLoadError, and a good
    model still loads and evaluates afterwards."""
    folders = []
    for name, (text, _) in INVALID_MODELS.items():
        folders.append(str(_write_aircraft(tmp_path / "r", name, text).parent))
    r = _run_python(f"""
        from wind_factory.jsbsim.errors import AircraftLoadError
        from wind_factory.jsbsim.fdmexec import open_fdm, simple_trim
        from wind_factory.jsbsim.state import FrozenState, evaluate
        for folder in {folders!r}:
            try:
                fdm = open_fdm(folder)
            except AircraftLoadError as e:
                print('LOADERROR', e)
            else:
                print('LOADED', fdm)
        fdm = open_fdm('maraal_paper')
        print('ACC', evaluate(fdm, FrozenState(phi_rad=0, theta_rad=0, psi_rad=0, u_b_mps=25.0, v_b_mps=0,
                                               w_b_mps=0))[0])
    """, tmp_path)
    assert r.returncode == 0, (r.returncode, r.stderr)
    lines = r.stdout.splitlines()
    assert sum(x.startswith("LOADERROR") for x in lines) == len(INVALID_MODELS), r.stdout
    assert any(x.startswith("ACC") for x in lines)


_RUN_IC_FAILURES = {
    # loads, but run_ic() fails: an aerodynamic function reading a property that does not exist
    "badprop": ('<aerodynamics><axis name="LIFT"><function><property>no/such/prop</property>'
                '</function></axis></aerodynamics>', "no/such/prop"),
    # loads, but run_ic() fails: no aerodynamics at all ("A proper axis type has NOT been selected")
    "noaero": ("", "axis"),
}


@pytest.mark.parametrize("name", sorted(_RUN_IC_FAILURES))
def test_model_failing_at_run_ic_is_an_aircraft_load_error(tmp_path, name):
    extra, reason = _RUN_IC_FAILURES[name]
    m = REPO_ROOT / "aircraft" / "maraal"
    xml = _write_aircraft(tmp_path, name, f"""<?xml version="1.0"?>
<fdm_config name="{name}" version="2.0">
  <metrics file="{m / 'metrics.xml'}"/>
  <mass_balance file="{m / 'mass_balance.xml'}"/>
  <ground_reactions file="{m / 'ground_reactions.xml'}"/>
  {extra}
</fdm_config>
""")
    with pytest.raises(AircraftLoadError) as exc:
        open_fdm(str(xml.parent))
    assert reason in str(exc.value) and str(xml) in str(exc.value)
