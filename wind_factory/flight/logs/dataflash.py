"""ArduPilot DataFlash ``.bin`` logs -> the flight-log schema, with pymavlink's ``DFReader``
(the field's standard reader). The conversions are not linear, so they are code, not a
mapping:

- ``time_s``: ``TimeUS`` x 1e-6 (time since boot), on a uniform grid over the ``ATT`` span at
  ``rate_hz`` (default the median ``ATT`` rate);
- attitude: ``ATT`` ``Roll``, ``Pitch``, ``Yaw`` [deg] -> rad (yaw wrapped to [-pi, pi));
- GNSS velocity: ``GPS`` (instance 0) ``Spd`` (horizontal ground speed, m/s) and ``GCrs``
  (course over ground, deg) -> north = Spd cos GCrs, east = Spd sin GCrs; ``VZ`` is ArduPilot's
  NED down velocity (positive down, `AP_GPS` logs ``velocity().z``) -> ``v_d_mps``. Every GPS
  message is a fix: held between fixes, not interpolated; ``altitude_m``: ``GPS`` ``Alt`` (AMSL);
- airspeed: ``ARSP`` (instance 0) ``Airspeed`` is an equivalent airspeed; true airspeed =
  EAS x EAS2TAS, the ratio from the log: ``CTUN`` ``E2T`` (ArduPlane) when logged, else from the
  barometric density (``BARO`` ``Press``, ``Temp``: rho = p / (R T); the board's temperature,
  often warmer than the air), else from the standard atmosphere at the GPS altitude; which
  one was used is in the info (``eas2tas``);
- rates: ``IMU`` (instance 0) ``GyrX/Y/Z`` [rad/s]; throttle: ``CTUN`` ``ThO`` / 100 when logged;
- the autopilot's own wind (NED, the direction the air moves, horizontal only): ``XKF2``
  (EKF3) ``VWN``, ``VWE`` as method ``ardupilot_ekf3_log`` and ``NKF2`` (EKF2) as
  ``ardupilot_ekf2_log``, from the primary core (the most frequent ``PI`` of ``XKF4`` /
  ``NKF4`` when logged, else core 0); ``wind_d_mps_*`` is NaN (neither EKF has a vertical
  wind state).

No controls are read (``RCOU`` holds PWM outputs whose calibration the log does not carry).
"""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from ...errors import InputError
from ...model.atmosphere import MOLAR_MASS_KG_PER_KMOL, R_STAR_J_PER_KMOL_K, density_kgpm3
from .generic import with_derived_present
from .resample import ANGLE, HOLD, LINEAR, median_rate_hz, resample, time_grid

EKF3_METHOD, EKF2_METHOD = "ardupilot_ekf3_log", "ardupilot_ekf2_log"
MESSAGES = ("ATT", "GPS", "ARSP", "CTUN", "BARO", "IMU", "XKF2", "XKF4", "NKF2", "NKF4")
R_AIR = R_STAR_J_PER_KMOL_K / MOLAR_MASS_KG_PER_KMOL     # J/(kg K)


class DataFlashError(InputError):
    """A DataFlash file that cannot be read as a flight (one line)."""


def _messages(path: Path) -> dict[str, list[dict[str, Any]]]:
    try:
        from pymavlink import DFReader
    except ImportError:  # pragma: no cover - pymavlink is a dependency
        raise DataFlashError("reading DataFlash logs needs pymavlink (pip install pymavlink)") from None
    try:
        reader = DFReader.DFReader_binary(str(path), zero_time_base=False)
        out: dict[str, list[dict[str, Any]]] = defaultdict(list)
        while True:
            m = reader.recv_match(type=list(MESSAGES))
            if m is None:
                break
            out[m.get_type()].append(m.to_dict())
    except Exception as exc:  # pymavlink raises bare exceptions on a damaged file
        msg = " ".join(str(exc).split())[:120]
        raise DataFlashError(f"{path}: not a readable DataFlash log ({msg})") from None
    return out


def _instance(rows: list[dict], key: str = "I", value: int = 0) -> list[dict]:
    return [r for r in rows if int(r.get(key, value)) == value]


def _series(rows: list[dict], *fields: str) -> tuple[np.ndarray, ...] | None:
    if not rows or not all(f in rows[0] for f in ("TimeUS",) + fields):
        return None
    t = np.array([r["TimeUS"] for r in rows], float) * 1e-6
    order = np.argsort(t, kind="stable")
    keep = order[np.r_[True, np.diff(t[order]) > 0]]    # one sample per instant
    return (t[keep],) + tuple(np.array([r[f] for r in rows], float)[keep] for f in fields)


def _primary(msgs: dict, status: str) -> int:
    pis = [int(r["PI"]) for r in msgs.get(status, []) if "PI" in r]
    return Counter(pis).most_common(1)[0][0] if pis else 0


