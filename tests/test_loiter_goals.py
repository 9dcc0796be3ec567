"""evaluation/loiter_goals.py on synthetic segments tables whose errors are set by construction.

Per orbit k of flight f the estimate is truth + b_f + (-1)^k a (an even number of orbits per
flight): its per-orbit RMSE is sqrt(a^2 + b^2) exactly and, the alternating part cancelling in
the flight's mean (and the turbulence, made zero-mean per flight), its per-flight RMSE
against the steady wind is RMS(b_f) = b (b_f = +-b).
The scale estimate is truth (1 + s_f) with s_f = +-s: RMS fraction s. These closed forms are
the independent reference (tolerance 1e-9, rounding only). Moving one estimate across a limit
turns the goal from met to missed, and ``--strict`` turns that into exit 1."""

import json
from pathlib import Path

import numpy as np
import polars as pl
import pytest

from evaluation import loiter_goals as lg

ORBITS = 6


def table(first_flight: int, n_flights: int = 8, *, a=0.1, b=0.05, s=0.01, d_err=0.1, base_err=0.6,
          seed=0) -> pl.DataFrame:
    rng = np.random.default_rng(seed)
    n = n_flights * ORBITS
    fid = np.repeat(np.arange(first_flight, first_flight + n_flights), ORBITS)
    sign_f = np.repeat(np.where(np.arange(n_flights) % 2 == 0, 1.0, -1.0), ORBITS)
    alt = np.tile(np.where(np.arange(ORBITS) % 2 == 0, 1.0, -1.0), n_flights)
    steady = np.repeat(rng.uniform(-8, 8, size=(n_flights, 3)), ORBITS, axis=0)
    turb = 0.3 * rng.normal(size=(n_flights, ORBITS, 3))
    total = steady + (turb - turb.mean(1, keepdims=True)).reshape(n, 3)   # the steady wind is its mean
    scale = np.repeat(rng.uniform(0.75, 1.25, n_flights), ORBITS)
    cols = {"flight_id": fid, "t_start_s": np.tile(np.arange(ORBITS) * 50.0, n_flights),
            "kind": ["orbit"] * n, "true_airspeed_scale": scale,
            "airspeed_scale_good": scale * (1 + sign_f * s)}
    for i, c in enumerate("ned"):
        cols[f"true_wind_{c}_mps"] = total[:, i]
        cols[f"true_wind_steady_{c}_mps"] = steady[:, i]
        err = d_err * alt if c == "d" else b * sign_f + a * alt
        cols[f"wind_{c}_mps_good"] = total[:, i] + err
        cols[f"wind_{c}_mps_ekf_px4"] = (total[:, i] + base_err * sign_f) if c != "d" else np.zeros(n)
        cols[f"wind_{c}_mps_fitonly"] = total[:, i] + 0.01 * alt if c != "d" else np.full(n, np.nan)
    df = pl.DataFrame(cols)
    straight = df.head(2).with_columns(kind=pl.lit("straight"), wind_n_mps_good=pl.lit(99.0))
    return pl.concat([df, straight])        # a straight piece with a huge error: not counted


def goals(tune, test):
    return {g.name: g for g in lg.evaluate(tune, test, reps=500)}


def test_figures_match_the_closed_forms():
    # fitonly (0.01 per orbit, no down) is best on the horizontal goals; good has the down
    g = goals(table(0), table(100, seed=1))
    assert g["orbit_horizontal"].best_method == "fitonly"
    assert g["orbit_horizontal"].methods["good"]["n"] == pytest.approx(np.hypot(0.1, 0.05), abs=1e-9)
    assert g["orbit_horizontal"].methods["ekf_px4"]["e"] == pytest.approx(0.6, abs=1e-9)
    assert g["orbit_vertical"].best_method == "good"
    assert g["orbit_vertical"].value["d"] == pytest.approx(0.1, abs=1e-9)
    assert set(g["orbit_vertical"].methods) == {"good"}      # 0 (ekf_px4) and NaN (fitonly): no estimate
    assert g["flight_horizontal"].methods["good"]["n"] == pytest.approx(0.05, abs=1e-9)
    assert g["airspeed_scale"].value["rms_fraction"] == pytest.approx(0.01, abs=1e-9)
    assert all(x.met for x in g.values())
    # every orbit's error is +-0.01 and every flight's +-b: any resample has the same RMS
    assert g["orbit_horizontal"].interval["n"] == pytest.approx([0.01, 0.01], abs=1e-12)
    assert g["flight_horizontal"].interval["e"] == pytest.approx([0.0, 0.0], abs=1e-12)   # fitonly
    assert g["airspeed_scale"].interval["rms_fraction"] == pytest.approx([0.01, 0.01], abs=1e-9)
    bs = g["beats_ekf2"].value
    assert bs["n_diff"] == pytest.approx(0.01 - 0.6, abs=1e-9) and bs["n_hi"] < 0 and bs["e_hi"] < 0


