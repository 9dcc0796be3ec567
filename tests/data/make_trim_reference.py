"""Writes tests/data/trim_reference_cases.json: the trim-consistency regression cases.

Each case is a spec and the expected trim. Expected values come from the in-house
root-finder and are written only if JSBSim's own trim and the root-finder on JSBSim
(paper-equivalent level) reproduce them within the trim issue's tolerances
(`wind_factory.trim.crosscheck.TOLERANCE`) and give the
same verdict: three independent solvers on two independent models agree on every
number in the file. Cases that must fail carry the reason.

    python tests/data/make_trim_reference.py
"""

import json
import math
from dataclasses import asdict
from pathlib import Path

from wind_factory.trim.crosscheck import TOLERANCE, abs_difference
from wind_factory.trim import TrimSpec, make_solver

D = math.radians
CASES = [
    ("level, calm", TrimSpec(30.0, 1000.0)),
    ("climb +10 deg, fast, low (envelope corner)", TrimSpec(35.0, 100.0, D(10.0))),
    ("climb +10 deg, slow, high (envelope corner)", TrimSpec(20.0, 2000.0, D(10.0))),
    ("descent -5 deg", TrimSpec(30.0, 2000.0, D(-5.0))),
    ("descent -10 deg, fast, high (envelope corner)", TrimSpec(35.0, 2000.0, D(-10.0))),
    ("headwind 10 m/s, heading 90", TrimSpec(28.0, 800.0, 0.0, D(90.0), (0.0, -10.0, 0.0))),
    ("tailwind 10 m/s, heading 180", TrimSpec(28.0, 800.0, 0.0, D(180.0), (-10.0, 0.0, 0.0))),
    ("crosswind 6 m/s, sideslip, heading 45", TrimSpec(30.0, 500.0, 0.0, D(45.0), (6.0 * math.cos(D(135)), 6.0 * math.sin(D(135)), 0.0))),
    ("crosswind 6 m/s, crab, heading 45", TrimSpec(30.0, 500.0, 0.0, D(45.0), (6.0 * math.cos(D(135)), 6.0 * math.sin(D(135)), 0.0), "crab")),
    ("crosswind 10 m/s, crab, slow, low", TrimSpec(20.0, 100.0, 0.0, D(0.0), (0.0, 10.0, 0.0), "crab")),
    ("updraft 2 m/s, level", TrimSpec(25.0, 1500.0, 0.0, D(270.0), (0.0, 0.0, -2.0))),
    ("downdraft 2 m/s, climb +5 deg", TrimSpec(32.0, 300.0, D(5.0), D(300.0), (0.0, 0.0, 2.0))),
    ("3-D wind from 45 deg, sideslip, heading 300", TrimSpec(26.0, 1200.0, D(3.0), D(300.0), (-4.95, -4.95, 1.0))),
    ("3-D wind, crab, heading 200, descent", TrimSpec(33.0, 700.0, D(-3.0), D(200.0), (3.0, -7.0, -1.5), "crab")),
    ("must fail: -10 deg at 20 m/s needs negative thrust", TrimSpec(20.0, 500.0, D(-10.0))),
    ("must fail: headwind stronger than airspeed", TrimSpec(20.0, 500.0, 0.0, 0.0, (-25.0, 0.0, 0.0))),
]
KEYS = ("elevator_rad", "aileron_rad", "rudder_rad", "throttle", "elevator_cmd", "aileron_cmd", "rudder_cmd",
        "alpha_rad", "beta_rad", "theta_rad", "phi_rad", "psi_rad", "u_b_mps", "v_b_mps", "w_b_mps", "ground_speed_mps")


def main():
    ref = make_solver(backend="inhouse", method="root")
    checks = [make_solver(backend="jsbsim", fidelity="paper", method=m) for m in ("jsbsim", "root")]
    out = []
    for name, spec in CASES:
        r = ref.solve(spec)
        for c in checks:
            o = c.solve(spec)
            assert o.converged == r.converged, (name, c.method, o.fail_reason, r.fail_reason)
            if r.converged:
                for k, t in TOLERANCE.items():
                    assert abs_difference(k, getattr(o, k), getattr(r, k)) <= t, (name, c.method, k)
        assert r.converged == (not name.startswith("must fail")), (name, r.fail_reason)
        case = {"name": name, "spec": asdict(spec), "converged": r.converged}
        if r.converged:
            case["expected"] = {k: getattr(r, k) for k in KEYS}
        else:
            case["fail_reason"] = r.fail_reason
        out.append(case)
    path = Path(__file__).with_name("trim_reference_cases.json")
    path.write_text(json.dumps({"aircraft": "maraal", "fidelity": "paper", "tolerance": TOLERANCE, "cases": out}, indent=1))
    print(f"wrote {len(out)} cases to {path}")


if __name__ == "__main__":
    main()
