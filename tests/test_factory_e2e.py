"""End to end with the real solvers. Each solver is built in a fixture: a solver that cannot
be built is an error of the test, never a skip."""

import math
from dataclasses import replace

import polars as pl
import pytest

from wind_factory import dataset as ds
from wind_factory.factory import BuildConfig, build_dataset, cli
from wind_factory.trim import make_solver

N = 40


@pytest.fixture(scope="module")
def inhouse_solver():
    """The factory's in-house solver (the batched root-finder at the paper level)."""
    solver = make_solver(backend="inhouse", fidelity="paper", method="batched")
    assert solver.backend == "inhouse" and solver.method == "batched"
    return solver


@pytest.fixture(scope="module")
def jsbsim_solver():
    """The JSBSim solver at the full level (the factory's default)."""
    solver = make_solver(backend="jsbsim", fidelity="full")
    assert solver.backend == "jsbsim"
    return solver


@pytest.fixture(scope="module")
def two_workers(inhouse_solver, tmp_path_factory):
    p = tmp_path_factory.mktemp("e2e") / "inhouse2.parquet"
    assert cli.main(["--backend", "inhouse", "--fidelity", "paper", "--samples", str(N),
                     "--chunk-size", "10", "--workers", "2", "--no-progress", "--out", str(p)]) == 0
    return p


@pytest.mark.slow
def test_inhouse_dataset_is_sane(two_workers):
    df = ds.read_dataset(two_workers)
    assert df.height == N and df["sample_id"].to_list() == list(range(N))
    assert set(df["backend"]) == {"inhouse"} and set(df["fidelity"]) == {"paper"}
    conv = df.filter(pl.col("converged"))
    assert conv.height >= 0.8 * N, df.select("fail_reason").drop_nulls().to_series().to_list()
    assert conv["fail_reason"].null_count() == conv.height
    assert (conv["residual_max"] < 1e-3).all()
    for c in ("elevator_rad", "throttle", "alpha_rad", "theta_rad", "u_b_mps", "ground_speed_mps"):
        assert conv[c].is_finite().all(), c
    # a sanity check of the kinematics: ground speed is |body velocity relative to ground|
    vb = (conv["u_b_mps"] ** 2 + conv["v_b_mps"] ** 2 + conv["w_b_mps"] ** 2).sqrt()
    assert ((vb - conv["ground_speed_mps"]).abs() < 1e-6 * conv["ground_speed_mps"]).all()
    m = ds.read_metadata(two_workers)
    assert m["backend"] == "inhouse" and m["aircraft"]["name"] == "maraal"
    assert m["method"] == "batched" and set(df["method"]) == {"inhouse-batched"}
    assert not math.isnan(df["solve_time_s"].sum())


@pytest.mark.slow
def test_inhouse_one_worker_equals_two_workers_and_the_solver_in_process(two_workers, inhouse_solver,
                                                                         tmp_path):
    # the backend's own fidelity is the default: no fidelity given
    rep = build_dataset(BuildConfig(samples=N, chunk_size=10, workers=1, backend="inhouse"),
                        tmp_path / "inhouse1.parquet", progress=False)
    a, b = ds.read_dataset(rep.out), ds.read_dataset(two_workers)
    assert ds.comparable(a).equals(ds.comparable(b))
    # chunk 1 (rows 10-19, one solve_many batch) is what the solver gives in this process for
    # the specs those rows state: nothing is lost on the way through workers and Parquet
    rows = a.slice(10, 10)
    direct = ds.frame_from_rows(
        {**r.as_row(), "sample_id": row["sample_id"], "aircraft": "maraal", "backend": "inhouse",
         "fidelity": "paper"}
        for r, row in zip(inhouse_solver.solve_many([_spec(x) for x in rows.iter_rows(named=True)]),
                          rows.iter_rows(named=True), strict=True))
    assert ds.comparable(direct).equals(ds.comparable(rows))


def _spec(row):
    from wind_factory.trim import TrimSpec
    return TrimSpec(airspeed_mps=row["airspeed_mps"], altitude_m=row["altitude_m"],
                    gamma_rad=row["gamma_rad"], track_rad=row["track_rad"],
                    wind_ned_mps=(row["wind_n_mps"], row["wind_e_mps"], row["wind_d_mps"]),
                    lateral=row["lateral_mode"], latitude_deg=row["latitude_deg"],
                    longitude_deg=row["longitude_deg"])


JSBSIM = BuildConfig(samples=24, chunk_size=6, backend="jsbsim", fidelity="full")


def _jsbsim_build(path, **config):
    return ds.read_dataset(build_dataset(replace(JSBSIM, **config), path, progress=False).out)


@pytest.mark.slow
def test_jsbsim_chunk_scope_one_worker_equals_two_workers(jsbsim_solver, tmp_path):
    a = _jsbsim_build(tmp_path / "j1.parquet", workers=1, solver_scope="chunk")
    b = _jsbsim_build(tmp_path / "j2.parquet", workers=2, solver_scope="chunk")
    assert ds.comparable(a).equals(ds.comparable(b))
    assert set(a["backend"]) == {"jsbsim"} and a.height == 24


@pytest.mark.parametrize("method", ["root", "jsbsim"])
@pytest.mark.slow
def test_jsbsim_worker_scope_one_worker_equals_two_workers(jsbsim_solver, tmp_path, method):
    # one solver reused per worker, different chunking: a trim depends on its spec alone
    a = _jsbsim_build(tmp_path / "j1.parquet", workers=1, method=method, chunk_size=24)
    b = _jsbsim_build(tmp_path / "j2.parquet", workers=2, method=method, chunk_size=5)
    assert ds.comparable(a).equals(ds.comparable(b))
    assert a["converged"].mean() > 0.9
