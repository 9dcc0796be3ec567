"""Generic logs (issue 20 item 3): a CSV / Parquet table through an optional linear mapping,
resampled onto one grid; every bad input one line, exit 2, nothing written. The tables are
made here from hand-written kinematics (no simulator needed): a steady wind, a constant
airspeed, a slow turn through north (the heading crosses +-pi)."""

import math

import numpy as np
import polars as pl
import pytest

from evaluation.estimate_wind import main as estimate_main
from wind_factory.flight.logs.generic import GenericLogError, read_generic
from wind_factory.flight.logs.resample import ANGLE, HOLD, resample

WIND = np.array([3.0, -2.0, 0.0])
V = 22.0


def schema_table(rate_hz=10.0, duration_s=80.0):
    """Schema-named columns of a wings-level-ish flight whose heading drifts slowly through
    +-pi; GNSS velocity = air velocity (nose along it, alpha = beta = 0) + the wind, so the
    wind triangle returns WIND exactly on every row."""
    t = np.arange(int(duration_s * rate_hz)) / rate_hz
    psi = (math.pi - 0.5 + 0.0125 * t + math.pi) % (2 * math.pi) - math.pi
    theta = 0.03 + 0.01 * np.sin(0.2 * t)
    phi = 0.02 * np.sin(0.1 * t)
    vn = V * np.cos(theta) * np.cos(psi) + WIND[0]
    ve = V * np.cos(theta) * np.sin(psi) + WIND[1]
    vd = -V * np.sin(theta) + WIND[2]
    return pl.DataFrame({"time_s": t, "airspeed_mps": np.full_like(t, V), "v_n_mps": vn, "v_e_mps": ve,
                         "v_d_mps": vd, "phi_rad": phi, "theta_rad": theta, "psi_rad": psi,
                         "altitude_m": 150.0 + 0 * t})


def quaternion(phi, theta, psi):
    """Hamilton, scalar first, body -> NED, of 3-2-1 Euler angles (the textbook product
    q_z(psi) q_y(theta) q_x(phi), written out)."""
    cr, sr, cp, sp, cy, sy = (np.cos(phi / 2), np.sin(phi / 2), np.cos(theta / 2), np.sin(theta / 2),
                              np.cos(psi / 2), np.sin(psi / 2))
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy)


def mapped_table(df):
    """The same data as another logger writes it: time in ms, speeds in km/h, angles in
    degrees, or the attitude as a quaternion."""
    qw, qx, qy, qz = quaternion(*(df[c].to_numpy() for c in ("phi_rad", "theta_rad", "psi_rad")))
    return pl.DataFrame({"t": df["time_s"] * 1000.0, "ias_kmh": df["airspeed_mps"] * 3.6,
                         "vn": df["v_n_mps"], "ve": df["v_e_mps"], "vz_up": -df["v_d_mps"],
                         "roll_deg": np.degrees(df["phi_rad"]), "pitch_deg": np.degrees(df["theta_rad"]),
                         "yaw_deg": np.degrees(df["psi_rad"]) % 360.0, "alt_ft": df["altitude_m"] / 0.3048,
                         "qw": qw, "qx": qx, "qy": qy, "qz": qz})


D2R = 0.017453292519943295
COMMON = """[columns.time_s]
source = "t"
scale = 0.001
[columns.airspeed_mps]
source = "ias_kmh"
scale = 0.2777777777777778
[columns.v_n_mps]
source = "vn"
[columns.v_e_mps]
source = "ve"
[columns.v_d_mps]
source = "vz_up"
scale = -1.0
[columns.altitude_m]
source = "alt_ft"
scale = 0.3048
"""
ANGLES = (("phi_rad", "roll_deg"), ("theta_rad", "pitch_deg"), ("psi_rad", "yaw_deg"))
DEGREES = COMMON + "".join(f'[columns.{c}]\nsource = "{s}"\nscale = {D2R!r}\n' for c, s in ANGLES)
QUAT = COMMON + '[attitude]\nquaternion = ["qw", "qx", "qy", "qz"]\n'


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    d = tmp_path_factory.mktemp("gen")
    df = schema_table()
    df.write_csv(d / "schema.csv")
    mapped_table(df).write_parquet(d / "other.parquet")
    (d / "deg.toml").write_text(DEGREES)
    (d / "quat.toml").write_text(QUAT)
    return d


