"""Writes straight_trim_bits.json: straight trims (in-house root and batched, JSBSim root at
the full level) of 12 random specs, every value as a hexadecimal float, made with the code
before turning trims existed (commit c21f3cb). tests/test_trim_turning.py checks that
today's code gives the same bits.

    PYTHONPATH=<checkout of c21f3cb> python tests/data/make_straight_trim_bits.py
"""

import json
import math
from pathlib import Path

import numpy as np

from wind_factory.trim import TrimSpec, make_solver

KEYS = ("elevator_rad", "aileron_rad", "rudder_rad", "throttle", "alpha_rad", "beta_rad", "theta_rad",
        "phi_rad", "psi_rad", "u_b_mps", "v_b_mps", "w_b_mps", "v_n_mps", "v_e_mps", "v_d_mps")
METHODS = (("inhouse", "root"), ("inhouse", "batched"), ("jsbsim", "root"))


def specs():
    rng = np.random.default_rng(1919)
    out = []
    for i in range(12):
        wh, wd = rng.uniform(0, 8), rng.uniform(0, 2 * math.pi)
        out.append(dict(airspeed_mps=rng.uniform(22, 35), altitude_m=rng.uniform(100, 2000),
                        gamma_rad=math.radians(rng.uniform(-4, 10)), track_rad=rng.uniform(0, 2 * math.pi),
                        wind_ned_mps=[wh * math.cos(wd), wh * math.sin(wd), rng.uniform(-2, 2)],
                        lateral="crab" if i % 2 else "sideslip"))
    return out


def main():
    sp = specs()
    ts = [TrimSpec(**{**d, "wind_ned_mps": tuple(d["wind_ned_mps"])}) for d in sp]
    rows = {}
    for backend, method in METHODS:
        res = make_solver(backend=backend, method=method).solve_many(ts)
        rows[f"{backend}-{method}"] = [[float(r.as_row()[k]).hex() for k in KEYS] for r in res]
    doc = {"made_with": "c21f3cb", "keys": KEYS, "specs": sp, "rows": rows}
    (Path(__file__).parent / "straight_trim_bits.json").write_text(json.dumps(doc, indent=1) + "\n")


if __name__ == "__main__":
    main()
