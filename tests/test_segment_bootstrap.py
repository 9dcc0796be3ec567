"""benchmarks/segment_bootstrap.py on pieces whose errors are known by construction: a method
that reports the total wind has turbulence gain 1 and the turbulence's RMS as its error against
the steady wind; one that reports the steady wind has gain 0 and no error; the difference's
interval excludes 0; the per-flight running mean is the mean of the pieces so far."""

import importlib.util
from pathlib import Path

import numpy as np
import polars as pl
import pytest

PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "segment_bootstrap.py"


@pytest.fixture(scope="module")
def sb():
    spec = importlib.util.spec_from_file_location("segment_bootstrap", PATH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def pieces(n_flights=12, per=5, seed=0):
    rng = np.random.default_rng(seed)
    fid = np.repeat(np.arange(n_flights), per)
    steady = np.repeat(rng.normal(size=(n_flights, 3)), per, axis=0)
    turb = 0.4 * rng.normal(size=(n_flights * per, 3))
    cols = {"flight_id": fid, "t_start_s": np.tile(np.arange(per) * 30.0, n_flights)}
    for i, c in enumerate("ned"):
        cols[f"true_wind_steady_{c}_mps"] = steady[:, i]
        cols[f"true_wind_{c}_mps"] = steady[:, i] + turb[:, i]
        cols[f"wind_{c}_mps_follows"] = steady[:, i] + turb[:, i]
        cols[f"wind_{c}_mps_knows"] = steady[:, i]
    return pl.DataFrame(cols), turb


def test_known_errors_gains_and_intervals(sb, tmp_path, capsys):
    seg, turb = pieces()
    # order must not matter
    seg.sample(fraction=1.0, shuffle=True, seed=1).write_parquet(tmp_path / "s.parquet")
    assert sb.main([str(tmp_path / "s.parquet"), "--methods", "follows", "knows", "--reps", "500"]) == 0
    out = capsys.readouterr().out
    rms = np.sqrt(np.mean(turb[:, 2] ** 2))
    down = next(line for line in out.splitlines() if line.strip().startswith("down:"))
    assert f"follows {rms:.3f}" in down and "knows 0.000" in down
    assert "turbulence gain follows 1.00, knows 0.00" in down
    diff = out.splitlines()[out.splitlines().index(down) + 1]
    lo, hi = (float(x) for x in diff.split("[")[1].rstrip("]").split(","))
    assert 0 < lo < rms < hi   # follows - knows: positive, and the interval holds the full-sample value


def test_flight_running_mean_is_causal(sb):
    seg, _ = pieces(n_flights=2, per=3)
    out = sb.with_flight_means(seg.sort(["flight_id", "t_start_s"]), ["follows"])
    for f in (0, 1):
        x = out.filter(pl.col("flight_id") == f)
        e = x["wind_d_mps_follows"].to_numpy()
        assert np.allclose(x["wind_d_mps_follows+flight"].to_numpy(), np.cumsum(e) / np.arange(1, 4))
