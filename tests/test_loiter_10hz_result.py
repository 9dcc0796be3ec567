"""Issue 20's loiter goal on 10-Hz logs without controls: results/loiter_goals_10hz.json
(benchmarks/loiter_10hz.sh) and its comparison with the 50-Hz figures,
results/loiter_10hz_comparison.json (benchmarks/compare_loiter_goals.py)."""

import copy
import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "results" / "loiter_goals.json"
TEN_HZ = ROOT / "results" / "loiter_goals_10hz.json"
COMPARISON = ROOT / "results" / "loiter_10hz_comparison.json"


def _compare_module():
    spec = importlib.util.spec_from_file_location("compare_loiter_goals",
                                                  ROOT / "benchmarks" / "compare_loiter_goals.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_10hz_run_is_the_50hz_runs_flights_thinned():
    """The 10-Hz run scores the same flights as the 50-Hz one (same test flight ids and count,
    flight seeds 1/2, noise seeds 1/2), through thin_logs (every 5th sample) and estimate_wind
    --noise field; its verdicts follow from its figures and limits."""
    base, ten = json.loads(BASE.read_text())["run"], json.loads(TEN_HZ.read_text())
    run = ten["run"]
    assert run["test"]["flights"] == base["test"]["flights"] == 120
    assert run["test"]["flight_ids"] == base["test"]["flight_ids"]
    assert run["tuning"]["flight_ids"] == base["tuning"]["flight_ids"]
    assert run["flight_seeds"] == [1, 2] and run["noise_seeds"] == [1, 2]
    cmds = run["commands"]
    assert sum("thin_logs.py" in c and "--every 5" in c for c in cmds) == 2
    assert sum("estimate_wind.py" in c and "--noise field" in c for c in cmds) == 2
    for g in ten["goals"]:
        if g["name"] == "beats_ekf2":
            assert g["met"] == (g["value"]["n_hi"] < 0 and g["value"]["e_hi"] < 0)
        else:
            assert g["met"] == (max(g["value"].values()) <= g["limit"])


def test_committed_comparison_follows_from_the_two_results():
    """The comparison file is what compare_loiter_goals computes from the two committed
    results (recomputed here), each ratio is the 10-Hz figure over the 50-Hz one, and the
    verdict is |ratio - 1| <= 0.1. The check that fails: a 10-Hz figure 15 % higher is out."""
    cmp = _compare_module()
    base, ten = json.loads(BASE.read_text()), json.loads(TEN_HZ.read_text())
    doc = json.loads(COMPARISON.read_text())
    again = cmp.compare(base, ten)
    assert {k: doc[k] for k in again} == json.loads(json.dumps(again))
    assert set(doc["goals"]) == {g["name"] for g in base["goals"]}
    for g in doc["goals"].values():
        for r in g["value"].values():
            assert r["ratio"] == pytest.approx(r["10hz"] / r["50hz"], rel=1e-12)
            assert r["within_10pct"] == (abs(r["ratio"] - 1) <= 0.1)
    worse = copy.deepcopy(ten)
    oh = next(g for g in worse["goals"] if g["name"] == "orbit_horizontal")
    oh["value"]["n"] = 1.15 * next(g for g in base["goals"] if g["name"] == "orbit_horizontal")["value"]["n"]
    out = cmp.compare(base, worse)
    assert not out["goals"]["orbit_horizontal"]["within_10pct"] and not out["all_within_10pct"]
