"""Model inversion: the wind (and the unmeasured alpha, beta) that makes the measured
controls and states a trim of the in-house model (the paper's "analytical approach", run
backwards), by weighted least squares with the noise covariance, batched.

A steady straight trim (p = q = r = 0, all six body accelerations zero) depends on the
air-relative state only: airspeed V, alpha, beta, roll phi, pitch theta, altitude h, and the
controls (elevator, aileron, rudder, throttle): ten unknowns ``s`` (`UNKNOWNS`) tied by six
equations ``f(s) = 0`` (`trim_residual`, Eqs. 1-6 through `dynamics.derivatives`). Eight of
them are measured (all but alpha, beta), with standard deviations sigma. The estimate is

    s_hat = argmin sum_i ((s_i - z_i) / sigma_i)^2   subject to   f(s) = 0

solved by Gauss-Newton on the KKT system of the linearised constraint (16 x 16 per row,
batched; converges quadratically when the residual of the fit is small, as it is), then

    w_hat = v_ground_measured - C_nb(phi_hat, theta_hat, psi_measured) V_hat [ca cb, sb, sa cb].

The GNSS velocity and the heading enter only this last line: the wind is free, so they
carry no information on s (the full weighted least squares over s, psi and w reduces to
this exactly). A column that is not measured (e.g. no airspeed sensor) is left out of the
fit: the trim equations then determine it.

Departures / limits: the in-house model is the paper-equivalent physics (linear
aerodynamics); on JSBSim full-level rows it flies the full level's propeller from the
thrust-law family (`airframe_for_rows`), so the throttle is used there too, and the stall
and the rotating Earth are the model error left. alpha-dot = beta-dot = 0 (a trim). Rows
whose iteration does not converge are returned with ``converged`` False (their estimate is
still the last iterate).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..model import atmosphere
from ..model.airframe import FIDELITIES, Airframe, load_airframe
from ..model.dynamics import BodyState, Controls, body_accelerations_components
from .triangle import air_velocity_ned

#: The unknowns of the fit, in order (column names of the trim dataset).
UNKNOWNS: tuple[str, ...] = ("airspeed_mps", "alpha_rad", "beta_rad", "phi_rad", "theta_rad", "altitude_m",
                             "elevator_rad", "aileron_rad", "rudder_rad", "throttle")
#: The unknowns a sensor or the autopilot can measure (alpha and beta are not).
MEASURABLE: tuple[str, ...] = tuple(c for c in UNKNOWNS if c not in ("alpha_rad", "beta_rad"))
#: The columns the wind step needs beside the fit.
WIND_COLUMNS: tuple[str, ...] = ("v_n_mps", "v_e_mps", "v_d_mps", "psi_rad")
#: Scale of the six trim equations in the fit (udot, vdot, wdot [m/s^2]; pdot, qdot, rdot [rad/s^2]).
_F_SCALE = np.array([1.0, 1.0, 1.0, 0.1, 0.1, 0.1])
#: Forward-difference steps of the constraint Jacobian, per unknown.
_STEP = np.array([1e-6, 1e-8, 1e-8, 1e-8, 1e-8, 1e-4, 1e-8, 1e-8, 1e-8, 1e-8])


@dataclass
class InversionResult:
    wind: np.ndarray        # (N, 3) NED [m/s]
    state: np.ndarray       # (N, 10) estimated unknowns, order UNKNOWNS
    converged: np.ndarray   # (N,) bool
    iterations: int
    trim_residual: np.ndarray  # (N,) max |f| of the scaled equations at the estimate
    columns: list = field(default_factory=list)   # the measured columns the fit used
    note: str | None = None                       # why a column was left out (`trusted_columns`)


def trim_residual(airframe: Airframe, s: np.ndarray, rho: np.ndarray | None = None) -> np.ndarray:
    """The six body accelerations (N, 6) of the steady straight state ``s`` (N, 10) with
    p = q = r = 0: Eqs. 1-6 (`dynamics.body_accelerations_components`) with the
    air-relative body velocity V (ca cb, sb, sa cb) and no wind. (With zero wind the
    literal-paper wind form is exact and skips a rotation; ``rho``: the density at the
    rows' altitudes when the caller has it.) A test checks this against
    `dynamics.derivatives` at earth-relative states in wind."""
    V, al, be, phi, th, h, de, da, dr, dt = s.T
    cb = np.cos(be)
    state = BodyState(V * np.cos(al) * cb, V * np.sin(be), V * np.sin(al) * cb, 0.0, 0.0, 0.0,
                      phi, th, 0.0, h)
    acc = body_accelerations_components(airframe, state, Controls(de, da, dr, dt), (0.0, 0.0, 0.0),
                                        literal_paper_wind=True, rho_kgpm3=rho)
    return np.stack(acc[:6], -1)


def _density(h: np.ndarray) -> np.ndarray:
    """US76 density; an iterate gone astray (NaN, outside -5..86 km) gets NaN, not an error."""
    ok = np.isfinite(h) & (h > -4999.0) & (h < 85999.0)
    out = np.full(h.shape, np.nan)
    out[ok] = atmosphere.density_kgpm3(h[ok])
    return out


def _scaled_f(airframe: Airframe, s: np.ndarray, rho=None) -> np.ndarray:
    return trim_residual(airframe, s, rho) / _F_SCALE


def constraint_jacobian(airframe: Airframe, s: np.ndarray, f0: np.ndarray | None = None,
                        rho: np.ndarray | None = None) -> np.ndarray:
    """d f_scaled / d s (N, 6, 10) by forward differences, all ten columns in one batched call."""
    n, k = s.shape
    if rho is None:
        rho = _density(s[:, 5])
    if f0 is None:
        f0 = _scaled_f(airframe, s, rho)
    sp = np.repeat(s[:, None, :], k, axis=1) + np.eye(k)[None] * _STEP
    rho_p = np.repeat(rho[:, None], k, axis=1)
    rho_p[:, 5] = _density(sp[:, 5, 5])   # only the altitude step moves the density
    fp = _scaled_f(airframe, sp.reshape(-1, k), rho_p.reshape(-1)).reshape(n, k, 6)
    return np.swapaxes((fp - f0[:, None, :]) / _STEP[None, :, None], 1, 2)


#: The trim's own unknowns (eliminated through the linearised constraint at each step) and
#: the four that parametrise the set of trims (V, phi, theta, h).
DEPENDENT = (1, 2, 6, 7, 8, 9)   # alpha, beta, elevator, aileron, rudder, throttle
FREE = (0, 3, 4, 5)              # airspeed, phi, theta, altitude


def feasible_directions(F: np.ndarray) -> np.ndarray:
    """A basis N (n, 10, 4) of the directions along which the linearised trim equations
    (Jacobian F (n, 6, 10)) stay satisfied: ds = N di with di the change of (V, phi,
    theta, h), the trim's own unknowns following (ds_dep = -F_dep^-1 F_free di)."""
    n = F.shape[0]
    A = -np.linalg.solve(F[:, :, DEPENDENT], F[:, :, FREE])        # (n, 6, 4)
    N = np.zeros((n, len(UNKNOWNS), len(FREE)))
    N[:, FREE, :] = np.eye(len(FREE))
    N[:, DEPENDENT, :] = A
    return N


def invert(airframe: Airframe, z: np.ndarray, sigma: np.ndarray, *, prior: np.ndarray | None = None,
           max_iter: int = 12, tol: float = 1e-10) -> tuple[np.ndarray, np.ndarray, int, np.ndarray]:
    """Constrained weighted least squares for a batch: ``z`` (N, 10) measurements in
    `UNKNOWNS` order (unmeasured entries ignored), ``sigma`` (N, 10) their standard
    deviations (``inf`` or NaN: not measured; alpha and beta always). ``prior`` (10,): the
    starting point of unmeasured unknowns (default alpha = beta = 0, V 25 m/s, h 1000 m,
    controls 0, throttle 0.5). Returns (s_hat, converged, iterations, max |f|).

    Each Gauss-Newton step eliminates the six trim unknowns `DEPENDENT` through the
    linearised equations (one 6 x 6 solve) and solves the 4 x 4 normal equations of the
    fit in the remaining `FREE` ones: the KKT system of the step, solved by its structure."""
    n, k = z.shape
    sigma = np.asarray(sigma, dtype=float)
    measured = np.isfinite(sigma) & (sigma > 0)
    w = np.where(measured, 1.0 / np.where(measured, sigma, 1.0) ** 2, 0.0)
    if prior is None:
        prior = np.array([25.0, 0.0, 0.0, 0.0, 0.0, 1000.0, 0.0, 0.0, 0.0, 0.5])
    s = np.where(measured, np.nan_to_num(z), prior[None, :])
    zz = np.nan_to_num(z)
    conv = np.zeros(n, dtype=bool)
    dep, free = list(DEPENDENT), list(FREE)
    it = 0
    rho = _density(s[:, 5])
    f = _scaled_f(airframe, s, rho)
    for it in range(1, max_iter + 1):
        act = np.nonzero(~conv)[0]
        if act.size == 0:
            it -= 1
            break
        F = constraint_jacobian(airframe, s[act], f[act], rho[act])
        rhs = np.concatenate([F[:, :, free], f[act][:, :, None]], axis=2)       # (m, 6, 5)
        try:
            sol = -np.linalg.solve(F[:, :, dep], rhs)
        except np.linalg.LinAlgError:
            sol = -np.stack([np.linalg.lstsq(a, b, rcond=None)[0]
                             for a, b in zip(F[:, :, dep], rhs, strict=True)])
        A, b = sol[:, :, :4], sol[:, :, 4]                                         # ds_dep = A di + b
        r = s[act] - zz[act]
        wd, wf = w[act][:, dep], w[act][:, free]
        M = np.einsum("mji,mj,mjk->mik", A, wd, A)
        M[:, np.arange(4), np.arange(4)] += wf
        g = wf * r[:, free] + np.einsum("mji,mj->mi", A, wd * (r[:, dep] + b))
        try:
            di = -np.linalg.solve(M, g[..., None])[..., 0]
        except np.linalg.LinAlgError:
            di = -np.stack([np.linalg.lstsq(a, c, rcond=None)[0] for a, c in zip(M, g, strict=True)])
        step = np.zeros((act.size, k))
        step[:, free] = di
        step[:, dep] = np.einsum("mij,mj->mi", A, di) + b
        s[act] += np.nan_to_num(step)
        rho[act] = _density(s[act, 5])
        f[act] = _scaled_f(airframe, s[act], rho[act])
        size = np.max(np.abs(step) / (_STEP * 1e2), axis=1)
        conv[act] = (np.max(np.abs(f[act]), axis=1) < tol) & (size < 1.0)
    return s, conv, it, np.max(np.abs(f), axis=1)


def wind_from_state(s: np.ndarray, v_ned: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """w = v_ground - C_nb(phi, theta, psi) V (ca cb, sb, sa cb), (N, 3)."""
    an, ae, ad = air_velocity_ned(s[:, 0], s[:, 1], s[:, 2], s[:, 3], s[:, 4], psi)
    return np.stack([v_ned[:, 0] - an, v_ned[:, 1] - ae, v_ned[:, 2] - ad], -1)


def rows_level(frame) -> str | None:
    """The one fidelity level of the rows ('paper' or 'full'; None: mixed or unknown)."""
    if "fidelity" not in frame.columns:
        return None
    levels = set(frame.get_column("fidelity").unique().to_list())
    return levels.pop() if len(levels) == 1 and levels <= set(FIDELITIES) else None


def airframe_for_rows(aircraft: str, frame) -> Airframe:
    """The in-house airframe to invert ``frame``'s rows with: the paper-level physics, with
    the thrust law of the rows' level from the thrust family (`wind_factory.model.propulsion`):
    at the full level the propeller's (its stall and rotating Earth stay model error)."""
    airframe = load_airframe(aircraft, fidelity="paper")
    if rows_level(frame) == "full":
        try:
            full = load_airframe(aircraft, fidelity="full")
        except ValueError:
            return airframe
        airframe = replace(airframe, thrust=full.thrust)
    return airframe


def trusted_columns(frame, columns=None, airframe: Airframe | None = None) -> tuple[list[str], str | None]:
    """The measurable columns the in-house model can use on ``frame`` (those it has, within
    ``columns`` when given), and a note when one is left out: the throttle, when the rows
    come from another physics level than the in-house model's (``fidelity`` not 'paper':
    JSBSim's full level has a propeller whose thrust falls with airspeed, so the in-house
    map thrust = throttle x T_max would bend the fit; left out, the trim equations determine
    the throttle instead)."""
    use = [c for c in MEASURABLE if c in frame.columns and (columns is None or c in columns)]
    note = None
    if airframe is not None and "throttle" in use:
        level = "full" if airframe.thrust.propeller_fraction == 1.0 else (
            "paper" if airframe.thrust.propeller_fraction == 0.0 else None)
        if level is not None and rows_level(frame) == level:
            return use, None      # the airframe flies the rows' own thrust law
    if "throttle" in use and "fidelity" in frame.columns:
        levels = set(frame.get_column("fidelity").unique().to_list())
        if levels != {"paper"}:
            use.remove("throttle")
            note = (f"throttle not used: the rows' fidelity {sorted(levels)} has another thrust model "
                    f"than the in-house one")
    return use, note


@dataclass(frozen=True)
class RowsModel:
    """The in-house model a frame's rows are read with and the measured columns it uses:
    the one choice that `model_inversion` and `floor.error_covariance` share, so that the
    floor describes the inversion that runs (same airframe, same thrust law, same inputs)."""
    airframe: Airframe
    columns: list[str]
    note: str | None       # why a column was left out (`trusted_columns`)


def model_for_rows(frame, *, airframe: Airframe | str | None = None, columns=None) -> RowsModel:
    """The model and inputs for ``frame``'s rows. ``airframe``: an `Airframe` (used as
    given) or a name (default: the frame's one ``aircraft``, else Maraal), which gets the
    thrust law of the rows' fidelity (`airframe_for_rows`: at the full level the propeller,
    and then the throttle is a measurement); ``columns``: the measurable columns allowed
    (default all the frame has), less those the model cannot use (`trusted_columns`)."""
    if airframe is None:
        names = frame.get_column("aircraft").unique().to_list() if "aircraft" in frame.columns else ["maraal"]
        if len(names) != 1:
            raise ValueError(f"the in-house model needs one aircraft per call, the frame has {names}")
        airframe = names[0]
    if isinstance(airframe, str):
        airframe = airframe_for_rows(airframe, frame)
    use, note = trusted_columns(frame, columns, airframe)
    return RowsModel(airframe=airframe, columns=use, note=note)


def measurement_sigmas(profile, values: dict, columns) -> np.ndarray:
    """(N, 10) standard deviations of each row's measured unknowns under ``profile`` (every
    row its own flight: `NoiseProfile.total_sigma`); ``inf`` where a column is not among
    ``columns`` (not measured), alpha and beta always ``inf``."""
    n = len(next(iter(values.values())))
    out = np.full((n, len(UNKNOWNS)), np.inf)
    for j, c in enumerate(UNKNOWNS):
        if c in MEASURABLE and c in columns:
            out[:, j] = np.broadcast_to(profile.total_sigma(c, values.get(c)), (n,))
    return out


def model_inversion(frame, profile, *, airframe: Airframe | str | None = None, columns=None,
                    chunk: int = 20000) -> InversionResult:
    """`invert` on a polars frame with the dataset's column names (noisy, as measured).
    ``profile``: the noise the weights assume (a `wind_factory.sensors.NoiseProfile`; a
    profile without noise gets the ``typical`` weights, which changes nothing on
    noise-free data); ``airframe`` and ``columns``: as `model_for_rows` (which chooses the
    model and inputs, the floor's choice too)."""
    from ..sensors import load_profile

    profile = load_profile(profile)
    if profile.is_zero():
        profile = load_profile("typical")
    missing = [c for c in WIND_COLUMNS if c not in frame.columns]
    if missing:
        raise ValueError(f"missing column(s) for the model inversion: {', '.join(missing)}")
    chosen = model_for_rows(frame, airframe=airframe, columns=columns)
    airframe, use, note = chosen.airframe, chosen.columns, chosen.note
    values = {c: frame.get_column(c).cast(float).to_numpy() for c in use}
    n = frame.height
    z = np.full((n, len(UNKNOWNS)), np.nan)
    for j, c in enumerate(UNKNOWNS):
        if c in values:
            z[:, j] = values[c]
    sigma = measurement_sigmas(profile, values, use)
    v_ned = frame.select(list(WIND_COLUMNS[:3])).cast(float).to_numpy()
    psi = frame.get_column("psi_rad").cast(float).to_numpy()
    s = np.empty_like(z)
    conv = np.zeros(n, dtype=bool)
    resid = np.zeros(n)
    iters = 0
    for a in range(0, n, chunk):
        b = min(n, a + chunk)
        s[a:b], conv[a:b], it, resid[a:b] = invert(airframe, z[a:b], sigma[a:b])
        iters = max(iters, it)
    return InversionResult(wind=wind_from_state(s, v_ned, psi), state=s, converged=conv, iterations=iters,
                           trim_residual=resid, columns=use, note=note)
