"""How much a steady coordinated turn's trim moves with the heading at fixed airspeed, turn
rate, air-relative flight-path angle and wind (docs/turning-trims.md).

A turn in a uniform wind is steady relative to the air mass, yet JSBSim (and the in-house
model after it) takes alpha-dot and beta-dot from the earth-relative body accelerations,
which in a turn in wind are -omega_b x W_b and rotate with the heading: CL_alphadot,
Cm_alphadot and CY_betadot then see a rate that is not there, and the trim depends on
where in the circle the aircraft is. This sweeps 36 headings per case and writes the spread
(max - min) of each trim quantity; calm air, and the model with its alpha-dot and beta-dot
terms set to zero, are the controls (spread ~0 by construction). JSBSim's full level flies
a rotating WGS84 Earth (the paper level a non-rotating sphere): its Coriolis terms depend
on the heading too, in calm air as well.

    python benchmarks/turn_heading_sensitivity.py [--out results/turning_heading_sensitivity.json]
"""

import argparse
import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from wind_factory.trim import TrimSpec, make_solver

QUANTITIES = ("elevator_rad", "aileron_rad", "rudder_rad", "throttle", "alpha_rad", "phi_rad", "theta_rad")
CASES = [  # (airspeed [m/s], turn rate [rad/s], wind NED [m/s])
    (25.0, 0.2, (8.0, 0.0, 0.0)),
    (25.0, 0.2, (6.0, 0.0, 1.5)),
    (22.0, 0.3, (8.0, 0.0, 0.0)),
    (30.0, 0.1, (8.0, 0.0, 0.0)),
    (25.0, 0.2, (0.0, 0.0, 0.0)),
]
N_HEADINGS = 36


def sweep(solver, V, omega, wind, n=N_HEADINGS):
    """The spread (max - min over n headings) of each of QUANTITIES, and whether all converged."""
    specs = [TrimSpec(airspeed_mps=V, altitude_m=500.0, lateral="coordinated", turn_rate_radps=omega,
                      gamma_air_rad=math.asin(wind[2] / V), heading_rad=2 * math.pi * k / n,
                      wind_ned_mps=wind)
             for k in range(n)]
    res = solver.solve_many(specs)
    spread = {q: float(np.ptp([getattr(r, q) for r in res])) for q in QUANTITIES}
    return spread, all(r.converged for r in res)


def lag_free(solver):
    af = solver.airframe
    solver.airframe = replace(af, aero=replace(af.aero, CLalphadot=0.0, Cmalphadot=0.0, CYbetadot=0.0))
    return solver


def run():
    solvers = {"inhouse": make_solver(backend="inhouse"),
               "inhouse_without_alphadot_terms": lag_free(make_solver(backend="inhouse")),
               "jsbsim_paper": make_solver(backend="jsbsim", fidelity="paper"),
               "jsbsim_full": make_solver(backend="jsbsim", fidelity="full")}
    out = []
    for V, omega, wind in CASES:
        row = {"airspeed_mps": V, "turn_rate_radps": omega, "wind_ned_mps": list(wind),
               "gamma_air": "level ground path (sin gamma_air = W_d / V)", "headings": N_HEADINGS}
        for name, s in solvers.items():
            spread, ok = sweep(s, V, omega, wind)
            row[name] = {"all_converged": ok, "spread": spread}
        out.append(row)
    return {"about": __doc__.split("\n\n")[0], "cases": out}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("results/turning_heading_sensitivity.json"))
    a = ap.parse_args(argv)
    doc = run()
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(doc, indent=1) + "\n")
    for c in doc["cases"]:
        print(c["airspeed_mps"], c["turn_rate_radps"], c["wind_ned_mps"],
              {k: {q: f"{v:.1e}" for q, v in c[k]["spread"].items() if q in ("elevator_rad", "phi_rad")}
               for k in c if isinstance(c[k], dict)})


if __name__ == "__main__":
    main()
