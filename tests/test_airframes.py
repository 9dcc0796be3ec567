"""Other JSBSim airframes than Maraal: resolved by name or path, read for what the trims need,
flown in an envelope found by trim sweeps of them, rejected up front when they are not powered
fixed-wing airplanes. Each dataset's converged rows are re-checked by JSBSim itself: the six
accelerations at the stored state, engines in steady state, all near zero."""

import math
import shutil

import numpy as np
import polars as pl
import pytest

from wind_factory import dataset as ds
from wind_factory.factory import BuildConfig, build_dataset, cli
from wind_factory.factory.aircraft import resolve_aircraft
from wind_factory.jsbsim.engines import propulsion_info
from wind_factory.jsbsim.errors import AircraftLoadError
from wind_factory.jsbsim.fdmexec import open_fdm
from wind_factory.jsbsim.location import locate_aircraft
from wind_factory.jsbsim.properties import P, get
from wind_factory.jsbsim.state import FrozenState, evaluate
from wind_factory.trim import TrimSpec, make_solver

N = 50
AIRFRAMES = ("c172x", "c310", "J3Cub")
#: re-evaluated accelerations at a stored root-finder trim: m/s^2 (u, v, w), rad/s^2 (p, q, r)
RECHECK_TOL = np.array([1e-6] * 3 + [1e-6] * 3)


@pytest.fixture(scope="module", params=AIRFRAMES)
def built(request, tmp_path_factory):
    name = request.param
    out = tmp_path_factory.mktemp(name) / f"{name}.parquet"
    rep = build_dataset(BuildConfig(samples=N, backend="jsbsim", fidelity="full", aircraft=name,
                                    workers=1, chunk_size=25), out, progress=False)
    return name, rep


@pytest.mark.slow
def test_dataset_at_the_default_envelope_converges_and_rechecks(built):
    name, rep = built
    df = ds.read_dataset(rep.out)
    meta = ds.read_metadata(rep.out)
    assert df.height == N and set(df["aircraft"]) == {name}
    # the sampling used is the airframe's envelope, and it is what the metadata says
    src = meta["sampling_source"]
    assert src["base"] == "airframe envelope from trim sweeps"
    for k, v in src["envelope"].items():
        assert meta["sampling"][k] == v, k
    lo, hi = meta["sampling"]["airspeed_range_mps"]
    band = src["envelope_notes"]["level_band_mps"]
    assert band[0] < lo < hi < band[1]
    assert df["airspeed_mps"].min() >= lo and df["airspeed_mps"].max() <= hi
    conv = df.filter(pl.col("converged"))
    assert conv.height >= 0.9 * N, df.select("fail_reason").drop_nulls().to_series().to_list()
    # JSBSim's accelerations at every stored converged state
    fdm = open_fdm(name)
    engines = propulsion_info(fdm)
    worst = np.zeros(6)
    for row in conv.iter_rows(named=True):
        state = FrozenState(
            phi_rad=row["phi_rad"], theta_rad=row["theta_rad"], psi_rad=row["psi_rad"],
            u_b_mps=row["u_b_mps"], v_b_mps=row["v_b_mps"], w_b_mps=row["w_b_mps"],
            altitude_m=row["altitude_m"], latitude_deg=row["latitude_deg"],
            longitude_deg=row["longitude_deg"],
            wind_ned_mps=(row["wind_n_mps"], row["wind_e_mps"], row["wind_d_mps"]),
            elevator_cmd=row["elevator_cmd"], aileron_cmd=row["aileron_cmd"],
            rudder_cmd=row["rudder_cmd"], throttle=row["throttle"])
        acc = evaluate(fdm, state, steady_engines=True, engines=engines)
        worst = np.maximum(worst, np.abs(acc))
        # and the stored state is the spec: airspeed through the stored wind
        assert math.isclose(get(fdm, P.vt), row["airspeed_mps"], rel_tol=1e-9)
    assert np.all(worst <= RECHECK_TOL), (name, worst)
    rate = rep.trims_per_s
    print(f"\n{name}: converged {conv.height}/{N}, {rate:.1f} trims/s, envelope {src['envelope']}")


