"""The in-house batched solver's columnar results (`TrimTable`): the same numbers as its
TrimResults and as their dataset rows, bit for bit; and a spec's result does not depend on
the batch it is solved in.

Why bit for bit (not a tolerance): the table and the objects are two views of one solve, and
the factory writes the table's rows where it used to write the objects' rows: any
difference at all would make a rebuilt dataset differ from the old one. Every row of a batch
is an independent 6x6 Newton (elementwise numpy arithmetic, one LAPACK solve per row), so
neither its neighbours nor the batch size may change a single bit of it.
"""

import math
import struct
from dataclasses import fields, replace

import numpy as np
import pytest

from wind_factory import dataset as ds
from wind_factory.factory.work import result_rows
from wind_factory.trim import TrimResult, TrimSpec, make_solver
from wind_factory.trim.crosscheck import crosscheck_specs
from wind_factory.trim.spec import STATE_FIELDS, TrimTable, result_row

SKIP = ("solve_time_s", "solver_result")   # wall time differs between two solves


def _bits(v):
    """A value's exact identity: floats by their IEEE bytes (NaN and -0.0 included)."""
    if isinstance(v, float):
        return struct.pack("<d", v)
    if isinstance(v, (tuple, list)):
        return tuple(_bits(x) for x in v)
    if isinstance(v, dict):
        return {k: _bits(x) for k, x in v.items()}
    return v


def differences(a: list[TrimResult], b: list[TrimResult]) -> list[tuple[int, str]]:
    """(row, field) wherever two lists of TrimResults differ in any bit (timing left out)."""
    assert len(a) == len(b)
    return [(i, f.name) for i, (x, y) in enumerate(zip(a, b, strict=True)) for f in fields(TrimResult)
            if f.name not in SKIP and _bits(getattr(x, f.name)) != _bits(getattr(y, f.name))]


def row_differences(a: list[dict], b: list[dict]) -> list[tuple[int, str]]:
    assert len(a) == len(b)
    return [(i, k) for i, (x, y) in enumerate(zip(a, b, strict=True)) for k in x.keys() | y.keys()
            if k not in SKIP and _bits(x.get(k)) != _bits(y.get(k))]


@pytest.fixture(scope="module")
def solver():
    return make_solver(backend="inhouse", method="batched")


@pytest.fixture(scope="module")
def specs():
    """Random straight specs of both lateral modes (a few fail: saturated controls), one
    whose wind is stronger than its airspeed (no trim to look for)."""
    out = crosscheck_specs(400, seed=11)
    out.insert(17, TrimSpec(airspeed_mps=15.0, altitude_m=300.0, wind_ned_mps=(-30.0, 0.0, 0.0)))
    return out


def test_table_is_the_objects_and_their_rows_bit_for_bit(solver, specs):
    table = solver.solve_table(specs)
    objects = solver.solve_many(specs)
    assert isinstance(table, TrimTable) and len(table) == len(specs)
    assert 0 < int(table.converged.sum()) < len(specs)      # both kinds of rows are checked
    assert not table.converged[17] and math.isnan(table.alpha_rad[17])
    assert differences(table.results(), objects) == []
    assert differences([table.result(i) for i in range(len(table))], objects) == []
    assert row_differences(table.as_rows(), [r.as_row() for r in objects]) == []
    # the factory's rows of an in-house batch are these rows
    assert row_differences(result_rows(solver, specs), [r.as_row() for r in objects]) == []
    # the columns read as TrimResult's field names, with the same meanings
    assert np.array_equal(table.theta_rad, [r.theta_rad for r in objects], equal_nan=True)


def test_a_planted_difference_is_found(solver, specs):
    """The comparisons above can fail: one column's value moved by one ulp, one fail
    reason changed, each is reported at its row and field."""
    table = solver.solve_table(specs[:40])
    objects = table.results()
    i = int(np.nonzero(table.converged)[0][3])
    values = dict(table.values)
    values["beta_rad"] = values["beta_rad"].copy()
    values["beta_rad"][i] = np.nextafter(values["beta_rad"][i], np.inf)
    planted = replace(table, values=values)
    assert differences(planted.results(), objects) == [(i, "beta_rad")]
    assert row_differences(planted.as_rows(), [r.as_row() for r in objects]) == [(i, "beta_rad")]
    j = int(np.nonzero(~table.converged)[0][0])
    reasons = list(table.fail_reason)
    reasons[j] = "something else"
    assert differences(replace(table, fail_reason=tuple(reasons)).results(), objects) == [(j, "fail_reason")]


def test_a_spec_gives_the_same_result_in_any_batch(solver, specs):
    """solve() vs solve_many() vs the batch shuffled vs small sub-batches: the same bits.
    Single specs and small batches end with few rows active, where a residual on Python
    floats would differ from numpy's in the last bit (math.atan2 vs np.arctan2)."""
    full = solver.solve_many(specs)
    rng = np.random.default_rng(5)
    perm = rng.permutation(len(specs))
    shuffled = solver.solve_many([specs[k] for k in perm])
    assert differences([full[k] for k in perm], shuffled) == []
    singles = [solver.solve(s) for s in specs[:60]]
    assert differences(full[:60], singles) == []
    subs = [r for b in range(0, len(specs), 7) for r in solver.solve_many(specs[b:b + 7])]
    assert differences(full, subs) == []


def test_state_fields_are_trimresult_fields_and_dataset_columns():
    """One list: TrimResult's state/control fields, in its order, all dataset columns."""
    names = [f.name for f in fields(TrimResult)]
    assert STATE_FIELDS == tuple(names[names.index("elevator_rad"):names.index("r_radps") + 1])
    assert set(STATE_FIELDS) <= set(ds.SCHEMA)


