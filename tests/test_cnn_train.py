"""Training pipeline: data loading, the split, metrics, baselines, determinism, run
outputs and bad-input handling of ``wf-train-cnn``."""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import polars as pl
import pytest
import torch

from cnn.baselines import MeanBaseline, OLSBaseline
from cnn.checkpoint import load_checkpoint
from cnn.data import DataError, load_trim_table, read_split, split_by_sample_id
from cnn.metrics import PAPER_TABLE3, error_metrics, mae, rmse
from cnn.synthetic import make_synthetic_trims, wind_function
from cnn.train import main, predict_mps

REPO = Path(__file__).resolve().parents[1]
COMPONENTS = ("north", "east", "down")


@pytest.fixture(scope="module")
def trims(tmp_path_factory) -> Path:
    """600 synthetic trims, about 5 % not converged (with NaN controls)."""
    path = tmp_path_factory.mktemp("cnn_train") / "trims.parquet"
    make_synthetic_trims(600, seed=3, failed_fraction=0.05).write_parquet(path)
    return path


def _train(data: Path, out: Path, *extra: str) -> int:
    return main(["--data", str(data), "--out", str(out), "--epochs", "2", "--no-progress", *extra])


# ---- data --------------------------------------------------------------------------
def test_load_keeps_only_converged(trims):
    df = pl.read_parquet(trims)
    table = load_trim_table(trims)
    n_conv = int(df["converged"].sum())
    assert len(table) == n_conv and table.n_not_converged == df.height - n_conv
    assert table.inputs.shape == (n_conv, 8) and table.outputs.shape == (n_conv, 3)
    assert np.isfinite(table.inputs).all()
    ids = set(df.filter(pl.col("converged"))["sample_id"].to_list())
    assert set(table.sample_id.tolist()) == ids


def test_synthetic_wind_is_the_known_function(trims):
    table = load_trim_table(trims)
    resid = table.outputs - wind_function(table.inputs)
    assert np.abs(resid.std(axis=0) - 0.1).max() < 0.03  # the noise level


# ---- split -------------------------------------------------------------------------
def test_split_fractions_disjoint_reproducible():
    ids = np.arange(1000, 3000)
    s = split_by_sample_id(ids, seed=7)
    assert s.test_ids.size == 300  # 15 % of 2000
    assert s.val_ids.size == 255  # 15 % of the remaining 1700
    assert s.train_ids.size == 2000 - 300 - 255
    parts = [set(s.train_ids.tolist()), set(s.val_ids.tolist()), set(s.test_ids.tolist())]
    assert not (parts[0] & parts[1]) and not (parts[0] & parts[2]) and not (parts[1] & parts[2])
    assert set().union(*parts) == set(ids.tolist())
    again = split_by_sample_id(np.random.default_rng(0).permutation(ids), seed=7)  # row order is irrelevant
    for a, b in zip((s.train_ids, s.val_ids, s.test_ids), (again.train_ids, again.val_ids, again.test_ids),
                    strict=True):
        np.testing.assert_array_equal(a, b)
    other = split_by_sample_id(ids, seed=8)
    assert not np.array_equal(s.test_ids, other.test_ids)


def test_split_keeps_rows_of_one_sample_together():
    ids = np.repeat(np.arange(200), 3)  # three rows per sample (e.g. three backends)
    s = split_by_sample_id(ids, seed=0)
    m_tr, m_va, m_te = s.masks(ids)
    assert (m_tr.astype(int) + m_va + m_te == 1).all()
    for mask in (m_tr, m_va, m_te):
        rows = ids[mask]
        assert all((rows == i).sum() == 3 for i in np.unique(rows))
    assert s.test_ids.size == 30 and s.val_ids.size == 26


def test_split_needs_three_samples():
    with pytest.raises(DataError):
        split_by_sample_id(np.array([1, 1, 2]), seed=0)


