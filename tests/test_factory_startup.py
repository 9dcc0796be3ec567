"""Start-up and per-row costs of a build (issue 23) without changing a bit of the data:

* the sampling's reused Philox (`sampling._Draws`, its state reset per sample) gives exactly
  the numbers of a new ``Philox(key=[seed, i])`` per sample (the documented generator);
* the rows' columns made without polars (`dataset.columns_from_rows`, what a worker hands
  back) make the same frame as the row-wise construction they replace (written out here as
  the reference: a list per column, polars converting), NaN-filled engine columns, nulls
  and all.
"""

from __future__ import annotations

import math

import numpy as np
import polars as pl
import pytest

from wind_factory import dataset as ds
from wind_factory.factory.sampling import SamplingConfig, _Draws, sample_generator, sample_spec


def test_reused_philox_draws_equal_a_new_generator_per_sample():
    """Exact equality over 2,000 ids and five seeds (0, small, the largest allowed): the
    state a keyed Philox starts from is the whole state; one ulp off anywhere fails."""
    d = _Draws()
    rng = np.random.default_rng(7)
    ids = [*range(1000), *(int(i) for i in rng.integers(0, 2**63 - 1, 1000))]
    for seed in (0, 1, 31, 12345678901234, 2**63 - 1):
        for i in ids:
            assert d.uniforms(seed, i, 8) == sample_generator(seed, i).random(8).tolist()
    # the check of the check: the next sample's draws are not this one's
    assert d.uniforms(0, 5, 7) != sample_generator(0, 6).random(7).tolist()


def test_sample_spec_is_the_same_with_or_without_a_shared_generator():
    cfg = SamplingConfig(track_mode="uniform")
    d = _Draws()
    for i in (0, 1, 999, 10**12):
        assert sample_spec(cfg, 3, i, d) == sample_spec(cfg, 3, i)


def _rows():
    base = {c: 0.5 for c, t in ds.schema_dtypes().items() if t == pl.Float64}
    base.update(sample_id=0, aircraft="maraal", backend="jsbsim", fidelity="full",
                lateral_mode="sideslip", converged=True, fail_reason=None, iterations=3,
                method="root")
    rows = []
    for i in range(5):
        r = {**base, "sample_id": i, "throttle": 0.1 * i + 1e-17, "converged": i % 2 == 0,
             "fail_reason": None if i % 2 == 0 else f"failed {i}", "alpha_rad": math.nan if i == 3 else 0.1}
        if i != 2:  # one row (a trim that raised) without the per-engine and parameter columns
            r.update({"engine0_rpm": 2000.0 + i, "param:maraal/aero/CD0": 0.03 + i * 1e-9})
        rows.append(r)
    rows[4]["aileron_rad"] = None  # a null in a float column stays a null
    return rows


def _reference_frame(rows):
    """The row-wise construction the columns replace (the code before this change)."""
    engines = ds.engine_columns({c for r in rows for c in r})
    params = ds.param_columns(c for r in rows for c in r)
    schema = {**ds.schema_dtypes(), **{c: pl.Float64 for c in engines + params}}
    return pl.DataFrame({c: [r.get(c, float("nan")) for r in rows] for c in schema}, schema=schema)


def test_columns_make_the_frame_the_rows_made():
    rows = _rows()
    cols = ds.columns_from_rows(rows)
    assert isinstance(cols["throttle"], np.ndarray) and isinstance(cols["aileron_rad"], list)
    got, ref = ds.frame_from_columns(cols), _reference_frame(rows)
    assert got.schema == ref.schema and got.equals(ref, null_equal=True)
    assert got["engine0_rpm"][2] is not None and math.isnan(got["engine0_rpm"][2])
    assert got["aileron_rad"].null_count() == 1
    # the check of the check: one ulp in one value is seen
    rows[1]["throttle"] = float(np.nextafter(rows[1]["throttle"], 1.0))
    assert not ds.frame_from_rows(rows).equals(ref, null_equal=True)


def test_a_row_missing_a_schema_column_is_named():
    rows = _rows()
    del rows[0]["theta_rad"]
    with pytest.raises(ValueError, match="theta_rad"):
        ds.columns_from_rows(rows)
