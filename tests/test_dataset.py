import math

import polars as pl
import pytest

from wind_factory import dataset as ds
from wind_factory.trim.spec import TrimResult, TrimSpec


def _rows(n=3):
    rows = []
    for i in range(n):
        spec = TrimSpec(airspeed_mps=20.0 + i, altitude_m=500.0, wind_ned_mps=(1.0, 0.0, 0.0))
        r = TrimResult(spec=spec, method="fake", converged=i != 1,
                       fail_reason=None if i != 1 else "nope", elevator_rad=-0.05,
                       residuals=(0.0,) * 6).as_row()
        r.update(sample_id=i, aircraft="maraal", backend="fake", fidelity="full")
        rows.append(r)
    return rows


def test_schema_covers_as_row_and_has_docs():
    spec = TrimSpec(airspeed_mps=25.0, altitude_m=100.0)
    row = TrimResult(spec=spec, method="m", converged=True, fail_reason=None).as_row()
    extra = {"sample_id", "aircraft", "backend", "fidelity"}
    assert set(ds.SCHEMA) == set(row) | extra
    assert set(ds.COLUMN_DOCS) == set(ds.SCHEMA)
    assert ds.SCHEMA["sample_id"] == pl.Int64 and ds.SCHEMA["converged"] == pl.Boolean
    assert "sample_id" in ds.schema_doc()


def test_frame_from_rows_types_and_nulls():
    df = ds.frame_from_rows(_rows())
    assert list(df.columns) == list(ds.SCHEMA)
    assert dict(df.schema) == ds.SCHEMA
    assert df["fail_reason"].to_list() == [None, "nope", None]
    assert math.isnan(df["aileron_rad"][0])
    bad = _rows()
    for r in bad:
        del r["throttle"]
    with pytest.raises(ValueError, match="throttle"):
        ds.frame_from_rows(bad)


def test_write_read_roundtrip_with_metadata(tmp_path):
    df = ds.frame_from_rows(_rows())
    p = tmp_path / "d.parquet"
    ds.write_dataset(df, p, {"seed": 3, "sampling": {"a": [1, 2]}})
    back = ds.read_dataset(p)
    assert back.equals(df)
    lazy = ds.read_dataset(p, lazy=True)
    assert isinstance(lazy, pl.LazyFrame) and lazy.collect().equals(df)
    assert ds.read_metadata(p) == {"seed": 3, "sampling": {"a": [1, 2]}}
    assert ds.comparable(back.reverse()).equals(ds.comparable(df))
    assert "solve_time_s" not in ds.comparable(df).columns


def test_read_dataset_names_missing_and_mistyped_columns(tmp_path):
    df = ds.frame_from_rows(_rows())
    p1 = tmp_path / "missing.parquet"
    df.drop("beta_rad").write_parquet(p1)
    with pytest.raises(ValueError, match="missing column 'beta_rad'"):
        ds.read_dataset(p1)
    with pytest.raises(ValueError, match="beta_rad"):
        ds.read_dataset(p1, lazy=True)
    p2 = tmp_path / "mistyped.parquet"
    df.with_columns(pl.col("sample_id").cast(pl.Int32)).write_parquet(p2)
    with pytest.raises(ValueError, match="'sample_id' has dtype Int32"):
        ds.read_dataset(p2)
    with pytest.raises(ValueError, match="no 'wind_factory' metadata"):
        ds.read_metadata(p2)
    with pytest.raises(FileNotFoundError):
        ds.read_dataset(tmp_path / "nope.parquet")
    with pytest.raises(ValueError, match="frame to write"):
        ds.write_dataset(df.drop("method"), tmp_path / "x.parquet", {})


def test_schema_version_1_file_reads_under_todays_names(tmp_path):
    """A version-1 file held the ground track as ``heading_rad``; the reader renames it to
    ``track_rad`` (values untouched), eagerly and lazily. Writing the old name by hand is the
    independent reference: the file is what the version-1 factory wrote."""
    df = ds.frame_from_rows(_rows()).rename({"track_rad": "heading_rad"})
    df = df.with_columns(pl.Series("heading_rad", [0.1, 0.2, 0.3]))
    p = tmp_path / "v1.parquet"
    df.write_parquet(p)
    got = ds.read_dataset(p)
    assert "heading_rad" not in got.columns and got["track_rad"].to_list() == [0.1, 0.2, 0.3]
    assert ds.read_dataset(p, lazy=True).collect()["track_rad"].to_list() == [0.1, 0.2, 0.3]
    # a file with neither name is still refused, naming the column
    p2 = tmp_path / "none.parquet"
    df.drop("heading_rad").write_parquet(p2)
    with pytest.raises(ValueError, match="track_rad"):
        ds.read_dataset(p2)


def test_ground_velocity_columns_match_the_spec_and_older_files_get_them(tmp_path):
    """``v_n/v_e/v_d_mps`` rotate the trimmed body velocity out by the attitude; for a trim
    they must equal the ground velocity the spec asks for (`frames.ground_velocity_ned` of
    V, gamma, track and wind: an independent path). A version-2 file (no such columns) reads
    with them derived the same way."""
    import numpy as np

    from wind_factory.model.frames import ground_velocity_ned
    from wind_factory.trim import make_solver

    specs = [TrimSpec(airspeed_mps=24.0 + i, altitude_m=600.0, gamma_rad=0.05 * (i - 1), track_rad=1.0 + i,
                      wind_ned_mps=(3.0, -4.0, 0.5), lateral=lat)
             for i in range(3) for lat in ("sideslip", "crab")]
    rows = []
    for i, r in enumerate(make_solver(backend="inhouse", method="batched").solve_many(specs)):
        assert r.converged
        row = r.as_row()
        row.update(sample_id=i, aircraft="maraal", backend="inhouse", fidelity="paper")
        rows.append(row)
    df = ds.frame_from_rows(rows)
    G, _ = ground_velocity_ned(df["airspeed_mps"].to_numpy(), df["gamma_rad"].to_numpy(),
                               df["track_rad"].to_numpy(),
                               df.select("wind_n_mps", "wind_e_mps", "wind_d_mps").to_numpy())
    assert np.max(np.abs(df.select("v_n_mps", "v_e_mps", "v_d_mps").to_numpy() - G)) < 1e-10
    p = tmp_path / "v2.parquet"
    df.drop("v_n_mps", "v_e_mps", "v_d_mps").write_parquet(p)
    got = ds.read_dataset(p)
    for c in ds.GROUND_VELOCITY_COLUMNS:
        assert np.allclose(got[c].to_numpy(), df[c].to_numpy(), rtol=0, atol=1e-12)
    assert ds.read_dataset(p, lazy=True).collect()["v_d_mps"].len() == len(specs)


def test_the_learning_side_uses_this_schema():
    """cnn.data.TRIM_SCHEMA was a stale 34-column copy; it is now the factory's own, and the
    synthetic table the CNN tests train on is a valid dataset frame."""
    from cnn.data import TRIM_SCHEMA
    from cnn.synthetic import make_synthetic_trims
    assert TRIM_SCHEMA == ds.SCHEMA and list(TRIM_SCHEMA) == list(ds.SCHEMA)
    df = make_synthetic_trims(20)
    ds.validate_schema(df.schema, where="synthetic")
    assert list(df.columns) == list(ds.SCHEMA)