# ---- metrics -----------------------------------------------------------------------
def test_metrics_against_numpy_on_known_errors():
    y_true = np.zeros((4, 3))
    errors = np.array([[1.0, -2.0, 0.0], [-1.0, 2.0, 0.0], [3.0, 0.0, 0.5], [-3.0, 0.0, -0.5]])
    m = error_metrics(y_true, errors)
    assert m["rmse_mps"]["north"] == pytest.approx(np.sqrt((1 + 1 + 9 + 9) / 4))
    assert m["mae_mps"]["north"] == pytest.approx(2.0)
    assert m["rmse_mps"]["east"] == pytest.approx(np.sqrt(2.0))
    assert m["mae_mps"]["down"] == pytest.approx(0.25)
    assert m["rmse_mps"]["all"] == pytest.approx(np.sqrt(np.mean(errors ** 2)))
    assert m["mae_mps"]["all"] == pytest.approx(np.mean(np.abs(errors)))
    assert m["bias_mps"]["north"] == pytest.approx(0.0)
    assert m["n_samples"] == 4


def test_rmse_is_never_below_mae():
    rng = np.random.default_rng(0)
    for dist in (rng.normal(size=(500, 3)), rng.standard_cauchy(size=(500, 3)), rng.uniform(-1, 1, (500, 3))):
        m = error_metrics(np.zeros_like(dist), dist)
        for c in (*COMPONENTS, "all"):
            assert m["rmse_mps"][c] >= m["mae_mps"][c]
    e = np.full((10, 3), 2.5)  # equality for constant |error|
    assert rmse(e) == pytest.approx(mae(e))
    # the paper's Table 3 as printed violates it in every row (docs/paper-departures.md §9)
    assert all(PAPER_TABLE3["mae_mps"][c] > PAPER_TABLE3["rmse_mps"][c] for c in (*COMPONENTS, "all"))


def test_baselines():
    rng = np.random.default_rng(1)
    x = rng.normal(size=(200, 8)) * np.arange(1, 9)
    b = rng.normal(size=(8, 3))
    y = x @ b + np.array([1.0, -2.0, 3.0])
    np.testing.assert_allclose(OLSBaseline().fit(x, y).predict(x), y, atol=1e-9)
    mean = MeanBaseline().fit(x, y)
    np.testing.assert_allclose(mean.predict(x[:5]), np.tile(y.mean(0), (5, 1)))


# ---- the training layout -----------------------------------------------------------
@pytest.mark.parametrize("arch,outputs",
                         [("cnn", "per-component"), ("cnn", "joint"), ("mlp", "per-component")])
def test_packed_training_layout_is_the_model(arch, outputs):
    from cnn.fit import _PackedDense
    from cnn.model import build_model

    torch.manual_seed(4)
    model = build_model(arch, outputs=outputs)
    packed = _PackedDense(model)
    z = torch.randn(33, 8)
    with torch.no_grad():
        torch.testing.assert_close(packed(z), model.forward_standardized(z), rtol=1e-5, atol=1e-6)
        for p in packed.params:  # change the packed copy, write it back, compare again
            p.add_(0.01 * torch.randn_like(p))
    packed.write_back()
    with torch.no_grad():
        torch.testing.assert_close(packed(z), model.forward_standardized(z), rtol=1e-5, atol=1e-6)