def test_table_of_other_methods_and_a_bad_table(specs):
    root = make_solver(backend="inhouse", method="root")
    table = root.solve_table(specs[:5])
    assert table.method == "inhouse-root" and differences(table.results(), root.solve_many(specs[:5])) == []
    assert len(root.solve_table([])) == 0
    with pytest.raises(ValueError, match="residuals"):
        replace(table, residuals=table.residuals[:, :5])
    with pytest.raises(AttributeError):
        table.not_a_column   # noqa: B018


def test_batched_saturation_reasons_are_the_row_by_row_ones():
    """`saturation_reasons` (the batch's) names the same bound as `saturation_reason` (one
    row's) on random points with bounds planted at random, both sides, both lateral modes,
    rows that touch none among them; a different answer would show as a planted mismatch."""
    from wind_factory.trim import equations as eq
    rng = np.random.default_rng(2)
    n = 600
    lo = np.tile([-1.4, -1.4, -0.4, -0.3, -0.5, 0.0], (n, 1))
    hi = -lo
    hi[:, 5] = 1.0
    z = rng.uniform(lo * 0.9, hi * 0.9)
    mask = rng.random((n, 6)) < 0.15
    side = rng.random((n, 6)) < 0.5
    z[mask & side], z[mask & ~side] = hi[mask & side], lo[mask & ~side]
    names = [eq.UNKNOWNS["crab" if rng.random() < 0.5 else "sideslip"] for _ in range(n)]
    one = [eq.saturation_reason(z[i], lo[i], hi[i], names[i]) for i in range(n)]
    assert eq.saturation_reasons(z, lo, hi, names) == one
    assert {r is None for r in one} == {True, False}
    assert any(r and r.startswith("throttle saturated at 0") for r in one)
    assert any(r and "at limit (+" in r for r in one) and any(r and "at limit (-" in r for r in one)
    shifted = [names[(i + 1) % n] for i in range(n)]
    assert eq.saturation_reasons(z, lo, hi, shifted) != one


def test_factory_rows_fall_back_to_the_objects_when_the_table_fails(specs):
    """`work.result_rows`: a solver whose solve_table raises, or returns a table of other
    specs, still gives the rows of its solve_many (the factory's old path), not the table's."""
    from wind_factory.trim.inhouse import InhouseSolver

    class TableRaises(InhouseSolver):
        def solve_table(self, specs):
            raise RuntimeError("planted")

    class TableOfOtherSpecs(InhouseSolver):
        def solve_table(self, specs):
            return super().solve_table(list(specs)[::-1])

    want = [r.as_row() for r in make_solver(backend="inhouse", method="batched").solve_many(specs[:30])]
    for cls in (TableRaises, TableOfOtherSpecs):
        assert row_differences(result_rows(cls(method="batched"), specs[:30]), want) == []
    assert row_differences(TableOfOtherSpecs(method="batched").solve_table(specs[:30]).as_rows(), want) != []


def test_row_reductions_are_numpys_bit_for_bit():
    """bounded_newton's column-by-column row norms and max-abs give numpy's axis-1
    reductions exactly (the batch's convergence and damping tests compare them), on rows
    spanning 1e-150..1e150 with NaN, inf and signed zeros; a reordered sum would not."""
    from wind_factory.trim import equations as eq
    rng = np.random.default_rng(4)
    a = rng.normal(size=(50000, 6)) * np.exp(rng.normal(size=(50000, 6)) * 60)
    a[:50] = [np.nan, 1.0, -0.0, 0.0, np.inf, -2.0]
    a[50:60] = -0.0
    assert np.array_equal(eq._row_norms(a), np.linalg.norm(a, axis=1), equal_nan=True)
    assert np.array_equal(eq._row_max_abs(a), np.max(np.abs(a), axis=1), equal_nan=True)
    s = a * a
    backwards = np.sqrt(s[:, 5] + s[:, 4] + s[:, 3] + s[:, 2] + s[:, 1] + s[:, 0])
    assert not np.array_equal(backwards, np.linalg.norm(a, axis=1), equal_nan=True)


def test_a_no_trim_rows_nans_are_the_one_quiet_nan(solver, specs):
    """A spec with no trim (row 17) has NaN states, and the velocities and angles its row
    derives from them are NaN too. Their bits must not depend on how arithmetic propagated
    the NaN: CPython's specialised float multiply keeps the other operand's NaN than the
    generic one, so the same row computed before and after a function's warm-up differed in
    v_d's sign bit. Every NaN of the row is ``math.nan``'s bits, also from a state of -NaN
    (which the rotation's products pass on: without the canonical NaN v_n, v_e, v_d are -NaN),
    and before and after warm-up (20 calls)."""
    row = solver.solve_many(specs[17:18])[0].as_row()
    nans = [k for k, v in row.items() if isinstance(v, float) and math.isnan(v)]
    assert {"v_n_mps", "v_e_mps", "v_d_mps", "gamma_air_rad", "u_b_mps"} <= set(nans)
    assert {k: _bits(row[k]) for k in nans} == {k: _bits(math.nan) for k in nans}
    derived = ("v_n_mps", "v_e_mps", "v_d_mps", "gamma_air_rad")
    for _ in range(20):
        neg = result_row(specs[17], "m", False, "no trim", [-math.nan] * len(STATE_FIELDS), [math.nan] * 6,
                         0, 0.0)
        assert {k: _bits(neg[k]) for k in derived} == {k: _bits(math.nan) for k in derived}
    assert _bits(-math.nan) != _bits(math.nan)      # (the check sees a sign bit)
