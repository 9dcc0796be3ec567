"""The out-of-support airframe (wind_factory.randomise.support): the rule checked by hand on
the project's randomisation file, the committed file equal to the rule's output, and the
check shown to notice an edited value."""

from __future__ import annotations

import subprocess
import sys
import tomllib

import pytest

from wind_factory.factory.aircraft import REPO_ROOT
from wind_factory.jsbsim.properties import Declared, P
from wind_factory.model.airframe import load_airframe
from wind_factory.randomise import load_randomise
from wind_factory.randomise.support import as_randomise_toml, out_of_support_values

RAND = REPO_ROOT / "aircraft" / "maraal" / "randomise.toml"
OOS = REPO_ROOT / "aircraft" / "maraal" / "out_of_support.toml"


@pytest.fixture(scope="module")
def spec():
    return load_randomise(RAND, load_airframe("maraal"))


def test_rule_by_hand(spec):
    """hi + (hi - lo) / 2 of the support, clipped to the physical range: CD0 0.03 x [0.75,
    1.25] -> [0.0225, 0.0375] -> 0.045; the payload mass U[0, 2.5] kg -> 3.75 kg; Cm0
    N(0, 0.005) truncated at 3 sd around its nominal -> nominal + 0.015 + 0.015; the
    propeller fraction U[0, 1] is at its physical limit and stays at 1; Oswald's e
    (0.85 x [0.88, 1.10] -> 1.03) is clipped to 1."""
    oos = out_of_support_values(spec)
    cd0, cm0, oswald = (P.declared("maraal", Declared.aero(c)).name for c in ("CD0", "Cm0", "oswald_e"))
    frac = P.declared("maraal", Declared.propeller_fraction).name
    nominal = {p.path: p.nominal for p in spec.parameters}
    assert oos.values[cd0] == pytest.approx(1.5 * nominal[cd0], rel=1e-12)
    assert oos.values["payload/mass-kg"] == pytest.approx(3.75, rel=1e-12)
    assert oos.values[cm0] == pytest.approx(nominal[cm0] + 0.03, abs=1e-12)
    assert oos.values[frac] == 1.0
    assert oos.values[oswald] == 1.0
    assert set(oos.clipped) == {frac, oswald}
    for p in spec.parameters:          # every other parameter lies outside its support
        lo, hi = oos.support[p.path]
        if p.path not in oos.clipped:
            v = oos.values[p.path]
            assert v == pytest.approx(hi + 0.5 * (hi - lo), rel=1e-12) and v > hi


def test_committed_file_is_the_rules_output(spec):
    text = OOS.read_text()
    assert text == as_randomise_toml(out_of_support_values(spec), "aircraft/maraal/randomise.toml")
    drawn = load_randomise(OOS, load_airframe("maraal"))           # and it loads as a randomisation
    assert {p.path: p.distribution.pair[0] for p in drawn.parameters} == out_of_support_values(spec).values
    edited = tomllib.loads(text)
    edited["randomise"][P.declared("maraal", Declared.aero("CD0")).name]["value"] = [0.04, 0.04]
    assert {k: v["value"][0] for k, v in edited["randomise"].items()} != out_of_support_values(spec).values


def test_cli_prints_the_file_and_refuses_a_bad_one(tmp_path):
    cmd = [sys.executable, "-m", "wind_factory.randomise.support"]
    r = subprocess.run([*cmd, "aircraft/maraal/randomise.toml"], capture_output=True, text=True,
                       cwd=REPO_ROOT, timeout=60)
    assert r.returncode == 0 and r.stdout == OOS.read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text('[randomise."maraal/aero/nothing"]\ndist = "uniform"\nscale = [1, 2]\n')
    r = subprocess.run([*cmd, str(bad)], capture_output=True, text=True, cwd=REPO_ROOT, timeout=60)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and r.stdout == ""
