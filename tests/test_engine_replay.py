"""Every trim reproducible from its row (issue 10, item 9), tried as a new user would: a stored
pa28 trim (piston engine, constant-speed propeller) replayed in plain JSBSim by the recipe in
README ("Replaying a stored trim in plain JSBSim") and the metadata's engine settings has
accelerations within JSBSim's trim tolerance; leaving out the start-up, the row's blade
angle or the engine's steady state (whose speed must come out as the row's RPM) breaks it.

Why this reference: the replay uses nothing of wind-factory's but the property names and
JSBSim's own foot (`wind_factory.jsbsim.units.FT_TO_M`): a second, independent path to the
same accelerations. Tolerance: JSBSim's trim tolerance (1e-3 ft/s^2, 1e-4 rad/s^2), the
one a row's 'converged' stands for; the root-finder's rows replay to ~1e-12.

Run: .venv/bin/python -m pytest tests/test_engine_replay.py -q
"""

from __future__ import annotations

import hashlib
import math

import jsbsim
import numpy as np
import polars as pl
import pytest
from trim_helpers import frozen_accelerations, write_row_ic_and_wind

from wind_factory import dataset as ds
from wind_factory.factory import BuildConfig, SamplingConfig, build_dataset
from wind_factory.jsbsim.location import jsbsim_root_dir
from wind_factory.jsbsim.properties import P, get
from wind_factory.trim import TrimSpec, make_solver
from wind_factory.trim.jsbsim_trim import JSBSIM_ACC_TOL

PA28_FINE_STOP_DEG = 11.0        # propC8v.xml <minpitch>


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    """A small pa28 dataset as the factory writes it (an explicit envelope: no sweep)."""
    out = tmp_path_factory.mktemp("pa28") / "pa28.parquet"
    sampling = SamplingConfig(airspeed_range_mps=(44.0, 54.0), altitude_range_m=(500.0, 1500.0),
                              gamma_range_deg=(-1.0, 1.0), wind_h_max_mps=3.0, wind_v_max_mps=0.5,
                              track_mode="uniform")
    build_dataset(BuildConfig(aircraft="pa28", samples=8, chunk_size=8, workers=1, seed=5,
                              sampling=sampling), out, progress=False)
    return ds.read_dataset(out), ds.read_metadata(out)


def _governed_rows(df: pl.DataFrame) -> list[dict]:
    """Converged rows whose propeller is off its fine stop (the governor set the blade)."""
    rows = [r for r in df.iter_rows(named=True)
            if r["converged"] and r["engine0_blade_angle_deg"] > PA28_FINE_STOP_DEG + 0.3]
    assert rows, "no governed trim in the sample: widen the airspeed range"
    return rows[:2]


def replay(row: dict, settings: dict, *, start: bool = True, blade_angle: bool = True,
           engine_state: bool = True) -> tuple[np.ndarray, float, float]:
    """README's recipe in plain JSBSim: (six accelerations [SI], propeller rpm, thrust [N])."""
    fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
    fdm.set_debug_level(0)
    assert fdm.load_model("pa28")
    fdm.set_dt(1.0 / 120.0)
    # 1-2. the IC from the row, run_ic, the wind in the gusts
    write_row_ic_and_wind(fdm, row)
    # 3. the commands and the engine settings
    for prop, col in ((P.elevator_cmd, "elevator_cmd"), (P.aileron_cmd, "aileron_cmd"),
                      (P.rudder_cmd, "rudder_cmd"), (P.engine_fcs(0, "throttle-cmd-norm"), "throttle")):
        fdm[prop.name] = row[col]
    fdm[P.engine_fcs(0, "mixture-cmd-norm").name] = settings["mixture_cmd_norm"]
    fdm[P.engine_fcs(0, "advance-cmd-norm").name] = settings["advance_cmd_norm"]
    fdm[P.magneto_cmd.name] = settings["magneto_cmd"]
    # 4. the start-up
    mode, blade = P.engine(0, "constant-speed-mode").name, P.engine(0, "blade-angle").name
    if start:
        fdm[mode] = 0
        fdm[blade] = PA28_FINE_STOP_DEG
        fdm[P.set_running.name] = -1
    # 5. the engine state: the row's blade angle in manual pitch, the engine run to steady
    # state with the rigid body frozen
    if blade_angle:
        fdm[mode] = 0
        fdm[blade] = row["engine0_blade_angle_deg"]
    rpm = P.engine(0, "propeller-rpm").name
    if engine_state:
        for x in P.integrators:
            fdm[x.name] = 0
        fdm[P.fuel_freeze.name] = 1
        prev = None
        for _ in range(20_000):                      # at most ~170 s of engine time
            fdm.run()
            if fdm[rpm] == prev:
                break
            prev = fdm[rpm]
    # 6. the accelerations at the frozen state
    acc = frozen_accelerations(fdm, 40)
    return acc, fdm[rpm], get(fdm, P.engine(0, "thrust-lbs"))