def test_the_root_finder_holds_the_engines_true_steady_state():
    # a time simulation from a c310 trim (constant-speed propellers) keeps RPM and airspeed
    solver = make_solver(backend="jsbsim", aircraft="c310")
    r = solver.solve(TrimSpec(airspeed_mps=50.0, altitude_m=1000.0))
    assert r.converged, r.fail_reason
    fdm = solver.fdm
    rpm0 = [get(fdm, P.engine(i, "propeller-rpm")) for i in range(2)]
    fdm.set_trim_status(False)
    for _ in range(120):
        fdm.run()
    rpm1 = [get(fdm, P.engine(i, "propeller-rpm")) for i in range(2)]
    assert max(abs(a - b) for a, b in zip(rpm0, rpm1, strict=True)) < 0.5, (rpm0, rpm1)
    assert abs(get(fdm, P.vt) - 50.0) < 0.05


def test_what_the_backend_reads_from_the_airframe():
    solver = make_solver(backend="jsbsim", aircraft="c310")
    assert solver.n_engines == 2 and solver.steady_engines
    assert [e.kind for e in solver.engines] == ["piston", "piston"]
    assert all(e.governed and e.max_rpm == 2700 for e in solver.engines)
    assert all(x > 0 for x in solver.limits)
    c172 = make_solver(backend="jsbsim", aircraft="c172x")
    assert c172.n_engines == 1 and not c172.engines[0].governed
    maraal = make_solver(backend="jsbsim", aircraft="maraal")
    assert not maraal.steady_engines and maraal.engines[0].thruster == "direct"


@pytest.mark.parametrize("name, why", [("F450", "multirotor"), ("weather-balloon", "no engine"),
                                       ("SGS", "no engine"), ("ah1s", "rotor")])
def test_non_fixed_wing_airframes_are_rejected_up_front(name, why):
    with pytest.raises(AircraftLoadError) as e:
        make_solver(backend="jsbsim", aircraft=name)
    msg = str(e.value)
    assert isinstance(e.value, ValueError) and why in msg and name in msg and "\n" not in msg


def test_cli_rejects_f450_with_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    rc = cli.main(["--aircraft", "F450", "--samples", "5", "--workers", "1", "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "multirotor" in err, err
    assert not (tmp_path / "data").exists()


def test_time_limit_stops_a_trim():
    solver = make_solver(backend="jsbsim", aircraft="c172x", time_limit_s=1e-4)
    r = solver.solve(TrimSpec(airspeed_mps=40.0, altitude_m=1000.0))
    assert not r.converged and r.fail_reason.startswith("time limit")


def test_one_resolver_names_paths_and_roots(tmp_path):
    for name, source in (("maraal", "repo"), ("c172x", "jsbsim")):
        a, b = resolve_aircraft(name), locate_aircraft(name)
        assert (a.name, a.root_dir, a.xml_path, a.source) == (b.name, b.root_dir, b.xml_path, b.source)
        assert a.source == source
    # a user's JSBSim root with one aircraft, its folder, its file: all the same aircraft,
    # and JSBSim loads it (engines from JSBSim's own folder: the root has none)
    src = locate_aircraft("J3Cub").xml_path.parent
    shutil.copytree(src, tmp_path / "aircraft" / "J3Cub")
    xml = tmp_path / "aircraft" / "J3Cub" / "J3Cub.xml"
    for arg in (str(tmp_path), str(xml.parent), str(xml)):
        loc = locate_aircraft(arg)
        assert loc.xml_path == xml and loc.root_dir == tmp_path and loc.source == "path"
    fdm = open_fdm(str(tmp_path))
    assert fdm.get_propulsion().get_num_engines() == 1


def test_aircraft_list(capsys):
    assert cli.main(["--aircraft", "list"]) == 0
    out = capsys.readouterr().out
    assert "repo: " in out and "c310" in out and "F450" in out and "not trimmable" in out
