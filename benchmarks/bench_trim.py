"""Trim benchmark: trims/s on one core for every method, measured side by side on the
same specs, and JSBSim's methods as a ratio to a bare loop of JSBSim's own
do_simple_trim (the library's own speed: IC ground velocity, wind in the gusts, trim).

    python benchmarks/bench_trim.py [--n 300] [--n-batched 20000] [--fidelity both|full|paper]

Targets (issues 15, 23): in-house batched >= 100,000 trims/s per core; in-house single-spec
root-finder >= 1,000 trims/s; JSBSim root-finder >= 10x the plain mode-1 loop on sideslip
specs at the full level (the default build's; issue 15's was 5x the alternating loop).
Also printed: the JSBSim root-finder's evaluations per trim (run_ic + one
frozen pass each) and finite-difference Jacobians.

In-house batched (issue 23): two lines, the TrimResult objects (`solve_many`) and the
columns (`solve_table`, a `TrimTable`; the factory's in-house rows come from it). On
crosscheck_specs(20000, seed=1), process time (2 shared cores at load ~5: wall rates were
half these and unsteady), best of 5, three rounds: solve_table 6.9-7.2 us a trim
(139,000-146,000/s), solve_many 11.0-11.2 us (89,000-91,000/s); before this issue
solve_many 12.5-13.4 us (75,000-80,000/s). The Newton (2.7 iterations, 5.25 residual rows a
trim) ~5.3 us of it: residual ~1.6, analytic Jacobian ~1.5, LAPACK solves ~0.95, bookkeeping
~1.2; specs to arrays ~0.45, columns and fail reasons ~0.45, TrimResults ~4 more (since
then the residual's gravity shares its rotation's trig and TrimResults are made positionally).

Measured (issue 15, 2 shared cores, another job on the second): full level root 942-1006/s
= 5.46-5.79x the bare loop (172-176/s), paper level 1022-1064/s = 7.8-8.2x; in-house root
1511-1601/s; in-house batched 57,000-63,000/s (target missed). Before: 129/s = 0.71x.

References, per lateral mode (issue 23), measured in the same run on the same specs:
- sideslip specs: a plain ``simulation/do_simple_trim = 1`` loop (`plain_trim_loop`, mode 1,
  full trim, as a user would write it: IC ground velocity, wind in the gusts, trim). This is
  the reference the issue's goals are against.
- crab specs: JSBSim has no crab trim; the closest is mode 5 (turn) with ``ic/phi`` = 0,
  which gives beta = 0 and wings level (docs/jsbsim-behaviour.md), the mode the 'jsbsim'
  method uses for crab specs: a plain mode-5 loop on the crab specs.
- both together: the alternating mode-1 / mode-5 loop on the mixed specs (`bare_jsbsim_loop`,
  the reference of issues 15-22).
Every JSBSim method is timed on the sideslip specs, on the crab specs and on the mixed
specs, and its ratio to each reference is printed beside it.
"""

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from wind_factory.jsbsim.fdmexec import open_fdm  # noqa: E402
from wind_factory.jsbsim.properties import P  # noqa: E402
from wind_factory.jsbsim.units import FT_TO_M  # noqa: E402
from wind_factory.model.frames import ground_velocity_ned  # noqa: E402
from wind_factory.trim import FIDELITIES, make_solver  # noqa: E402
from wind_factory.trim.crosscheck import crosscheck_specs  # noqa: E402


def _set_ic(fdm, s) -> None:
    G, _ = ground_velocity_ned(s.airspeed_mps, s.gamma_rad, s.track_rad, s.wind)
    fdm[P.ic_h.name] = s.altitude_m / FT_TO_M
    fdm[P.ic_psi.name] = s.track_rad
    fdm[P.ic_phi.name] = 0.0
    fdm[P.ic_vn.name], fdm[P.ic_ve.name], fdm[P.ic_vd.name] = (G / FT_TO_M).tolist()
    fdm[P.gust_n.name], fdm[P.gust_e.name], fdm[P.gust_d.name] = (s.wind / FT_TO_M).tolist()
    fdm.run_ic()


def plain_trim_loop(specs, model, mode):
    """JSBSim's own trim in one `mode` for every spec, nothing of ours around it but the
    wind set-up: (seconds, trims JSBSim reported as done)."""
    return _trim_loop(specs, model, lambda s: mode)


def bare_jsbsim_loop(specs, model):
    """JSBSim's own trim with nothing of ours around it but the wind set-up: mode 1 on
    sideslip specs, mode 5 (phi = 0) on crab specs, in the specs' order."""
    return _trim_loop(specs, model, lambda s: 1 if s.lateral == "sideslip" else 5)


