"""Shared helpers of the trim tests."""

import math
from dataclasses import fields

import numpy as np

from wind_factory.trim.crosscheck import TOLERANCE, abs_difference


def max_diffs(a, b):
    """|a - b| for every quantity with a tolerance (`crosscheck.TOLERANCE`, the one definition)."""
    get = (lambda r, k: r[k]) if isinstance(a, dict) else getattr
    return {k: float(abs_difference(k, get(a, k), get(b, k))) for k in TOLERANCE}


def assert_same_trim(a, b, tol=None, label=""):
    tol = tol or TOLERANCE
    d = max_diffs(a, b)
    bad = {k: v for k, v in d.items() if not v <= tol[k]}
    assert not bad, f"{label}: differences over tolerance: {bad}"


def random_specs(n, seed, lateral=None):
    from wind_factory.trim import TrimSpec
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        wh, wd = rng.uniform(0, 8), rng.uniform(0, 2 * math.pi)
        out.append(TrimSpec(airspeed_mps=rng.uniform(22, 35), altitude_m=rng.uniform(100, 2000),
                            gamma_rad=math.radians(rng.uniform(-4, 10)),
                            track_rad=rng.uniform(0, 2 * math.pi),
                            wind_ned_mps=(wh * math.cos(wd), wh * math.sin(wd), rng.uniform(-2, 2)),
                            lateral=lateral or ("crab" if i % 2 else "sideslip")))
    return out


def write_row_ic_and_wind(fdm, row) -> None:
    """README's "Replaying a stored trim" steps 1-2 on a plain FGFDMExec: the row's initial
    condition (position, attitude, body velocities, zero rates) in JSBSim's own units, run_ic,
    then the row's wind in the gust properties. Property names from the registry only."""
    from wind_factory.jsbsim.properties import P
    from wind_factory.jsbsim.units import FT_TO_M
    for prop, value in ((P.ic_h, row["altitude_m"] / FT_TO_M), (P.ic_lat, row["latitude_deg"]),
                        (P.ic_lon, row["longitude_deg"]), (P.ic_phi, row["phi_rad"]),
                        (P.ic_theta, row["theta_rad"]), (P.ic_psi, row["psi_rad"]),
                        (P.ic_u, row["u_b_mps"] / FT_TO_M), (P.ic_v, row["v_b_mps"] / FT_TO_M),
                        (P.ic_w, row["w_b_mps"] / FT_TO_M), (P.ic_p, 0.0), (P.ic_q, 0.0), (P.ic_r, 0.0)):
        fdm[prop.name] = value
    fdm.run_ic()
    for prop, col in ((P.gust_n, "wind_n_mps"), (P.gust_e, "wind_e_mps"), (P.gust_d, "wind_d_mps")):
        fdm[prop.name] = row[col] / FT_TO_M


def frozen_accelerations(fdm, max_passes: int):
    """README's replay, last step: the body accelerations at the frozen state (integration
    suspended, trim status on), run until two passes give the same values (at most
    ``max_passes``), as a numpy array in the registry's SI units."""
    import numpy as np

    from wind_factory.jsbsim.properties import ACCELERATIONS, get
    fdm.suspend_integration()
    fdm.set_trim_status(True)
    last = None
    for _ in range(max_passes):
        fdm.run()
        acc = np.array([get(fdm, p) for p in ACCELERATIONS])
        if last is not None and np.array_equal(acc, last):
            break
        last = acc
    return acc


def value_bits(a) -> bytes:
    """A float, or an array or sequence of them, by its IEEE bytes (exact identity)."""
    return np.asarray(a, dtype=float).tobytes()


def result_key(r) -> tuple:
    """Every field of a TrimResult but its spec and timing, floats and tuples of floats by
    their bits: two results are the same trim bit for bit when their keys are equal."""
    out = []
    for f in fields(r):
        if f.name in ("spec", "solve_time_s", "solver_result"):
            continue
        v = getattr(r, f.name)
        numeric = isinstance(v, float) or (isinstance(v, tuple) and v and isinstance(v[0], float))
        out.append(value_bits(v) if numeric else v)
    return tuple(out)
