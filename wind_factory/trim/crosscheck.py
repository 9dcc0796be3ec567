"""Cross-validation of the trim methods on the same random specs.

``python scripts/crosscheck_trims.py --samples 500 --seed 0 [--fidelity paper|full]
[--turn-rate-range LO HI]``

Every method trims the same specs (the paper's envelope, winds from any direction,
headings 0-360 deg, both lateral modes alternating); each is compared with the reference
(the in-house root-finder): max and 99th percentile of each difference over specs where
both converged, the converged fraction per method, the fraction of specs with the same
verdict, and time per trim. Writes ``crosscheck.json`` and ``crosscheck.md``.

At the paper-equivalent level the tolerances of the trim issue apply (controls 1e-4 rad,
throttle 1e-5, angles 1e-5 rad, same verdict on >= 99.5 %); at the full level the same
table reports how far JSBSim's full model is from the in-house one (no tolerance).
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..cliargs import Parser, command
from ..factory.sampling import SamplingConfig, sample_specs
from ..fileio import atomic_write_text
from ..model.airframe import FIDELITIES
from ..model.frames import wrap_angle
from . import make_solver

QUANTITIES = ("elevator_rad", "aileron_rad", "rudder_rad", "throttle", "alpha_rad", "beta_rad",
              "phi_rad", "theta_rad", "psi_rad")
#: The trim issue's cross-validation tolerances, the one definition (this report, the trim
#: tests, the reference-case generator): max |difference| between two trims of one spec
#: [rad; throttle 0-1]
TOLERANCE = {"elevator_rad": 1e-4, "aileron_rad": 1e-4, "rudder_rad": 1e-4, "throttle": 1e-5,
             "alpha_rad": 1e-5, "beta_rad": 1e-5, "phi_rad": 1e-5, "theta_rad": 1e-5, "psi_rad": 1e-5}
VERDICT_AGREEMENT_MIN = 0.995
REFERENCE = ("inhouse", "root")


def abs_difference(quantity: str, a, b):
    """|a - b| of one trim quantity (floats or arrays); the heading psi_rad wrapped to
    (-pi, pi] first, so 359.9 deg and 0.1 deg are 0.2 deg apart."""
    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    return np.abs(wrap_angle(d) if quantity == "psi_rad" else d)


def methods_for(fidelity: str) -> list[tuple[str, str]]:
    inhouse = [("inhouse", "root"), ("inhouse", "batched"), ("inhouse", "slsqp")]
    return inhouse + [("jsbsim", "jsbsim"), ("jsbsim", "root")]


def crosscheck_specs(n: int, seed: int, *, envelope: SamplingConfig | None = None,
                     turn_rate_range_degps: tuple[float, float] | None = None):
    """n specs: the paper's envelope, uniform heading, lateral modes alternating; with
    ``turn_rate_range_degps`` coordinated turns at rates in that range instead."""
    cfg = envelope or SamplingConfig(track_mode="uniform")
    if turn_rate_range_degps is not None:
        cfg = replace(cfg, lateral="coordinated", turn_rate_range_degps=tuple(turn_rate_range_degps))
        return sample_specs(cfg, seed, range(n))
    specs = sample_specs(cfg, seed, range(n))
    return [replace(s, lateral="crab" if i % 2 else "sideslip") for i, s in enumerate(specs)]


def run(n: int, seed: int, fidelity: str = "paper", aircraft: str = "maraal",
        turn_rate_range_degps: tuple[float, float] | None = None) -> dict:
    specs = crosscheck_specs(n, seed, turn_rate_range_degps=turn_rate_range_degps)
    results: dict[str, list] = {}
    timing: dict[str, float] = {}
    for backend, method in methods_for(fidelity):
        fid = "paper" if backend == "inhouse" else fidelity
        solver = make_solver(backend=backend, fidelity=fid, aircraft=aircraft, method=method)
        t0 = time.perf_counter()
        results[f"{backend}-{method}"] = solver.solve_many(specs)
        timing[f"{backend}-{method}"] = (time.perf_counter() - t0) / n
    ref_key = "-".join(REFERENCE)
    ref = results[ref_key]
    report = {"samples": n, "seed": seed, "fidelity": fidelity, "aircraft": aircraft,
              "reference": ref_key, "tolerance": TOLERANCE, "methods": {}}
    for key, res in results.items():
        conv = np.array([r.converged for r in res])
        entry = {"converged_fraction": float(conv.mean()),
                 "time_per_trim_ms": 1e3 * timing[key]}
        if key != ref_key:
            rc = np.array([r.converged for r in ref])
            both = conv & rc
            entry["verdict_agreement"] = float(np.mean(conv == rc))
            diffs = {}
            for qname in QUANTITIES:
                d = abs_difference(qname, [getattr(a, qname) for a in res],
                                   [getattr(b, qname) for b in ref])[both]
                diffs[qname] = {"max": float(d.max()) if d.size else math.nan,
                                "p99": float(np.percentile(d, 99)) if d.size else math.nan}
            entry["abs_diff"] = diffs
            entry["n_both_converged"] = int(both.sum())
            entry["within_tolerance"] = bool(
                all(diffs[q]["max"] <= TOLERANCE[q] for q in QUANTITIES if not math.isnan(diffs[q]["max"]))
                and entry["verdict_agreement"] >= VERDICT_AGREEMENT_MIN)
            entry["disagreements"] = [
                {"index": i, "airspeed_mps": s.airspeed_mps, "altitude_m": s.altitude_m,
                 "gamma_deg": math.degrees(s.gamma_air_rad if s.turning else s.gamma_rad),
                 "track_deg": math.degrees(s.heading_rad if s.turning else s.track_rad),
                 "turn_rate_degps": math.degrees(s.turn_rate_radps),
                 "wind_ned_mps": list(s.wind_ned_mps), "lateral": s.lateral,
                 "this": {"converged": a.converged, "reason": a.fail_reason},
                 "reference": {"converged": b.converged, "reason": b.fail_reason}}
                for i, (s, a, b) in enumerate(zip(specs, res, ref, strict=True))
                if a.converged != b.converged]
        report["methods"][key] = entry
    # why the reference fails, for the envelope's edge
    reasons: dict[str, int] = {}
    for r in ref:
        if not r.converged:
            k = (r.fail_reason or "unknown").split(" (")[0]
            reasons[k] = reasons.get(k, 0) + 1
    report["reference_fail_reasons"] = reasons
    return report


def to_markdown(rep: dict) -> str:
    lines = [f"# Trim cross-check: {rep['aircraft']}, {rep['fidelity']} level, {rep['samples']} specs, "
             f"seed {rep['seed']}",
             "", f"Reference: `{rep['reference']}`. Differences over specs where both converged; "
             "angles in rad.", "",
             "| method | converged | same verdict | time/trim [ms] | "
             + " | ".join(f"{q} max / p99" for q in QUANTITIES) + " | within tol. |",
             "|---" * (5 + len(QUANTITIES)) + "|"]
    for key, e in rep["methods"].items():
        if "abs_diff" in e:
            cells = " | ".join(f"{e['abs_diff'][q]['max']:.1e} / {e['abs_diff'][q]['p99']:.1e}"
                               for q in QUANTITIES)
            lines.append(f"| {key} | {e['converged_fraction']:.4f} | {e['verdict_agreement']:.4f} | "
                         f"{e['time_per_trim_ms']:.2f} | {cells} | "
                         f"{'yes' if e['within_tolerance'] else 'no'} |")
        else:
            lines.append(f"| {key} (reference) | {e['converged_fraction']:.4f} | - | "
                         f"{e['time_per_trim_ms']:.2f} | "
                         + " | ".join("-" for _ in QUANTITIES) + " | - |")
    lines += ["", "Tolerances (paper level): " + ", ".join(f"{q} {t:g}" for q, t in rep["tolerance"].items()),
              "", "Reference failures by reason: "
              + (", ".join(f"{k}: {v}" for k, v in rep["reference_fail_reasons"].items()) or "none"),
              "", "## Verdict disagreements", ""]
    for key, e in rep["methods"].items():
        for d in e.get("disagreements", []):
            lines.append(f"- {key}, spec {d['index']} (V {d['airspeed_mps']:.2f} m/s, "
                         f"h {d['altitude_m']:.0f} m, "
                         f"gamma {d['gamma_deg']:.2f} deg, heading {d['track_deg']:.1f} deg, "
                         f"wind {np.round(d['wind_ned_mps'], 2).tolist()} m/s, "
                         f"{d['lateral']}): this {d['this']['converged']} ({d['this']['reason']}), "
                         f"reference {d['reference']['converged']} ({d['reference']['reason']})")
    return "\n".join(lines) + "\n"


@command("crosscheck_trims")
def main(argv: list[str] | None = None) -> int:
    ap = Parser(prog="crosscheck_trims", description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=500, help="number of random specs (default 500)")
    ap.add_argument("--seed", type=int, default=0, help="sampling seed (default 0)")
    ap.add_argument("--fidelity", choices=FIDELITIES[::-1], default="paper",   # (paper first)
                    help="JSBSim level compared with the in-house model (default paper)")
    ap.add_argument("--out", default=None,
                    help="output folder (default reports/crosscheck_<fidelity>_s<seed>)")
    ap.add_argument("--turn-rate-range", type=float, nargs=2, default=None, metavar=("LO", "HI"),
                    help="cross-check coordinated turns at rates ~ U[LO, HI] deg/s instead (the flight-path "
                         "angle air-relative, the track the heading) (default: straight trims)")
    args = ap.parse_args(argv)
    if args.samples <= 0:
        print("crosscheck_trims: error: --samples must be > 0", file=sys.stderr)
        return 2
    out = Path(args.out or f"reports/crosscheck_{args.fidelity}_s{args.seed}")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f"crosscheck_trims: error: cannot write {out}: {exc.strerror}", file=sys.stderr)
        return 2
    try:
        rep = run(args.samples, args.seed, args.fidelity, turn_rate_range_degps=args.turn_rate_range)
    except ValueError as exc:
        print(f"crosscheck_trims: error: {exc}", file=sys.stderr)
        return 2
    atomic_write_text(out / "crosscheck.json", json.dumps(rep, indent=2))
    md = to_markdown(rep)
    atomic_write_text(out / "crosscheck.md", md)
    print(md)
    print(f"written: {out / 'crosscheck.json'}, {out / 'crosscheck.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