@pytest.mark.parametrize("change, goal", [
    (dict(d_err=0.35), "orbit_vertical"),
    (dict(s=0.03), "airspeed_scale"),
])
def test_a_goal_can_fail(change, goal):
    g = goals(table(0), table(100, seed=1, **change))
    assert not g[goal].met
    assert sum(not x.met for x in g.values()) == 1


def test_flight_and_orbit_goals_fail_on_a_per_flight_bias():
    # no fitonly: good is the best; a per-flight bias of 0.35 misses both horizontal goals
    tune, test = (t.drop([c for c in t.columns if c.endswith("_fitonly")])
                  for t in (table(0), table(100, b=0.35)))
    g = goals(tune, test)
    assert g["flight_horizontal"].best_method == "good"
    assert g["flight_horizontal"].value["n"] == pytest.approx(0.35, abs=1e-9)
    assert not g["flight_horizontal"].met and not g["orbit_horizontal"].met


def test_bootstrap_goal_fails_when_the_best_is_no_better():
    # the best on tuning (fitonly) is as bad as the baseline on the test flights
    test = table(100, seed=1).with_columns(
        [(pl.col(f"true_wind_{c}_mps") + pl.col(f"wind_{c}_mps_ekf_px4") - pl.col(f"true_wind_{c}_mps"))
         .alias(f"wind_{c}_mps_fitonly") for c in "ne"])
    g = goals(table(0), test)
    assert g["beats_ekf2"].best_method == "fitonly" and not g["beats_ekf2"].met
    assert g["beats_ekf2"].value["n_diff"] == pytest.approx(0.0, abs=1e-12)


def test_overlapping_flights_are_refused():
    with pytest.raises(lg.InputError, match="overlap"):
        lg.evaluate(table(0), table(4))


def test_strict_exit_code(tmp_path):
    table(0).write_parquet(tmp_path / "tune.parquet")
    table(100, seed=1).write_parquet(tmp_path / "ok.parquet")
    table(100, seed=1, d_err=0.35).write_parquet(tmp_path / "bad.parquet")
    base = ["--tune", str(tmp_path / "tune.parquet"), "--reps", "200"]
    out = tmp_path / "r.json"
    assert lg.main(base + ["--test", str(tmp_path / "ok.parquet"), "--strict", "--out", str(out)]) == 0
    assert out.is_file()
    assert lg.main(base + ["--test", str(tmp_path / "bad.parquet")]) == 0          # not strict: 0
    assert lg.main(base + ["--test", str(tmp_path / "bad.parquet"), "--strict"]) == 1
    assert lg.main(base + ["--test", str(tmp_path / "nope.parquet")]) == 2


RESULT = Path(__file__).resolve().parents[1] / "results" / "loiter_goals.json"


def test_committed_result_is_consistent():
    """results/loiter_goals.json (benchmarks/loiter_goals.sh): its verdicts follow from its
    figures and limits, the best method of each goal is the tuning flights' lowest worst
    component among full-coverage methods, test and tuning flights are disjoint, and the run
    has at least 10 test flights (issue 19's goals, the brief's size)."""
    doc = json.loads(RESULT.read_text())
    run = doc["run"]
    assert run["test"]["flights"] >= 10 and run["tuning"]["flights"] >= 1
    assert run["tuning"]["flight_ids"][1] < run["test"]["flight_ids"][0]
    goals = {g["name"]: g for g in doc["goals"]}
    assert set(goals) == {"orbit_horizontal", "orbit_vertical", "flight_horizontal", "airspeed_scale",
                          "beats_ekf2"}
    for name, g in goals.items():
        if name == "beats_ekf2":
            continue
        best = g["best_method"]
        full = {m: f for m, f in g["tuning"].items()
                if f["coverage"] == 1.0 and g["methods"][m]["coverage"] == 1.0}
        assert best == min(full, key=lambda m: max(v for k, v in full[m].items() if k != "coverage"))
        assert g["value"] == {k: v for k, v in g["methods"][best].items() if k != "coverage"}
        assert g["met"] == (max(g["value"].values()) <= g["limit"])
    b = goals["beats_ekf2"]
    assert b["best_method"] == goals["orbit_horizontal"]["best_method"]
    assert b["met"] == (b["value"]["n_hi"] < 0 and b["value"]["e_hi"] < 0)
    assert doc["all_met"] == all(g["met"] for g in goals.values())
