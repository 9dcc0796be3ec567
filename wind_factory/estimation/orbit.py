"""The orbit fit: the horizontal wind from GNSS velocity alone, and the pitot's scale.

Flown at constant true airspeed V with air-relative climb rate h_a, the horizontal air
velocity keeps its magnitude V_h = sqrt(V^2 - h_a^2) while its direction turns through
every heading of an orbit; the ground velocity is that plus the wind, so over a full orbit
its horizontal hodograph (v_n, v_e) is a circle whose **centre is the horizontal wind**
(w_n, w_e) and whose **radius is V_h**. Neither the pitot nor the heading enters.

- `fit_circle`: algebraic least-squares circle fit, Taubin's (G. Taubin, "Estimation of
  planar curves, surfaces and nonplanar space curves defined by implicit equations",
  IEEE TPAMI 13(11), 1991; in the form of N. Chernov, *Circular and Linear Regression*,
  CRC 2010, ch. 5), which unlike Kasa's (I. Kasa, IEEE Trans. Instrum. Meas. 25, 1976)
  has no radius bias of order sigma^2 / R on a full circle; ``method='kasa'`` is kept as
  the simplest reference. Then optionally the geometric (orthogonal-distance) fit by
  Gauss-Newton/Levenberg-Marquardt from the algebraic one (`scipy.optimize.least_squares`):
  the maximum-likelihood estimate for independent Gaussian errors of equal variance in
  v_n and v_e. For N samples spread evenly over a full circle with such errors of standard
  deviation sigma, its centre has standard deviation sigma sqrt(2 / N) per component and
  its radius sigma sqrt(1 / N) (the Cramer-Rao bound of the geometric model: the
  Jacobian's rows are (cos t, sin t, 1)); real GNSS errors are correlated in time
  (Gauss-Markov), so the effective N is smaller than the sample count.
- `orbit_fit`: the wind and, given the pitot's readings, the **airspeed scale**
  (pitot reading / true airspeed; 1.25 = reads 25 % high): scale = mean(pitot) /
  mean(sqrt(R^2 + (v_d - w_d)^2)), i.e. the fitted horizontal airspeed with the vertical
  air-relative velocity put back (GNSS v_d, the vertical wind ``wind_d_mps`` if known,
  else 0: at 25 m/s a 1.5 m/s vertical wind left out biases the scale by 0.18 %).
  It refuses (`OrbitFitError`, an InputError) a hodograph whose air-velocity direction
  about the fitted centre sweeps less than ``min_coverage_rad`` (default 300 deg: a short
  arc leaves centre and radius nearly collinear, and its centre error grows without bound
  as the arc shrinks), and one whose RMS residual exceeds `MAX_RESIDUAL_FRACTION` of the
  radius (not a circle: a straight leg's noisy blob).

What the model assumes, and where it breaks: constant airspeed and constant wind over the
orbit (turbulence and airspeed-hold errors become the residual; a wind changing over the
orbit moves the centre to its mean only to first order) and the GNSS velocity's error
independent of heading. Pure functions; SI units.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ..errors import InputError

#: the least sweep of the air-velocity direction the fit accepts (see the module docstring)
MIN_COVERAGE_RAD = math.radians(300.0)
#: the largest RMS residual, as a fraction of the radius, of a hodograph taken for a circle
#: (a straight leg's noisy blob fits a small circle through its own scatter: residual ~ R)
MAX_RESIDUAL_FRACTION = 0.2
CIRCLE_METHODS = ("taubin", "kasa")


class OrbitFitError(InputError):
    """A hodograph the orbit fit cannot use (too short an arc, too few samples; one line)."""


@dataclass(frozen=True)
class OrbitFit:
    """The fitted circle and what it gives. ``coverage_rad``: how far the air-velocity
    direction (about the fitted centre) swept; ``residual_rms_mps``: RMS of |v - c| - R."""
    wind_n_mps: float
    wind_e_mps: float
    horizontal_airspeed_mps: float
    true_airspeed_mps: float
    airspeed_scale: float | None
    coverage_rad: float
    residual_rms_mps: float
    samples: int
    method: str

    def to_dict(self) -> dict:
        return asdict(self)


def fit_circle(x, y, method: str = "taubin") -> tuple[float, float, float]:
    """Algebraic circle fit (centre x, centre y, radius) of points (x, y)."""
    if method not in CIRCLE_METHODS:
        raise InputError(f"circle fit method must be one of {', '.join(CIRCLE_METHODS)}, got {method!r}")
    x = np.asarray(x, float).ravel()
    y = np.asarray(y, float).ravel()
    if x.size < 3 or x.size != y.size:
        raise OrbitFitError(f"a circle fit needs >= 3 points of (x, y), got {x.size} and {y.size}")
    xm, ym = x.mean(), y.mean()
    u, v = x - xm, y - ym          # centred: the fit is then well conditioned
    z = u * u + v * v
    if method == "kasa":
        # minimise sum (z + D u + E v + F)^2
        A = np.column_stack([u, v, np.ones_like(u)])
        D, E, F = np.linalg.lstsq(A, -z, rcond=None)[0]
        a, b = -D / 2.0, -E / 2.0
        return float(a + xm), float(b + ym), float(math.sqrt(max(a * a + b * b - F, 0.0)))
    # Taubin (Chernov's Newton form on the centred moments)
    zm = z.mean()
    z0 = (z - zm) / (2.0 * math.sqrt(zm))
    M = np.column_stack([z0, u, v])
    _, s, Vt = np.linalg.svd(M, full_matrices=False)
    A = Vt[-1]
    A = np.array([A[0] / (2.0 * math.sqrt(zm)), A[1], A[2]])
    A0 = -zm * A[0]
    a, b = -A[1] / (2.0 * A[0]), -A[2] / (2.0 * A[0])
    r = math.sqrt(A[1] ** 2 + A[2] ** 2 - 4.0 * A[0] * A0) / (2.0 * abs(A[0]))
    return float(a + xm), float(b + ym), float(r)


def refine_circle(x, y, centre_x: float, centre_y: float, radius: float) -> tuple[float, float, float]:
    """Geometric fit: minimise sum (|p - c| - R)^2 from a starting circle."""
    from scipy.optimize import least_squares

    x = np.asarray(x, float).ravel()
    y = np.asarray(y, float).ravel()

    def res(p):
        return np.hypot(x - p[0], y - p[1]) - p[2]

    def jac(p):
        d = np.maximum(np.hypot(x - p[0], y - p[1]), 1e-12)
        return np.column_stack([-(x - p[0]) / d, -(y - p[1]) / d, -np.ones_like(x)])

    sol = least_squares(res, [centre_x, centre_y, radius], jac=jac, method="lm", xtol=1e-12, ftol=1e-12)
    cx, cy, r = sol.x
    return float(cx), float(cy), float(abs(r))


def coverage_rad(x, y, centre_x: float, centre_y: float) -> float:
    """How far the direction of (x, y) about the centre sweeps, in order (unwrapped range)."""
    ang = np.unwrap(np.arctan2(np.asarray(y, float) - centre_y, np.asarray(x, float) - centre_x))
    return float(ang.max() - ang.min()) if ang.size else 0.0


def orbit_fit(v_n, v_e, *, airspeed=None, v_d=None, wind_d_mps: float = 0.0, method: str = "taubin",
              refine: bool = True, min_coverage_rad: float = MIN_COVERAGE_RAD) -> OrbitFit:
    """The orbit fit of one piece (samples in time order): see the module docstring.
    ``airspeed``: the pitot's readings over the same samples (for the scale); ``v_d``: GNSS
    vertical velocity (0 if not given)."""
    v_n = np.asarray(v_n, float).ravel()
    v_e = np.asarray(v_e, float).ravel()
    ok = np.isfinite(v_n) & np.isfinite(v_e)
    if ok.sum() < 10:
        raise OrbitFitError(f"orbit fit: {int(ok.sum())} finite samples; at least 10 are needed")
    cx, cy, r = fit_circle(v_n[ok], v_e[ok], method)
    cov = coverage_rad(v_n[ok], v_e[ok], cx, cy)
    if cov < min_coverage_rad:
        raise OrbitFitError(f"orbit fit: the air-velocity direction sweeps {math.degrees(cov):.0f} deg, "
                            f"less than the {math.degrees(min_coverage_rad):.0f} deg an orbit fit needs")
    if refine:
        cx, cy, r = refine_circle(v_n[ok], v_e[ok], cx, cy, r)
        method = method + "+geometric"
    resid = np.hypot(v_n[ok] - cx, v_e[ok] - cy) - r
    rms = float(np.sqrt(np.mean(resid ** 2)))
    if rms > MAX_RESIDUAL_FRACTION * r:
        raise OrbitFitError(f"orbit fit: not a circle (RMS residual {rms:.2f} m/s against a radius "
                            f"of {r:.2f} m/s)")
    vd = np.zeros_like(v_n) if v_d is None else np.asarray(v_d, float).ravel()
    tas = np.sqrt(r * r + (vd - wind_d_mps) ** 2)
    scale = None
    if airspeed is not None:
        a = np.asarray(airspeed, float).ravel()
        use = ok & np.isfinite(a) & np.isfinite(tas)
        scale = float(a[use].mean() / tas[use].mean())
    return OrbitFit(wind_n_mps=cx, wind_e_mps=cy, horizontal_airspeed_mps=r,
                    true_airspeed_mps=float(np.nanmean(tas[ok])), airspeed_scale=scale, coverage_rad=cov,
                    residual_rms_mps=rms, samples=int(ok.sum()),
                    method=method)
