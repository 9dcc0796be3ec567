"""The first-order error-propagation floor of a wind estimate (Cramer-Rao style).

For a trim row, the measurements are (`inversion.UNKNOWNS` less alpha, beta) with standard
deviations sigma, the heading psi and the GNSS velocity; the trim equations f(s) = 0 tie the
ten unknowns s. Linearised at the true state: the feasible directions ds = N di
(`inversion.feasible_directions`, N = [I; -F_dep^-1 F_free] over the free V, phi, theta, h),
so the best unbiased estimate of s has covariance

    Cov(s_hat) = N (N^T W N)^-1 N^T,     W = diag(1 / sigma^2),

and the wind w = v_ground - C_nb(phi, theta, psi) v_air(V, alpha, beta) has

    Cov(w_hat) = J_s Cov(s_hat) J_s^T + sigma_psi^2 J_psi J_psi^T + diag(sigma_v^2)

(J: the derivatives of w, by central differences). No estimator that is unbiased and uses
only these measurements of one trim does better to first order; one that knows the wind's
prior distribution (a network trained on it) can. `floor_rmse` averages the diagonal
over rows: the RMSE floor per component. Every sigma scales with the noise scale, so the
floor does too (exactly, at first order). A test compares it with the Monte-Carlo RMSE of
`model_inversion`.

The model and the inputs per fidelity are the inversion's (`inversion.model_for_rows`): the
paper level's airframe with the throttle on paper-level rows; on full-level rows the
full level's propeller thrust law with the throttle. The rest of the full level (its stall,
the rotating Earth) is model error the floor does not see.
"""

from __future__ import annotations

import numpy as np

from ..model.airframe import Airframe
from .inversion import (
    MEASURABLE,
    UNKNOWNS,
    constraint_jacobian,
    feasible_directions,
    measurement_sigmas,
    model_for_rows,
)
from .triangle import air_velocity_ned

_DV = np.array([1e-4, 1e-6, 1e-6, 1e-6, 1e-6])   # central-difference steps for V, alpha, beta, phi, theta


def _wind_jacobians(s: np.ndarray, psi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """d w / d s (N, 3, 10) and d w / d psi (N, 3), w = v - air_velocity_ned(s, psi)."""
    n = s.shape[0]
    Js = np.zeros((n, 3, len(UNKNOWNS)))
    base = [s[:, 0], s[:, 1], s[:, 2], s[:, 3], s[:, 4]]
    for j, h in enumerate(_DV):
        up = [a + (h if i == j else 0.0) for i, a in enumerate(base)]
        dn = [a - (h if i == j else 0.0) for i, a in enumerate(base)]
        d = (np.stack(air_velocity_ned(*up, psi), -1) - np.stack(air_velocity_ned(*dn, psi), -1)) / (2 * h)
        Js[:, :, j] = -d
    h = 1e-6
    Jpsi = -(np.stack(air_velocity_ned(*base, psi + h), -1)
             - np.stack(air_velocity_ned(*base, psi - h), -1)) / (2 * h)
    return Js, Jpsi


def error_covariance(frame, profile, *, airframe: Airframe | str | None = None, columns=None) -> np.ndarray:
    """(N, 3, 3) first-order covariance of the wind estimate of each row of ``frame`` (the
    noise-free truth: the Jacobians are taken at the true state) under ``profile``, when
    the measurements are ``columns`` (default: every measurable column, the heading and the
    GNSS velocity: the autopilot's set). The airframe, its thrust law and the columns used
    are `inversion.model_for_rows`'s choice, the model inversion's own: on full-level rows
    the full level's propeller, with the throttle measured."""
    from ..sensors import load_profile

    profile = load_profile(profile)
    chosen = model_for_rows(frame, airframe=airframe, columns=columns)
    airframe, use = chosen.airframe, chosen.columns
    s = frame.select(list(UNKNOWNS)).cast(float).to_numpy()
    psi = frame.get_column("psi_rad").cast(float).to_numpy()
    sig = measurement_sigmas(profile, {c: s[:, UNKNOWNS.index(c)] for c in MEASURABLE}, use)
    w = np.where(np.isfinite(sig) & (sig > 0),
                 1.0 / np.where(np.isfinite(sig) & (sig > 0), sig, 1.0) ** 2, 0.0)
    N = feasible_directions(constraint_jacobian(airframe, s))
    info = np.einsum("nik,ni,nil->nkl", N, w, N)
    cov_s = N @ np.linalg.pinv(info) @ np.swapaxes(N, 1, 2)
    Js, Jpsi = _wind_jacobians(s, psi)
    cov = Js @ cov_s @ np.swapaxes(Js, 1, 2)
    sig_psi = profile.total_sigma("psi_rad")
    cov += sig_psi ** 2 * Jpsi[:, :, None] * Jpsi[:, None, :]
    for k, c in enumerate(("v_n_mps", "v_e_mps", "v_d_mps")):
        cov[:, k, k] += profile.total_sigma(c) ** 2
    return cov


def floor_rmse(cov: np.ndarray) -> dict[str, float]:
    """RMSE floor per component (and pooled 'all') from per-row covariances (N, 3, 3)."""
    d = np.diagonal(cov, axis1=1, axis2=2)
    per = np.sqrt(np.mean(d, axis=0))
    out = {c: float(per[i]) for i, c in enumerate(("north", "east", "down"))}
    out["all"] = float(np.sqrt(np.mean(d)))
    return out