@pytest.mark.slow
def test_a_stored_pa28_trim_replays_in_plain_jsbsim(stored):
    df, meta = stored
    for row in _governed_rows(df):
        acc, rpm, thrust = replay(row, meta["engines"]["settings"])
        assert np.all(np.abs(acc) <= JSBSIM_ACC_TOL), (row["sample_id"], acc)
        assert np.abs(acc).max() < 1e-8                # the root-finder's trim, replayed
        assert rpm == pytest.approx(row["engine0_rpm"], rel=1e-9)
        assert thrust == pytest.approx(row["engine0_thrust_n"], rel=1e-8)


@pytest.mark.parametrize("left_out", ["start", "blade_angle", "engine_state"])
@pytest.mark.slow
def test_the_replay_fails_without_the_engine_start_and_state(stored, left_out):
    """Without the start-up the engine does not run (today's complaint: it stalls); without
    the row's blade angle or the engine's steady state the thrust is another one."""
    df, meta = stored
    for row in _governed_rows(df):
        acc, rpm, _ = replay(row, meta["engines"]["settings"], **{left_out: False})
        assert not np.all(np.abs(acc) <= JSBSIM_ACC_TOL), (left_out, row["sample_id"], acc)
        assert rpm != pytest.approx(row["engine0_rpm"], rel=1e-6)


@pytest.mark.slow
def test_the_metadata_records_the_engine_settings_and_hashes_the_engine_files(stored):
    df, meta = stored
    eng = meta["engines"]
    assert [e["name"] for e in eng["engines"]] == ["IO360C"] and eng["engines"][0]["governed"]
    for name in ("engine/engIO360C.xml", "engine/propC8v.xml"):
        assert eng["files"][name] == hashlib.sha256((jsbsim_root_dir() / name).read_bytes()).hexdigest()
    s = eng["settings"]
    assert (s["mixture_cmd_norm"], s["advance_cmd_norm"], s["magneto_cmd"]) == (1.0, 1.0, 3)
    assert P.set_running.name in s["start"] and "fine stop" in s["start"]
    # the per-engine columns are documented in the file, and Float64
    for c in ("engine0_rpm", "engine0_thrust_n", "engine0_blade_angle_deg"):
        assert c in meta["columns"] and df.schema[c] == pl.Float64


def test_maraal_rows_have_no_engine_columns():
    """Maraal's motor on a 'direct' thruster has no state: its rows replay from controls and
    state alone, and carry no per-engine columns."""
    r = make_solver(backend="jsbsim", fidelity="paper").solve(TrimSpec(airspeed_mps=28.0, altitude_m=500.0))
    assert r.converged and r.engines == ()
    assert ds.engine_columns(r.as_row()) == []


def test_engine_columns_in_a_frame():
    base = make_solver(backend="inhouse").solve(TrimSpec(airspeed_mps=28.0, altitude_m=500.0)).as_row()
    base.update(sample_id=0, aircraft="maraal", backend="inhouse", fidelity="paper")
    with_engine = {**base, "engine0_rpm": 2400.0, "engine0_thrust_n": 900.0}
    df = ds.frame_from_rows([with_engine, base])          # a row without them (a failed solve)
    assert ds.engine_columns(df.columns) == ["engine0_rpm", "engine0_thrust_n"]
    assert df["engine0_rpm"][0] == 2400.0 and math.isnan(df["engine0_rpm"][1])
    ds.validate_schema(df.schema)
    with pytest.raises(ValueError, match="engine0_rpm"):
        ds.validate_schema({**df.schema, "engine0_rpm": pl.Int64})
    with pytest.raises(KeyError):
        ds.engine_column(0, "rmp")