@pytest.fixture(scope="module")
def schema_segments(tables, tmp_path_factory):
    """estimate_wind's pieces of the flight in schema names (no mapping): the reference both
    mappings' runs are compared with, run once for both (read-only)."""
    out = tmp_path_factory.mktemp("schema_run")
    assert estimate_main(["--log", str(tables / "schema.csv"), "--segment-s", "20", "--out", str(out)]) == 0
    return pl.read_parquet(out / "segments.parquet")


@pytest.mark.slow
@pytest.mark.parametrize("mapping", ["deg.toml", "quat.toml"])
def test_a_mapping_with_degrees_or_a_quaternion_gives_the_same_results(tables, schema_segments, tmp_path,
                                                                      mapping, capsys):
    """The same flight in schema names (no mapping) and through a mapping (ms, km/h, feet, an
    up-positive climb rate; degrees, or a quaternion): the resampled logs agree to 1e-9 and so
    do every method's per-piece winds. Reference for the values: the kinematics above make the
    wind triangle exact, so its piece winds equal WIND to 1e-9 as well."""
    a, _ = read_generic(tables / "schema.csv")
    b, info = read_generic(tables / "other.parquet", mapping=tables / mapping)
    assert info["rate_hz"] == pytest.approx(10.0)
    for c in a.columns:
        x, y = a[c].to_numpy().astype(float), b[c].to_numpy().astype(float)
        if c == "psi_rad":
            x, y = np.angle(np.exp(1j * x)), np.angle(np.exp(1j * y))
            assert np.abs(np.angle(np.exp(1j * (x - y)))).max() < 1e-9
        else:
            assert np.abs(x - y).max() < 1e-9, c
    out = tmp_path / "r1"
    rc = estimate_main([str(x) for x in ["--log", tables / "other.parquet", "--mapping", tables / mapping,
                                         "--segment-s", "20", "--out", out]])
    assert rc == 0, capsys.readouterr().err
    outs = [schema_segments, pl.read_parquet(out / "segments.parquet")]
    assert outs[0].columns == outs[1].columns and outs[0].height >= 2
    for c in outs[0].columns:
        if outs[0][c].dtype.is_numeric():
            np.testing.assert_allclose(outs[1][c].to_numpy(), outs[0][c].to_numpy(), rtol=0, atol=1e-9,
                                       err_msg=c)  # NaN (a method with no estimate) where NaN
        else:  # the pieces' kind
            assert outs[0][c].to_list() == outs[1][c].to_list(), c
    for c, w in zip("ned", WIND, strict=True):
        assert np.abs(outs[1][f"wind_{c}_mps_wind_triangle"].to_numpy() - w).max() < 1e-9


def test_resampling_unwraps_angles_and_holds_marked_gnss_fixes(tmp_path):
    """Angles: halfway between 3.1 and -3.1 rad is +-pi, not 0 (a plain interpolation gives
    0). GNSS: with the fixes marked (every 5th row of a 50-Hz log), the grid carries the last
    fix's value exactly (held), where interpolating would give values between fixes."""
    t01, across = np.array([0.0, 1.0]), np.array([3.1, -3.1])
    assert abs(abs(resample(np.array([0.5]), t01, across, ANGLE)[0]) - math.pi) < 1e-12
    assert resample(np.array([0.5]), t01, across, "linear")[0] == pytest.approx(0)
    held = resample(np.array([0.0, 0.5, 0.99, 1.0]), t01, np.array([1.0, 2.0]), HOLD)
    assert held.tolist() == [1.0, 1.0, 1.0, 2.0]
    df = schema_table(rate_hz=50.0, duration_s=4.0)
    fix = (np.arange(df.height) % 5) == 0
    df.with_columns(pl.Series("gnss_new_fix", fix.astype(int))).write_csv(tmp_path / "f.csv")
    out, info = read_generic(tmp_path / "f.csv")
    assert info["gnss_held"]
    vn = df["v_n_mps"].to_numpy()
    held = vn[np.maximum.accumulate(np.where(fix, np.arange(df.height), 0))]
    assert np.array_equal(out["v_n_mps"].to_numpy(), held)
    assert not np.array_equal(held, vn)
    out10, info10 = read_generic(tmp_path / "f.csv", rate_hz=10.0)
    assert info10["rate_hz"] == 10.0 and np.allclose(np.diff(out10["time_s"].to_numpy()), 0.1)


