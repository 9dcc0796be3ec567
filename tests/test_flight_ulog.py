"""The PX4 ULog reader on a real log no one here made: pyulog's test/sample_log_small.ulg
(PX4/pyulog, BSD licence, tests/data/pyulog/LICENSE.md): a standard VTOL on the ground. It
tests parsing, the schema, units, signs and the mapping, not wind accuracy. The independent
references are PX4's own outputs in the same log (vehicle_local_position.heading is PX4's
yaw; vehicle_gps_position's speed), and pyulog's raw arrays for the mapping arithmetic."""

import math
from pathlib import Path

import numpy as np
import pytest
from pyulog import ULog

from wind_factory.flight import log as flog
from wind_factory.flight.ulog import ULogError, load_mapping, read_ulog, write_ulog_log

DATA = Path(__file__).parent / "data" / "pyulog"
ULG = DATA / "sample_log_small.ulg"


@pytest.fixture(scope="module")
def raw():
    u = ULog(str(ULG))
    return u, {(d.name, d.multi_id): d.data for d in u.data_list}


@pytest.fixture(scope="module")
def default_log():
    return read_ulog(ULG, rate_hz=50.0)


def at(raw, topic, field, t_s, instance=0):
    u, d = raw
    x = d[(topic, instance)]
    return np.interp(t_s, (x["timestamp"].astype(np.int64) - u.start_timestamp) * 1e-6,
                     x[field].astype(float))


def test_schema_and_grid(default_log):
    df, info = default_log
    for c in ("flight_id", "time_s", *flog.MEASURED_COLUMNS, *flog.DERIVED_COLUMNS):
        assert c in df.columns
    t = df["time_s"].to_numpy()
    assert np.allclose(np.diff(t), 0.02) and t[0] >= 0
    assert info["columns"]["phi_rad"] == "vehicle_attitude[0].roll"
    assert info["columns"]["elevator_rad"] is None      # no servo calibration in the default mapping


def test_attitude_units_against_px4_heading(raw, default_log):
    """Yaw from the quaternion equals PX4's own heading (vehicle_local_position.heading, rad)
    to 1e-3 rad (the two topics are sampled at different instants); roll and pitch of a
    vehicle on the ground are within a few degrees of level."""
    df, _ = default_log
    t = df["time_s"].to_numpy()
    ok = np.isfinite(df["psi_rad"].to_numpy())
    ref = at(raw, "vehicle_local_position", "heading", t[ok])
    d = (df["psi_rad"].to_numpy()[ok] - ref + math.pi) % (2 * math.pi) - math.pi
    assert np.abs(d).max() < 1e-3
    assert np.nanmax(np.abs(df["phi_rad"].to_numpy())) < math.radians(5)
    assert np.nanmax(np.abs(df["theta_rad"].to_numpy())) < math.radians(10)


def test_velocity_and_signs(raw, default_log):
    df, _ = default_log
    t = df["time_s"].to_numpy()
    assert np.allclose(df["v_n_mps"].to_numpy(), at(raw, "vehicle_local_position", "vx", t), equal_nan=True)
    gs = df["ground_speed_mps"].to_numpy()
    gps = at(raw, "vehicle_gps_position", "vel_m_s", t)
    assert np.nanmax(np.abs(gs - gps)) < 0.5          # GNSS speed vs the EKF's velocity, at rest
    # PX4 pitch-up control is the schema's negative elevator (JSBSim: positive = nose down)
    e = df["elevator_cmd"].to_numpy()
    ok = np.isfinite(e)
    assert np.allclose(e[ok], -at(raw, "actuator_controls_0", "control[1]", t[ok]))
    assert np.allclose(df["aileron_cmd"].to_numpy()[ok], at(raw, "actuator_controls_0", "control[0]", t[ok]))


def test_ekf2_wind_is_a_method_column(raw, default_log):
    df, info = default_log
    assert info["columns"]["wind_n_mps_ekf2_log"] == "wind_estimate[0].windspeed_north"
    assert np.all(np.isnan(df["wind_d_mps_ekf2_log"].to_numpy()))   # EKF2 has no vertical wind
    n = df["wind_n_mps_ekf2_log"].to_numpy()
    t = df["time_s"].to_numpy()
    ok = np.isfinite(n)
    assert np.allclose(n[ok], at(raw, "wind_estimate", "windspeed_north", t[ok]))


def test_vtol_mapping_with_servo_calibration(raw):
    """A mapping file with the PWM transform: deflection = (pwm - trim) / (max - trim) x end
    deflection, from the raw actuator_outputs."""
    df, info = read_ulog(ULG, mapping=DATA / "vtol_mapping.toml", rate_hz=20.0)
    t = df["time_s"].to_numpy()
    pwm = at(raw, "actuator_outputs", "output[2]", t, instance=1)
    e = df["elevator_rad"].to_numpy()
    ok = np.isfinite(e)
    assert ok.sum() > 10
    assert np.allclose(e[ok], (pwm[ok] - 1500) / 500 * math.radians(25))
    assert info["columns"]["throttle"] == "actuator_controls_1[0].control[3]"


def test_written_log_reads_back_without_truth(tmp_path, default_log):
    df, info = default_log
    p = write_ulog_log(df, info, tmp_path / "real.parquet")
    back = flog.read_log(p, require_truth=False)
    assert back.equals(df)
    with pytest.raises(flog.LogError, match="missing column 'true_"):
        flog.read_log(p)
    assert flog.read_log_metadata(p)["ulog"]["sys_name"] == "PX4"


@pytest.mark.parametrize("text, needle", [
    ("[columns.nonsense]\nsource = [{topic = 'a', field = 'b'}]\n", "not a measured log column"),
    ("[columns.phi_rad]\nsource = [{topic = 'vehicle_attitude', transform = 'euler'}]\n",
     "transform must be"),
    ("[columns.phi_rad]\nsource = [{field = 'x'}]\n", "needs a topic"),
    ("[columns.phi_rad]\nsource = [{topic = 't', field = 'x', gain = 2}]\n", "unknown source key"),
    ("name = 'x'\n", "no [columns.NAME] tables"),
])
def test_bad_mapping_is_one_line(tmp_path, text, needle):
    f = tmp_path / "m.toml"
    f.write_text(text)
    with pytest.raises(ULogError) as e:
        load_mapping(f)
    assert needle in str(e.value) and "\n" not in str(e.value)


def test_not_a_ulog(tmp_path):
    f = tmp_path / "x.ulg"
    f.write_bytes(b"not a ulog at all")
    with pytest.raises(ULogError, match="not a readable ULog"):
        read_ulog(f)
