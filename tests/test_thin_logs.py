"""benchmarks/thin_logs.py (issue 20's loiter goal on 10-Hz logs without controls): a simulated
log thinned to every 5th sample, its control columns dropped, its metadata kept with a note,
and estimate_wind taking it as the noise-free simulated log it is (noise may be added, the trim
CNN is listed as unavailable). One short noise-free simulated flight is the source."""

import importlib.util
import json
from pathlib import Path

import numpy as np
import polars as pl
import pytest

from evaluation.estimate_wind import main as estimate_main
from wind_factory.flight import log as flog
from wind_factory.flight.fleet import Randomize, flight_config, fly_many
from wind_factory.flight.mission import build_mission
from wind_factory.flight.noise import apply_noise
from wind_factory.flight.simulate import FlightConfig

MISSION = build_mission([{"track_deg": 0, "airspeed_mps": 25, "altitude_m": 150, "duration_s": 25},
                         {"track_deg": 110, "airspeed_mps": 25, "duration_s": 25}])
WIND = (4.0, -3.0, 0.0)
_SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "thin_logs.py"


def _thin_module():
    spec = importlib.util.spec_from_file_location("thin_logs", _SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    """(the 50-Hz noise-free log, the folder of its thinned copy)."""
    d = tmp_path_factory.mktemp("thin")
    base = FlightConfig(mission=MISSION, seed=4, wind_ned_mps=WIND)
    (src,) = fly_many([flight_config(base, 0, Randomize())], d / "src", workers=1)
    assert _thin_module().main(["--log", str(d / "src"), "--out", str(d / "thin")]) == 0
    return src, d / "thin"


def test_thinned_log_is_every_fifth_row_without_controls_metadata_kept(logs):
    """Reference: the source log itself. The thinned rows are its rows 4, 9, 14, ... exactly
    (every column it keeps, truth and mission included), the median step is 5 x the source's
    (10 Hz from 50 Hz), no control column is left, and the metadata is the source's but for
    ``rate_hz`` (now 10) and the ``thinned`` note naming what was dropped."""
    src, thin_dir = logs
    (thin,) = flog.log_files(thin_dir)
    a, b = flog.read_log(src), flog.read_log(thin, require_truth=False)
    assert not set(flog.CONTROL_COLUMNS) & set(b.columns)
    assert set(a.columns) - set(b.columns) == set(flog.CONTROL_COLUMNS)
    assert b.height == a.height // 5
    assert b.equals(a[4::5].select(b.columns))
    assert np.median(np.diff(b["time_s"].to_numpy())) == pytest.approx(5 * np.median(np.diff(a["time_s"])))
    ma, mb = flog.read_log_metadata(src), flog.read_log_metadata(thin)
    assert ma["rate_hz"] == 50.0 and mb["rate_hz"] == 10.0
    assert mb["thinned"] == {"source": src.name, "source_rate_hz": 50.0, "every": 5,
                             "dropped_columns": list(flog.CONTROL_COLUMNS)}
    assert {k: v for k, v in mb.items() if k not in ("rate_hz", "thinned")} == \
        {k: v for k, v in ma.items() if k != "rate_hz"}
    # the check that fails: a thinned log is not a full log (the controls are missing) ...
    with pytest.raises(flog.LogError, match="missing column 'elevator_cmd'"):
        flog.read_log(thin)
    # ... and a frame that keeps a control column is not a log without controls
    with pytest.raises(flog.LogError, match="holds control column"):
        flog.log_bytes(b.with_columns(pl.lit(0.0).alias("throttle")), mb, without_controls=True)


def test_a_noisy_log_is_not_thinned(logs, tmp_path, capsys):
    """Noise drawn at 50 Hz is not what a 10-Hz sensor gives: a log with noise is one line,
    exit 2, nothing written."""
    src, _ = logs
    noisy = tmp_path / "in" / "noisy.parquet"
    meta = flog.read_log_metadata(src)
    flog.write_log(apply_noise(flog.read_log(src), "typical", seed=3), noisy, {**meta, "noise": "typical"})
    assert _thin_module().main(["--log", str(noisy.parent), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "only a noise-free log is thinned" in err
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_estimate_wind_takes_the_thinned_log(logs, tmp_path, capsys):
    """estimate_wind reads the thinned log as the noise-free simulated log it is: ``--noise
    field`` is accepted (a real log would be refused) and recorded; an exported trim CNN (the
    paper's network, untrained: only its input_columns matter) is listed under `unavailable`
    with the deflections and the throttle, which were dropped; the triangle runs. Reference for
    the triangle without noise: the steady wind flown (calm air, noise-free: error below
    0.1 m/s north/east, as in test_log_sources)."""
    from cnn.export import export_onnx
    from cnn.model import build_model
    _, thin = logs
    model = export_onnx(build_model("cnn", outputs="joint").eval(), tmp_path / "trim.onnx")
    out = tmp_path / "rep"
    rc = estimate_main(["--log", str(thin), "--model", str(model), "--noise", "field", "--noise-seed", "2",
                        "--segment-s", "10", "--out", str(out)])
    assert rc == 0, capsys.readouterr().err
    rep = json.loads((out / "report.json").read_text())
    assert rep["unavailable"] == [{"method": "trim_cnn",
                                   "missing": ["elevator_rad", "aileron_rad", "rudder_rad", "throttle"]}]
    assert "wind_triangle" in rep["methods"] and rep["info"]["noise"] == "field"
    out2 = tmp_path / "clean"
    assert estimate_main(["--log", str(thin), "--segment-s", "10", "--out", str(out2)]) == 0
    seg = pl.read_parquet(out2 / "segments.parquet")
    assert seg.height >= 2
    for c, w in zip("ne", WIND[:2], strict=True):
        assert np.abs(seg[f"wind_{c}_mps_wind_triangle"].to_numpy() - w).max() < 0.1