def _bad(tables, tmp_path, name, table, mapping):
    p = tmp_path / name
    if p.suffix == ".csv":
        table.write_csv(p)
    else:
        table.write_parquet(p)
    args = ["--log", str(p), "--out", str(tmp_path / "o")]
    if mapping is not None:
        (tmp_path / "m.toml").write_text(mapping)
        args += ["--mapping", str(tmp_path / "m.toml")]
    return estimate_main(args)


@pytest.mark.parametrize("case, needle", [
    ("missing", "names 'yaw_deg', which the file lacks"),
    ("unknown_top", "unknown key(s) colums"),
    ("unknown_column_key", "unknown key(s) factor"),
    ("not_a_column", "[columns.wind_speed]: not a log column"),
    ("backwards", "time is not strictly increasing (flight 0, row 300"),
    ("short", "shorter than one piece (30 s)"),
    ("all_nan", "column airspeed_mps (from airspeed_mps) is all NaN"),
    ("non_unit", "is not unit: |q| = 1.1 at row 7"),
])
def test_every_bad_input_is_one_line_exit_2_nothing_written(tables, tmp_path, capsys, case, needle):
    """Each bad input of the issue, checked to be refused with the line that names it. The
    unmodified table with the same mapping runs (test above): each case differs by its fault."""
    df = schema_table()
    other = mapped_table(df)
    if case == "missing":
        rc = _bad(tables, tmp_path, "x.parquet", other.drop("yaw_deg"), DEGREES)
    elif case == "unknown_top":
        bad = DEGREES.replace("[columns.time_s]", "[colums.x]\n[columns.time_s]")
        rc = _bad(tables, tmp_path, "x.parquet", other, bad)
    elif case == "unknown_column_key":
        bad = DEGREES.replace('source = "ias_kmh"', 'source = "ias_kmh"\nfactor = 2')
        rc = _bad(tables, tmp_path, "x.parquet", other, bad)
    elif case == "not_a_column":
        rc = _bad(tables, tmp_path, "x.parquet", other, DEGREES + '[columns.wind_speed]\nsource = "vn"\n')
    elif case == "backwards":
        t = df["time_s"].to_numpy().copy()
        t[300] = t[298]
        rc = _bad(tables, tmp_path, "x.csv", df.with_columns(pl.Series("time_s", t)), None)
    elif case == "short":
        rc = _bad(tables, tmp_path, "x.csv", df.head(250), None)
    elif case == "all_nan":
        empty = df.with_columns(pl.lit(None, dtype=pl.Float64).alias("airspeed_mps"))
        rc = _bad(tables, tmp_path, "x.csv", empty, None)
    else:
        q = other["qx"].to_numpy().copy()
        w = other["qw"].to_numpy()
        rest = w[7] ** 2 + other["qy"][7] ** 2 + other["qz"][7] ** 2
        q[7] = math.copysign(math.sqrt(1.21 - rest), q[7])    # |q| = 1.1 at row 7
        rc = _bad(tables, tmp_path, "x.parquet", other.with_columns(pl.Series("qx", q)), QUAT)
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and needle in err, err
    assert not (tmp_path / "o").exists()


def test_the_reader_raises_an_input_error_for_a_wrong_suffix(tmp_path):
    (tmp_path / "x.txt").write_text("a,b\n")
    with pytest.raises(GenericLogError, match="is a .csv or .parquet file"):
        read_generic(tmp_path / "x.txt")