# ---- a training run ----------------------------------------------------------------
@pytest.fixture(scope="module")
def run_dir(trims, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("cnn_run") / "run"
    assert _train(trims, out, "--no-export", "--outputs", "per-component") == 0
    return out


@pytest.mark.slow
def test_run_outputs(run_dir, trims):
    metrics = json.loads((run_dir / "metrics.json").read_text())
    for key in ("rmse_mps", "mae_mps"):
        assert set(metrics["test"][key]) == {"north", "east", "down", "all"}
        for c in metrics["test"][key]:
            assert np.isfinite(metrics["test"][key][c])
            assert metrics["test"]["rmse_mps"][c] >= metrics["test"]["mae_mps"][c]
    for base in ("train_mean", "ols"):
        assert set(metrics["baselines"][base]["test"]["rmse_mps"]) == {"north", "east", "down", "all"}
    assert metrics["paper_table3"]["rmse_mps"]["all"] == 7.03
    table = load_trim_table(trims)
    assert metrics["n_train"] + metrics["n_val"] + metrics["n_test"] == len(table)
    # the split file matches the counts and is the seeded split of the converged ids
    split = read_split(run_dir / "split.json")
    assert split.test_ids.size == metrics["n_test"] and split.val_ids.size == metrics["n_val"]
    expected = split_by_sample_id(table.sample_id, seed=0)
    np.testing.assert_array_equal(split.test_ids, expected.test_ids)
    history = json.loads((run_dir / "history.json").read_text())
    assert [h["epoch"] for h in history] == [1, 2]
    assert all(np.isfinite(h["train_mse"]) and np.isfinite(h["val_mse"]) for h in history)


@pytest.mark.slow
def test_run_figures(run_dir):
    for name in ("fig4_mse.png", "fig5_estimated_vs_actual.png", "scatter_pred_vs_true.png"):
        data = (run_dir / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_checkpoint_reproduces_test_metrics(run_dir, trims):
    model, ckpt = load_checkpoint(run_dir / "ckpt.pt")
    assert ckpt["arch"] == "cnn" and ckpt["model_args"]["outputs"] == "per-component"
    assert ckpt["config"]["epochs"] == 2 and "optimizer" in ckpt
    table = load_trim_table(trims)
    split = read_split(run_dir / "split.json")
    test = split.masks(table.sample_id)[2]
    m = error_metrics(table.outputs[test], predict_mps(model, table.inputs[test]))
    saved = json.loads((run_dir / "metrics.json").read_text())["test"]
    for key in ("rmse_mps", "mae_mps"):
        for c in saved[key]:
            assert m[key][c] == pytest.approx(saved[key][c], abs=1e-9)
    # the standardisation is the training split's
    train = split.masks(table.sample_id)[0]
    np.testing.assert_allclose(model.input_mean.numpy(), table.inputs[train].mean(0), rtol=1e-6)
    np.testing.assert_allclose(model.output_std.numpy(), table.outputs[train].std(0), rtol=1e-6)


@pytest.mark.parametrize("outputs", ["joint", "per-component"])
def test_same_seed_same_metrics(trims, tmp_path, outputs):
    before = (torch.get_num_threads(), torch.are_deterministic_algorithms_enabled())
    results = []
    for name in ("a", "b"):
        assert _train(trims, tmp_path / name, "--no-export", "--no-figures", "--outputs", outputs) == 0
        results.append(json.loads((tmp_path / name / "metrics.json").read_text()))
    a, b = results
    for key in ("rmse_mps", "mae_mps"):
        for c in ("north", "east", "down", "all"):
            assert abs(a["test"][key][c] - b["test"][key][c]) <= 1e-6
            assert abs(a["baselines"]["ols"]["test"][key][c] - b["baselines"]["ols"]["test"][key][c]) <= 1e-12
    assert a["best_epoch"] == b["best_epoch"]
    assert (torch.get_num_threads(), torch.are_deterministic_algorithms_enabled()) == before  # restored


def test_learns_the_smooth_function(tmp_path):
    data = tmp_path / "trims.parquet"
    make_synthetic_trims(1500, seed=5, failed_fraction=0.0).write_parquet(data)
    assert main(["--data", str(data), "--out", str(tmp_path / "run"), "--epochs", "8", "--no-progress",
                 "--no-export", "--no-figures", "--batch-size", "32"]) == 0
    m = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert m["test"]["rmse_mps"]["all"] < 0.5 * m["baselines"]["train_mean"]["test"]["rmse_mps"]["all"]


# ---- bad input ---------------------------------------------------------------------
def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "Traceback" not in err[0]
    return err[0]


def test_missing_file(tmp_path, capsys):
    assert _train(tmp_path / "nope.parquet", tmp_path / "run") == 2
    assert "no such file" in _one_line_error(capsys)
    assert not (tmp_path / "run").exists()


def test_missing_columns(trims, tmp_path, capsys):
    bad = tmp_path / "bad.parquet"
    pl.read_parquet(trims).drop("throttle", "u_b_mps").write_parquet(bad)
    assert _train(bad, tmp_path / "run") == 2
    line = _one_line_error(capsys)
    assert "throttle" in line and "u_b_mps" in line


def test_no_converged_rows(trims, tmp_path, capsys):
    bad = tmp_path / "failed.parquet"
    pl.read_parquet(trims).with_columns(pl.lit(False).alias("converged")).write_parquet(bad)
    assert _train(bad, tmp_path / "run") == 2
    assert "no converged rows" in _one_line_error(capsys)


def test_not_a_table(tmp_path, capsys):
    bad = tmp_path / "junk.parquet"
    bad.write_bytes(b"not parquet at all")
    assert _train(bad, tmp_path / "run") == 2
    _one_line_error(capsys)


@pytest.mark.slow
def test_script_exit_code_without_traceback(tmp_path):
    proc = subprocess.run([sys.executable, str(REPO / "scripts" / "train_cnn.py"), "--data",
                           str(tmp_path / "missing.parquet"), "--out", str(tmp_path / "run")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_filter_by_aircraft(tmp_path, capsys):
    a = make_synthetic_trims(200, seed=0, aircraft="maraal")
    b = make_synthetic_trims(200, seed=1, aircraft="other").with_columns(pl.col("sample_id") + 1000)
    data = tmp_path / "mixed.parquet"
    pl.concat([a, b]).write_parquet(data)
    table = load_trim_table(data, filters={"aircraft": "maraal"})
    assert len(table) == int(a["converged"].sum()) and table.sample_id.max() < 1000
    assert any("aircraft has 2 values" in note for note in load_trim_table(data).notes)
    assert _train(data, tmp_path / "run", "--aircraft", "nothing") == 2
    assert "aircraft=nothing" in _one_line_error(capsys)


def test_default_outputs_is_joint():
    from cnn.train import TrainConfig
    assert TrainConfig(data="x.parquet").outputs == "joint"


@pytest.mark.parametrize("field, value", [
    ("epochs", 0), ("epochs", 2.5), ("batch_size", -1), ("threads", True), ("lr", 0.0), ("lr", math.inf),
    ("seed", 1.5), ("noise_seed", "3"), ("test_fraction", 1.0), ("val_fraction", 0.0),
    ("outputs", "both"), ("arch", "rnn"), ("inputs", "nope"), ("frame", "body"),
])
def test_train_config_rejects_a_bad_value_naming_the_field(field, value):
    """Each field out of the range its CLI option enforces (positive_int, positive_float,
    open_fraction, the choices) raises TrainConfigError, an InputError (exit 2 in a CLI), whose
    line names the field; the same config with the default value is accepted."""
    from cnn.train import TrainConfig, TrainConfigError
    from wind_factory.errors import InputError
    TrainConfig(data="x.parquet")
    with pytest.raises(TrainConfigError, match=f"^{field}: ") as e:
        TrainConfig(data="x.parquet", **{field: value})
    assert isinstance(e.value, InputError)


def test_train_config_is_frozen():
    import dataclasses

    from cnn.train import TrainConfig
    cfg = TrainConfig(data="x.parquet")
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.epochs = 3


def _default_mismatches(parser) -> list[str]:
    """The TrainConfig fields whose CLI default (read from the parser) is not the field's own
    default (read from the dataclass)."""
    import dataclasses

    from cnn.train import TrainConfig
    return [f.name for f in dataclasses.fields(TrainConfig)
            if f.default is not dataclasses.MISSING and parser.get_default(f.name) != f.default]


def test_cli_defaults_are_the_train_config_defaults():
    """Every option's default, read from the parser, equals the TrainConfig field's default,
    read from the dataclass (and the CLI's config with only --data is TrainConfig(data=...)).
    The check fails on a parser whose default differs (the check of the check)."""
    from cnn.train import TrainConfig, build_parser, parse_args
    assert _default_mismatches(build_parser()) == []
    assert parse_args(["--data", "x.parquet"]) == TrainConfig(data="x.parquet")
    changed = build_parser()
    changed.set_defaults(epochs=7, lr=0.5)
    assert _default_mismatches(changed) == ["epochs", "lr"]
