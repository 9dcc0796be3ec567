"""A wind EKF of the kind PX4's EKF2 and ArduPilot's EKF3 run on fixed-wing aircraft:
north/east wind states (random walks), true-airspeed fusion and synthetic-sideslip fusion,
with their parameters at the autopilots' defaults; and a 3-D variant with a vertical
wind state.

What is the same as the autopilots' filters:

- the wind states are random walks, process noise spectral density ``wind_nsd``
  (PX4 ``EKF2_WIND_NSD`` 0.05 m/s^2/sqrt(Hz); EKF3 adds ``(dt EK3_WIND_P_NSE)^2`` per
  filter step of ~12 ms with ``EK3_WIND_P_NSE`` 0.1 (Plane), i.e. 0.1 sqrt(0.012) = 0.011
  m/s^2/sqrt(Hz), ``AP_NavEKF3_core.cpp``; its height-rate scaling is left out);
- airspeed is predicted as |v - [w_n, w_e, 0]| (EKF3: ``VtasPred = norm(ve - vwe, vn - vwn,
  vd)``, ``AP_NavEKF3_AirDataFusion.cpp``; EKF2: ``airspeed_fusion.cpp``) and fused with
  variance ``airspeed_noise^2`` (``EKF2_EAS_NOISE`` 1.4 m/s; ``EK3_EAS_M_NSE`` 1.4 m/s),
  behind an innovation gate (``EKF2_TAS_GATE`` 5 sigma; ``EK3_EAS_I_GATE`` 400 = 4 sigma);
- sideslip is predicted as v_b,y / v_b,x of the air-relative velocity in body axes and fused
  as a measurement of 0 with variance ``beta_noise^2`` (``EKF2_BETA_NOISE`` 0.3, gate
  ``EKF2_BETA_GATE`` 5; EKF3 ``R_BETA`` = 0.03, "a sideslip angle RMS of ~10 deg", no gate);
- the wind is initialised from the airspeed assuming zero sideslip, with the heading
  uncertain by 15 deg (PX4 ``resetWindUsingAirspeed``);
- synthetic sideslip is fused every 150 ms (PX4 ``beta_avg_ft_us`` 150000) or 100 ms
  (EKF3 ``betaAvg_ms`` 100); airspeed at 10 Hz (``tas_interval_s``: a typical
  differential-pressure sensor rate; both filters fuse airspeed as it arrives).

What is different, and why: the full filters estimate velocity from an IMU with GNSS
aiding (24 states); this one takes the logged GNSS velocity and attitude as known and adds
the GNSS velocity noise (``EKF2_GPS_V_NOISE`` 0.3 m/s; ``EK3_VELNE_M_NSE`` 0.5 m/s) to each
fusion's measurement variance, propagated through the measurement's Jacobian. Its wind
dynamics and measurement models are the autopilots'. PX4's defaults switch both fusions
off on a fresh vehicle (``EKF2_ARSP_THR`` 0, ``EKF2_FUSE_BETA`` 0); a fixed-wing user turns
them on, as here.

The 3-D variant (``vertical=True``) adds a vertical wind random-walk state and predicts
airspeed as the full |v - w|. Neither autopilot does this: the vertical wind is hardly
observable from airspeed and sideslip (ArduPilot issue #2718, PX4 PR #25966), and the
variant shows it: its vertical estimate moves only as far as the climb-rate changes make
it observable, from a zero prior (sigma ``vertical_prior_mps``).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

import numpy as np

from ..model.frames import C_bn


@dataclass(frozen=True)
class EKFParams:
    name: str
    wind_nsd: float               # m/s^2/sqrt(Hz)
    airspeed_noise_mps: float
    gnss_velocity_noise_mps: float
    beta_noise: float             # rad (the sideslip ratio v_y / v_x)
    tas_gate_sigma: float
    beta_gate_sigma: float
    init_heading_sigma_rad: float = math.radians(15.0)
    fuse_beta: bool = True
    vertical: bool = False
    vertical_prior_mps: float = 1.0
    vertical_nsd: float | None = None      # vertical wind process noise (None: wind_nsd)
    min_airspeed_mps: float = 5.0
    tas_interval_s: float = 0.1
    beta_interval_s: float = 0.15

    def to_dict(self) -> dict:
        return asdict(self)


PX4_EKF2 = EKFParams("px4_ekf2", wind_nsd=0.05, airspeed_noise_mps=1.4, gnss_velocity_noise_mps=0.3,
                     beta_noise=0.3, tas_gate_sigma=5.0, beta_gate_sigma=5.0)
ARDUPILOT_EKF3 = EKFParams("ardupilot_ekf3", wind_nsd=0.1 * math.sqrt(0.012), airspeed_noise_mps=1.4,
                           gnss_velocity_noise_mps=0.5, beta_noise=math.sqrt(0.03), tas_gate_sigma=4.0,
                           beta_gate_sigma=math.inf, beta_interval_s=0.1)
PRESETS = {"px4_ekf2": PX4_EKF2, "ardupilot_ekf3": ARDUPILOT_EKF3,
           # no autopilot has a vertical wind state, so no default exists for its process noise:
           # 0.002 m/s^2/sqrt(Hz), the best of 0.05 / 0.01 / 0.002 / 0.0005 on the calibration flights
           # (seed 100, typical noise; vertical RMSE per 30-s piece 1.29 / 0.96 / 0.94 / 0.94 m/s in
           # light turbulence, 3.5 / 2.5 / 2.5 / 2.5 in moderate): it hardly matters - the vertical
           # state is unobservable enough that the variant is worse than assuming zero
           "px4_ekf2_3d": replace(PX4_EKF2, name="px4_ekf2_3d", vertical=True, vertical_nsd=0.002)}


def run_wind_ekf(time_s, v_ned, airspeed, phi, theta, psi, params: EKFParams = PX4_EKF2) -> np.ndarray:
    """Wind estimates [m/s], shape (..., T, 3) (down is 0 unless ``params.vertical``), for
    logs given as arrays (..., T): a batch of flights of equal length runs at once
    (NaN samples are skipped: pad shorter flights with NaN). ``v_ned`` is (..., T, 3)."""
    t = np.atleast_2d(np.asarray(time_s, float))
    V = np.atleast_2d(np.asarray(airspeed, float))
    vel = np.asarray(v_ned, float).reshape(t.shape + (3,))
    yaw = np.atleast_2d(np.asarray(psi, float))
    C = C_bn(np.atleast_2d(phi), np.atleast_2d(theta), yaw)   # (B, T, 3, 3)
    B, T = t.shape
    n = 3 if params.vertical else 2
    x = np.zeros((B, n))
    P = np.zeros((B, n, n))
    started = np.zeros(B, bool)
    out = np.full((B, T, 3), np.nan)
    q = np.full(n, params.wind_nsd ** 2)
    if n == 3 and params.vertical_nsd is not None:
        q[2] = params.vertical_nsd ** 2
    r_tas = params.airspeed_noise_mps ** 2 + params.gnss_velocity_noise_mps ** 2
    sv2 = params.gnss_velocity_noise_mps ** 2
    # the samples where each fusion falls due (on the first flight's clock)
    t0 = t[0] - t[0, 0]
    tas_due = np.r_[True, np.diff(np.floor(t0 / params.tas_interval_s + 1e-9)) > 0]
    beta_due = np.r_[True, np.diff(np.floor(t0 / params.beta_interval_s + 1e-9)) > 0]
    t_last = np.full(B, np.nan)
    last = np.full((B, 3), np.nan)
    for k in range(T):
        if not (tas_due[k] or beta_due[k]):
            out[:, k] = last
            continue
        ok = (np.isfinite(V[:, k]) & np.all(np.isfinite(vel[:, k]), -1)
              & np.all(np.isfinite(C[:, k]), (-1, -2)))
        ok &= V[:, k] > params.min_airspeed_mps
        # initialise from the airspeed assuming zero sideslip (nose along the air velocity)
        new = ok & ~started
        if new.any():
            c, s = np.cos(yaw[new, k]), np.sin(yaw[new, k])
            Vk = V[new, k]
            x[new, 0] = vel[new, k, 0] - Vk * c
            x[new, 1] = vel[new, k, 1] - Vk * s
            J = np.stack([np.stack([-c, Vk * s], -1), np.stack([-s, -Vk * c], -1)], -2)   # d(w)/d(V, psi)
            S0 = np.diag([params.airspeed_noise_mps ** 2, params.init_heading_sigma_rad ** 2])
            P[new, :2, :2] = J @ S0 @ np.swapaxes(J, -1, -2)
            if n == 3:
                x[new, 2] = 0.0
                P[new, 2, 2] = params.vertical_prior_mps ** 2
            started |= new
        run = ok & started & ~new
        if run.any():
            dt = np.where(run, t[:, k] - t_last, 0.0)
            P[run] += dt[run][:, None, None] * np.diag(q)[None]
            if tas_due[k]:
                _fuse_tas(x, P, run, vel[:, k], V[:, k], r_tas, params.tas_gate_sigma, n)
            if params.fuse_beta and beta_due[k]:
                _fuse_beta(x, P, run, vel[:, k], C[:, k], params.beta_noise ** 2, sv2, params.beta_gate_sigma,
                           n)
        t_last = np.where(ok & started, t[:, k], t_last)
        last[started, :n] = x[started]
        last[started, n:] = 0.0
        out[:, k] = last
    return out


def _update(x, P, sel, y, H, R, gate, n) -> None:
    """Scalar measurement update of the rows ``sel``: innovation y, Jacobian H (B, n)."""
    PHt = np.einsum("bij,bj->bi", P, H)
    S = np.einsum("bi,bi->b", H, PHt) + R
    use = sel & (y * y <= gate * gate * S)
    if not use.any():
        return
    K = PHt[use] / S[use, None]
    x[use] += K * y[use, None]
    I_KH = np.eye(n)[None] - K[:, :, None] * H[use][:, None, :]
    P[use] = I_KH @ P[use]
    P[use] = 0.5 * (P[use] + np.swapaxes(P[use], -1, -2))


def _rel(x, vel, n):
    w = np.zeros_like(vel)
    w[:, :n] = x
    return vel - w


def _fuse_tas(x, P, sel, vel, V, r, gate, n) -> None:
    rel = _rel(x, vel, n)
    pred = np.linalg.norm(rel, axis=-1)
    pred = np.where(pred > 1e-6, pred, 1e-6)
    H = -(rel[:, :n] / pred[:, None])
    _update(x, P, sel, V - pred, H, np.full(len(V), r), gate, n)


def _fuse_beta(x, P, sel, vel, C, r_beta, sv2, gate, n) -> None:
    rel = _rel(x, vel, n)
    vb = np.einsum("bij,bj->bi", C, rel)
    vx = np.where(np.abs(vb[:, 0]) > 1e-3, vb[:, 0], 1e-3)
    beta = vb[:, 1] / vx
    # d beta / d v_rel
    dbeta_dv = (C[:, 1, :] * vx[:, None] - C[:, 0, :] * vb[:, 1, None]) / (vx * vx)[:, None]
    H = -dbeta_dv[:, :n]
    R = r_beta + sv2 * np.einsum("bi,bi->b", dbeta_dv, dbeta_dv)
    _update(x, P, sel & (vb[:, 0] > 5.0), -beta, H, R, gate, n)