def read_dataflash(path: str | Path, *, rate_hz: float | None = None) -> tuple[pl.DataFrame, dict[str, Any]]:
    """The log as a frame of the schema's measured columns it can fill (plus the derived ones
    and the autopilot's wind method columns), and what came from where."""
    path = Path(path)
    if not path.is_file():
        raise DataFlashError(f"{path}: no such DataFlash file")
    msgs = _messages(path)
    att = _series(msgs.get("ATT", []), "Roll", "Pitch", "Yaw")
    if att is None or len(att[0]) < 2:
        raise DataFlashError(f"{path}: no ATT (attitude) messages: not a flight log")
    rate = median_rate_hz(att[0]) if rate_hz is None else float(rate_hz)
    grid = time_grid(att[0][0], att[0][-1], rate)
    cols: dict[str, np.ndarray] = {"flight_id": np.zeros(len(grid), dtype=np.int64), "time_s": grid}
    src: dict[str, str] = {}
    for name, x in zip(("phi_rad", "theta_rad", "psi_rad"), att[1:], strict=True):
        cols[name] = resample(grid, att[0], np.radians(x), ANGLE)
        src[name] = "ATT." + {"phi_rad": "Roll", "theta_rad": "Pitch", "psi_rad": "Yaw"}[name]
    gps = _series(_instance(msgs.get("GPS", [])), "Spd", "GCrs", "VZ", "Alt")
    if gps is not None:
        t, spd, crs, vz, alt = gps
        c = np.radians(crs)
        for name, x in (("v_n_mps", spd * np.cos(c)), ("v_e_mps", spd * np.sin(c)), ("v_d_mps", vz)):
            cols[name] = resample(grid, t, x, HOLD)
        cols["altitude_m"] = resample(grid, t, alt, LINEAR)
        src.update(v_n_mps="GPS.Spd cos GCrs", v_e_mps="GPS.Spd sin GCrs", v_d_mps="GPS.VZ",
                   altitude_m="GPS.Alt")
    eas2tas = None
    arsp = _series(_instance(msgs.get("ARSP", [])), "Airspeed")
    if arsp is not None:
        ctun = _series(msgs.get("CTUN", []), "E2T")
        baro = _series(_instance(msgs.get("BARO", [])), "Press", "Temp")
        if ctun is not None:
            ratio, eas2tas = resample(arsp[0], ctun[0], ctun[1], HOLD), "CTUN.E2T"
        elif baro is not None:
            rho = baro[1] / (R_AIR * (baro[2] + 273.15))
            ratio = resample(arsp[0], baro[0], np.sqrt(float(density_kgpm3(0.0)) / rho), LINEAR)
            eas2tas = "BARO density (Press, Temp)"
        elif gps is not None:
            h = resample(arsp[0], gps[0], gps[4], LINEAR)
            ratio = np.sqrt(float(density_kgpm3(0.0)) / density_kgpm3(np.clip(np.nan_to_num(h), -500, 20000)))
            ratio = np.where(np.isfinite(h), ratio, np.nan)
            eas2tas = "standard atmosphere at GPS.Alt"
        else:
            ratio = np.full(len(arsp[0]), np.nan)
        cols["airspeed_mps"] = resample(grid, arsp[0], arsp[1] * ratio, LINEAR)
        src["airspeed_mps"] = f"ARSP.Airspeed x EAS2TAS ({eas2tas})"
    imu = _series(_instance(msgs.get("IMU", [])), "GyrX", "GyrY", "GyrZ")
    if imu is not None:
        for name, x in zip(("p_radps", "q_radps", "r_radps"), imu[1:], strict=True):
            cols[name] = resample(grid, imu[0], x, LINEAR)
        src.update(p_radps="IMU.GyrX", q_radps="IMU.GyrY", r_radps="IMU.GyrZ")
    tho = _series(msgs.get("CTUN", []), "ThO")
    if tho is not None:
        cols["throttle"] = resample(grid, tho[0], tho[1] / 100.0, LINEAR)
        src["throttle"] = "CTUN.ThO / 100"
    cores = {}
    for method, wind_msg, status in ((EKF3_METHOD, "XKF2", "XKF4"), (EKF2_METHOD, "NKF2", "NKF4")):
        core = _primary(msgs, status)
        w = _series(_instance(msgs.get(wind_msg, []), "C", core), "VWN", "VWE")
        if w is None:
            continue
        cores[method] = core
        cols[f"wind_n_mps_{method}"] = resample(grid, w[0], w[1], LINEAR)
        cols[f"wind_e_mps_{method}"] = resample(grid, w[0], w[2], LINEAR)
        cols[f"wind_d_mps_{method}"] = np.full(len(grid), math.nan)
        src[f"wind_mps_{method}"] = f"{wind_msg}.VWN/VWE core {core}"
    df = with_derived_present(pl.DataFrame(cols))
    info = {"source": str(path), "rate_hz": rate, "columns": src, "eas2tas": eas2tas, "primary_core": cores,
            "messages": {k: len(v) for k, v in sorted(msgs.items())}}
    return df, info
