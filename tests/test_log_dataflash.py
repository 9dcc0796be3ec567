"""The ArduPilot DataFlash reader (issue 20 item 4) on a file written with pymavlink's own
DataFlash serialisation from known kinematics (`dataflash_fixture`; no real public .bin small
enough with a known licence was found: see that module). References are the values the file
was written from; tolerances are the formats' quantisation (centidegrees for ATT, 0.01 m/s for
the EKF winds, float32 for speeds)."""

import json
import math

import dataflash_fixture as fx
import numpy as np
import polars as pl
import pytest

from evaluation.estimate_wind import main as estimate_main
from wind_factory.flight.logs.dataflash import EKF2_METHOD, EKF3_METHOD, read_dataflash


@pytest.fixture(scope="module")
def binlog(tmp_path_factory):
    return fx.write(tmp_path_factory.mktemp("df") / "synthetic.bin")


def test_units_signs_and_the_autopilots_wind(binlog):
    """ATT degrees -> rad (yaw 0-360 -> [-pi, pi)); GPS Spd/GCrs/VZ -> NED (VZ positive down:
    the leg climbs, so v_d < 0); ARSP EAS x CTUN.E2T = the true airspeed (without the ratio it
    would be 4 % low); XKF2 of the primary core (XKF4.PI = 1; core 0 logs 9, 9 m/s) and NKF2 as
    the two method columns, down NaN; GPS fixes (5 Hz) held on the 25-Hz grid."""
    df, info = read_dataflash(binlog)
    assert info["eas2tas"] == "CTUN.E2T" and info["primary_core"] == {EKF3_METHOD: 1, EKF2_METHOD: 0}
    assert info["rate_hz"] == pytest.approx(25.0)
    t = np.round((df["time_s"].to_numpy() - 1.0) * 50) / 50     # the 50-Hz instants the file was written at
    ref = [fx.state(x) for x in t]
    for i, name in enumerate(("phi_rad", "theta_rad")):
        assert np.abs(df[name].to_numpy() - [r[i] for r in ref]).max() < 1e-4
    dpsi = np.angle(np.exp(1j * (df["psi_rad"].to_numpy() - [r[2] for r in ref])))
    assert np.abs(dpsi).max() < 1e-4 and df["psi_rad"].min() >= -math.pi and df["psi_rad"].max() < math.pi
    tas = df["airspeed_mps"].to_numpy()
    inside = t <= 109.8 + 1e-9           # the last ARSP message (5 Hz); NaN after it, not extrapolated
    assert np.abs(tas[inside] - fx.TAS).max() < 1e-5 and np.isnan(tas[~inside]).all()
    fix = np.arange(df.height) % 5 == 0
    v = np.array([r[3] for r in ref])
    for i, name in enumerate(("v_n_mps", "v_e_mps", "v_d_mps")):
        x = df[name].to_numpy()
        assert np.abs(x[fix] - v[fix, i]).max() < 1e-4, name
        held = np.repeat(x[fix], 5)[:df.height]
        assert np.array_equal(x, held), name
    assert df["v_d_mps"][0] == pytest.approx(-fx.TAS * math.sin(fx.THETA), abs=1e-5)
    for method, w in ((EKF3_METHOD, fx.WIND), (EKF2_METHOD, fx.WIND_EKF2)):
        for c, wc in zip("ne", w[:2], strict=True):     # 5-Hz messages as ARSP: the same span
            x = df[f"wind_{c}_mps_{method}"].to_numpy()
            assert np.abs(x[inside] - wc).max() <= 0.005 + 1e-9 and np.isnan(x[~inside]).all()
        assert np.isnan(df[f"wind_d_mps_{method}"].to_numpy()).all()
    assert df["r_radps"].to_numpy()[-1] == pytest.approx(fx.OMEGA, rel=1e-6)


@pytest.mark.slow
def test_estimate_wind_reads_a_bin_end_to_end(binlog, tmp_path, capsys):
    """estimate_wind --log F.bin: the straight leg gives pieces; the wind triangle on exact
    kinematics (alpha = beta = 0) returns the set wind to the formats' quantisation, and the
    autopilot's own winds are methods beside it."""
    out = tmp_path / "rep"
    assert estimate_main(["--log", str(binlog), "--out", str(out)]) == 0, capsys.readouterr().err
    rep = json.loads((out / "report.json").read_text())
    assert {"wind_triangle", "ekf_px4", EKF3_METHOD, EKF2_METHOD} <= set(rep["methods"])
    assert rep["info"]["reader"] == "real/dataflash"
    seg = pl.read_parquet(out / "segments.parquet")
    assert seg.height >= 1
    for c, w in zip("ne", fx.WIND, strict=False):
        assert np.abs(seg[f"wind_{c}_mps_wind_triangle"].to_numpy() - w).max() < 0.01
        assert np.abs(seg[f"wind_{c}_mps_{EKF3_METHOD}"].to_numpy() - w).max() <= 0.005 + 1e-9


def test_a_file_that_is_not_dataflash_is_one_line_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.bin"
    bad.write_bytes(b"\x00\x01 this is no log" * 100)
    assert estimate_main(["--log", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and ("not a readable DataFlash log" in err or "no ATT" in err)
    assert not (tmp_path / "o").exists()
