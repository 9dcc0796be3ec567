"""Heading invariance (issue 11, item 2): RMSE per 60-degree heading sector within 25 % of
the all-heading RMSE.

Set-up: models are trained on in-house sideslip trims flown at one ground track (north,
the factory's default and the paper's situation) and tested on trims flown at headings
uniform over 0-360 deg. A physical steady trim does not depend on the heading once the
wind turns with it (the in-house model's planet does not rotate), so an estimator that
is invariant does equally well in every sector; one that is not cannot. The measure is
the horizontal RMSE (north and east pooled: a rotation of the scenario leaves it
unchanged, while either component alone swaps along-nose and lateral errors) and the
down RMSE. The `paper` input set (no heading) must fail the check; the `autopilot` set in
its heading frame and the analytic wind triangle must pass.
"""
from __future__ import annotations

import numpy as np
import polars as pl
import pytest

from cnn.checkpoint import load_checkpoint
from cnn.metrics import horizontal_rmse, rmse, sector_rmse
from cnn.train import main as train_main
from cnn.train import predict_mps
from wind_factory import dataset as ds
from wind_factory.estimation import wind_triangle_frame
from wind_factory.factory.sampling import SamplingConfig, sample_specs
from wind_factory.trim import make_solver

WIND = ["wind_n_mps", "wind_e_mps", "wind_d_mps"]
TOL = 0.25


def _trims(track_mode: str, n: int, seed: int) -> pl.DataFrame:
    specs = sample_specs(SamplingConfig(track_mode=track_mode, lateral="sideslip"), seed, range(n))
    rows = []
    for i, r in enumerate(make_solver(backend="inhouse", method="batched").solve_many(specs)):
        row = r.as_row()
        row.update(sample_id=i, aircraft="maraal", backend="inhouse", fidelity="paper")
        rows.append(row)
    return ds.frame_from_rows(rows).filter(pl.col("converged"))


def _spread(heading, err) -> dict[str, float]:
    """max over sectors of |sector RMSE / all-heading RMSE - 1|, horizontal and down."""
    secs = sector_rmse(heading, err)
    assert all(s["n"] > 100 for s in secs)
    overall = {"horizontal": horizontal_rmse(err), "down": float(rmse(err[:, 2]))}
    return {k: max(abs(s["rmse_mps"][k] / overall[k] - 1.0) for s in secs) for k in overall}


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    root = tmp_path_factory.mktemp("heading")
    train = _trims("fixed", 4000, seed=0)
    path = root / "train_heading0.parquet"
    train.write_parquet(path)
    return root, path, _trims("uniform", 2500, seed=1)


@pytest.fixture(scope="module")
def trained(data):
    root, path, _ = data
    runs = {}
    for inputs in ("paper", "autopilot"):
        out = root / inputs
        assert train_main(["--data", str(path), "--out", str(out), "--epochs", "8", "--no-progress",
                           "--no-figures", "--no-export", "--inputs", inputs]) == 0
        runs[inputs] = load_checkpoint(out / "ckpt.pt")
    return runs


def _errors(test: pl.DataFrame, model, columns) -> np.ndarray:
    return predict_mps(model, test.select(columns).to_numpy()) - test.select(WIND).to_numpy()


@pytest.mark.slow
def test_autopilot_heading_frame_is_heading_invariant(data, trained):
    _, _, test = data
    model, ckpt = trained["autopilot"]
    err = _errors(test, model, ckpt["input_columns"])
    spread = _spread(test["psi_rad"].to_numpy(), err)
    assert spread["horizontal"] <= TOL and spread["down"] <= TOL, spread
    assert horizontal_rmse(err) < 1.0   # and it is an estimator, not a constant (mean: ~4 m/s)


@pytest.mark.slow
def test_paper_inputs_fail_the_check(data, trained):
    """Trained at one heading, the paper's inputs (no heading) give a good estimate near
    that heading and none elsewhere: the check must fail."""
    _, _, test = data
    model, ckpt = trained["paper"]
    err = _errors(test, model, ckpt["input_columns"])
    spread = _spread(test["psi_rad"].to_numpy(), err)
    assert spread["horizontal"] > TOL, spread
    near = np.abs(np.angle(np.exp(1j * test["psi_rad"].to_numpy()))) < np.radians(30)
    assert horizontal_rmse(err[near]) < 0.5 * horizontal_rmse(err[~near])


def test_wind_triangle_is_heading_invariant(data):
    _, _, test = data
    err = wind_triangle_frame(test) - test.select(WIND).to_numpy()
    spread = _spread(test["psi_rad"].to_numpy(), err)
    assert spread["horizontal"] <= TOL and spread["down"] <= TOL, spread
