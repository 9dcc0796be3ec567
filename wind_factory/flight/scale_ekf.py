"""The wind estimator of PX4's airspeed selector: wind north/east and a true-airspeed scale.

PX4's ``airspeed_selector`` runs its own small EKF (``src/lib/wind_estimator``,
``WindEstimator.cpp``; symbolic model in ``python/derivation.py``) to validate the pitot
and estimate its scale. This is that filter, in Python, with its defaults:

- states x = (w_n, w_e, k): horizontal wind [m/s] and the airspeed scale k = pitot reading /
  true airspeed (the project's definition: 1.25 = reads 25 % high); random walks;
- airspeed predicted as k |v - (w_n, w_e, 0)| (zero vertical wind; the GNSS v_d enters
  the norm), fused as it arrives but at most every 0.1 s, with variance
  ``ASPD_TAS_NOISE``^2 (1.4 m/s); no innovation gate on the fusion itself (the selector's
  ``ASPD_TAS_GATE`` tests the innovation for the pitot's validity, not for fusion; the
  replay script ``wind_estimator_replay.py`` has no gate either);
- synthetic sideslip v_b,y / v_b,x of the air-relative velocity fused as a measurement of 0
  at most every 0.1 s with variance ``ASPD_BETA_NOISE``^2 (0.3 rad in the versions with
  ``ASPD_W_P_NOISE``; 0.15 in later ones); ``ASPD_BETA_GATE`` (1 sigma) does not stop the
  update: a beta innovation outside it for 5 s re-initialises the filter (PX4 then
  initialises from the ground speed; here from the next pitot sample);
- covariance prediction at 1 Hz: P_ww += (dt ``ASPD_W_P_NOISE``)^2 with 0.1 m/s^2 and
  P_kk += (dt ``ASPD_SC_P_NOISE``)^2 with 1e-4 /s (later versions call them
  ``ASPD_WIND_NSD`` 0.1 m/s^2/sqrt(Hz) and ``ASPD_SCALE_NSD`` 1e-4, adding nsd^2 dt: the same
  at PX4's 1-s step);
- initialised from the airspeed assuming zero sideslip and level flight with the heading
  taken as the ground track atan2(v_e, v_n), k = 1, the covariance the ground-velocity
  variance (at least 0.01 m^2/s^2) mapped through that initialisation, P_kk = 1e-4;
- sanity checks after each fusion: wind variances capped at 25, the scale's at 0.1; the
  scale constrained to [0.7, 1.2] (so at its defaults the filter cannot represent a pitot
  reading more than 20 % high).

What is different: the selector takes the EKF2 velocity and its variance; this one the
logged GNSS velocity with the variance ``gnss_velocity_noise_mps``^2 (0.3 m/s,
``EKF2_GPS_V_NOISE``; an assumption for what the selector receives). Fusing sideslip at all
is the selector's choice at run time (it does when it has an attitude); ``fuse_beta``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ..model.frames import C_bn


@dataclass(frozen=True)
class ScaleEKFParams:
    name: str = "px4_airspeed_selector"
    wind_p_noise: float = 0.1          # ASPD_W_P_NOISE [m/s^2]
    scale_p_noise: float = 1e-4        # ASPD_SC_P_NOISE [1/s]
    tas_noise_mps: float = 1.4         # ASPD_TAS_NOISE
    beta_noise_rad: float = 0.3        # ASPD_BETA_NOISE
    beta_gate_sigma: float = 1.0       # ASPD_BETA_GATE (re-initialise after 5 s outside)
    beta_reset_s: float = 5.0
    gnss_velocity_noise_mps: float = 0.3
    init_scale_var: float = 1e-4
    scale_limits: tuple[float, float] = (0.7, 1.2)
    wind_var_cap: float = 25.0
    scale_var_cap: float = 0.1
    fuse_beta: bool = True
    fusion_interval_s: float = 0.1
    predict_interval_s: float = 1.0
    min_ground_speed_mps: float = 3.0

    def to_dict(self) -> dict:
        return asdict(self)


PX4_AIRSPEED_SELECTOR = ScaleEKFParams()


@dataclass(frozen=True)
class ScaleEKFResult:
    """Per sample: wind (T, 3) NED (down 0), scale (T,), their 1-sigma (T, 3) (w_n, w_e, k);
    NaN before the filter starts."""
    wind_ned_mps: np.ndarray
    airspeed_scale: np.ndarray
    sigma: np.ndarray


def _init(vn, ve, V, var_v):
    if math.hypot(vn, ve) < 1e-6:
        return None
    h = math.atan2(ve, vn)
    x = np.array([vn - V * math.cos(h), ve - V * math.sin(h), 1.0])
    L2 = vn * vn + ve * ve
    L3 = V / (L2 * math.sqrt(L2))
    L4 = L3 * ve * vn + 1.0
    L6 = -V / math.sqrt(L2)
    L = np.array([[L4, ve * ve * L3 + L6, 0.0], [vn * vn * L3 + L6, L4, 0.0], [0.0, 0.0, 1.0]])
    return x, L @ np.diag([var_v, var_v, 0.0]) @ L.T


def _update(x, P, H, innov, R):
    PHt = P @ H
    S = float(H @ PHt) + R
    if S <= 0.0:
        return x, P, S
    K = PHt / S
    x = x + K * innov
    P = P - np.outer(K, H @ P)
    return x, P, S


def _sanity(x, P, p: ScaleEKFParams):
    if np.any(np.diag(P) < 0) or not np.all(np.isfinite(x)):
        return None
    P = P.copy()
    P[0, 0] = min(P[0, 0], p.wind_var_cap)
    P[1, 1] = min(P[1, 1], p.wind_var_cap)
    P[2, 2] = min(P[2, 2], p.scale_var_cap)
    x = x.copy()
    x[2] = min(max(x[2], p.scale_limits[0]), p.scale_limits[1])
    return x, 0.5 * (P + P.T)


def run_scale_ekf(time_s, v_ned, airspeed, phi, theta, psi,
                  params: ScaleEKFParams = PX4_AIRSPEED_SELECTOR) -> ScaleEKFResult:
    """The filter over one flight's samples (1-D arrays of T; ``v_ned`` (T, 3); NaN samples
    are skipped). ``airspeed``: the pitot's reading (not corrected for any scale)."""
    p = params
    t = np.asarray(time_s, float).ravel()
    vel = np.asarray(v_ned, float).reshape(-1, 3)
    V = np.asarray(airspeed, float).ravel()
    C = C_bn(np.asarray(phi, float).ravel(), np.asarray(theta, float).ravel(), np.asarray(psi, float).ravel())
    T = t.size
    wind = np.full((T, 3), np.nan)
    scale = np.full(T, np.nan)
    sig = np.full((T, 3), np.nan)
    var_v = max(0.01, p.gnss_velocity_noise_mps ** 2)
    r_tas, r_beta = p.tas_noise_mps ** 2, p.beta_noise_rad ** 2
    q = np.array([p.wind_p_noise ** 2, p.wind_p_noise ** 2, p.scale_p_noise ** 2])
    x = P = None
    t_pred = t_tas = t_beta = -math.inf
    t_rejected = None
    for k in range(T):
        vk, Vk = vel[k], V[k]
        ok = np.all(np.isfinite(vk)) and math.isfinite(Vk) and np.all(np.isfinite(C[k]))
        if ok and math.hypot(vk[0], vk[1]) >= p.min_ground_speed_mps:
            if x is None:
                got = _init(vk[0], vk[1], Vk, var_v)
                if got is not None:
                    x, P = got
                    P[2, 2] = p.init_scale_var
                    t_pred, t_tas, t_beta, t_rejected = t[k], t[k], t[k], None
            else:
                if t[k] - t_pred >= p.predict_interval_s - 1e-9:
                    dt = t[k] - t_pred
                    P = P + np.diag(dt * dt * q)
                    t_pred = t[k]
                if t[k] - t_tas >= p.fusion_interval_s - 1e-9:
                    t_tas = t[k]
                    rel = np.array([vk[0] - x[0], vk[1] - x[1], vk[2]])
                    n = max(float(np.linalg.norm(rel)), 1e-6)
                    H = np.array([-x[2] * rel[0] / n, -x[2] * rel[1] / n, n])
                    x, P, _ = _update(x, P, H, Vk - x[2] * n, r_tas)
                    x, P = _sanity(x, P, p) or (None, None)
                if x is not None and p.fuse_beta and t[k] - t_beta >= p.fusion_interval_s - 1e-9:
                    t_beta = t[k]
                    rel = np.array([vk[0] - x[0], vk[1] - x[1], vk[2]])
                    vb = C[k] @ rel
                    if abs(vb[0]) >= 0.1:
                        # d beta / d rel_ne
                        d = (C[k][1, :2] * vb[0] - C[k][0, :2] * vb[1]) / (vb[0] * vb[0])
                        H = np.array([-d[0], -d[1], 0.0])
                        innov = -vb[1] / vb[0]
                        x_new, P_new, S = _update(x, P, H, innov, r_beta)
                        if innov * innov > p.beta_gate_sigma ** 2 * S:
                            t_rejected = t[k] if t_rejected is None else t_rejected
                        else:
                            t_rejected = None
                        x, P = _sanity(x_new, P_new, p) or (None, None)
                        if t_rejected is not None and t[k] - t_rejected > p.beta_reset_s:
                            x = P = None       # PX4 re-initialises here: from the next sample
        if x is not None:
            wind[k] = (x[0], x[1], 0.0)
            scale[k] = x[2]
            sig[k] = np.sqrt(np.maximum(np.diag(P), 0.0))
    return ScaleEKFResult(wind, scale, sig)