def _trim_loop(specs, model, mode_of):
    """(seconds, trims JSBSim reported as done) of JSBSim's own trim, mode ``mode_of(spec)``."""
    fdm = open_fdm(model)
    ok = 0
    t0 = time.perf_counter()
    for s in specs:
        _set_ic(fdm, s)
        try:
            fdm[P.trim_mode.name] = mode_of(s)
            ok += 1
        except RuntimeError:
            pass
    return time.perf_counter() - t0, ok


def rate(solver, specs):
    t0 = time.perf_counter()
    res = solver.solve_many(specs)
    dt = time.perf_counter() - t0
    return len(specs) / dt, sum(r.converged for r in res) / len(specs)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=300)
    ap.add_argument("--n-batched", type=int, default=20000)
    ap.add_argument("--fidelity", default="both", choices=("both", "paper", "full"))
    args = ap.parse_args()
    specs = crosscheck_specs(args.n, seed=1)
    print(f"{'method':24s} {'trims/s':>10s} {'converged':>10s}")
    batched = make_solver(backend="inhouse", method="batched")
    bspecs = crosscheck_specs(args.n_batched, seed=1)
    batched.solve_table(bspecs[:200])   # warm: both rates below without first-call costs
    r_batched = rate(batched, bspecs)
    print(f"{'inhouse-batched':24s} {r_batched[0]:10.0f} {r_batched[1]:10.3f}   (a TrimResult per trim)")
    t0 = time.perf_counter()
    table = batched.solve_table(bspecs)
    r_table = len(bspecs) / (time.perf_counter() - t0), float(table.converged.mean())
    print(f"{'inhouse-batched (table)':24s} {r_table[0]:10.0f} {r_table[1]:10.3f}"
          f"   target >= 100000 (columns, `solve_table`)")
    r_root = rate(make_solver(backend="inhouse", method="root"), specs)
    print(f"{'inhouse-root':24s} {r_root[0]:10.0f} {r_root[1]:10.3f}   target >= 1000")
    r_slsqp = rate(make_solver(backend="inhouse", method="slsqp"), specs[: max(20, args.n // 5)])
    print(f"{'inhouse-slsqp':24s} {r_slsqp[0]:10.0f} {r_slsqp[1]:10.3f}")
    sides = [sp for sp in specs if sp.lateral == "sideslip"]
    crabs = [sp for sp in specs if sp.lateral == "crab"]
    for fidelity in (FIDELITIES if args.fidelity == "both" else (args.fidelity,)):
        model = "maraal_paper" if fidelity == "paper" else "maraal"
        refs = {}
        for what, sp, mode in (("sideslip", sides, 1), ("crab", crabs, 5), ("mixed", specs, None)):
            dt, ok = bare_jsbsim_loop(sp, model) if mode is None else plain_trim_loop(sp, model, mode)
            refs[what] = (len(sp) / dt, ok / len(sp))
        print(f"-- JSBSim, {fidelity} level: references (JSBSim's own do_simple_trim, bare loops)")
        print(f"{'plain mode 1, sideslip':24s} {refs['sideslip'][0]:10.0f} {refs['sideslip'][1]:10.3f}"
              f"   (the goals' reference)")
        print(f"{'plain mode 5, crab':24s} {refs['crab'][0]:10.0f} {refs['crab'][1]:10.3f}"
              f"   (closest JSBSim mode to a crab: turn, phi = 0)")
        print(f"{'alternating 1/5, mixed':24s} {refs['mixed'][0]:10.0f} {refs['mixed'][1]:10.3f}"
              f"   (issues 15-22's bare loop)")
        print(f"{'':24s} {'sideslip':>17s} {'crab':>17s} {'mixed':>17s}   ratio to its reference")
        for method in ("jsbsim", "root"):
            solver = make_solver(backend="jsbsim", fidelity=fidelity, method=method)
            cells, ratios = [], []
            for what, sp in (("sideslip", sides), ("crab", crabs), ("mixed", specs)):
                r = rate(solver, sp)
                cells.append(f"{r[0]:7.0f}/s {r[1]:6.3f}c")
                ratios.append(f"{r[0] / refs[what][0]:5.2f}x")
            extra = ""
            if method == "root":
                c = solver._counts
                extra = (f"   target >= 10x plain mode 1 ({c['evaluations'] / max(c['trims'], 1):.1f} "
                         f"evaluations and {c['fd_jacobians'] / max(c['trims'], 1):.2f} FD Jacobians a trim)")
            print(f"{'jsbsim-' + method:24s} " + " ".join(f"{x:>17s}" for x in cells)
                  + "   " + " ".join(ratios) + extra)

if __name__ == "__main__":
    main()
