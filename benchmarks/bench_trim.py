"""Trim benchmark: trims/s on one core for every method, measured side by side on the
same specs, and JSBSim's methods as a ratio to a bare loop of JSBSim's own
do_simple_trim (the library's own speed: IC ground velocity, wind in the gusts, trim).

    python benchmarks/bench_trim.py [--n 300] [--n-batched 20000] [--fidelity both|full|paper]
        [--randomise aircraft/maraal/randomise.toml] [--batch 150] [--repeat 1] [--clock wall|cpu]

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

Measured (issue 23, 2 cores shared by ~8 jobs, load average 6-9, so CPU time: ``--n 300
--fidelity full --randomise aircraft/maraal/randomise.toml --repeat 3 --clock cpu``), the
full-level root-finder against its reference: sideslip 12.7x plain mode 1, crab 12.0x plain
mode 5, mixed 12.3x the alternating loop, 3.0 evaluations a trim; randomised airframes 6.5x
plain mode 1 on the same specs, 2.06 iterations a trim. The same command on the code before
issue 23 (80b53db): 3.2x, 7.0x, 4.5x, 4.4 evaluations; randomised 1.7x, 12.4 iterations. At
the factory's batch (``--batch 25``): sideslip 8.2x, crab 8.0x, mixed 8.8x (the batched warm
start's ~5 ms a solve_many call). Wall-clock runs on that machine scatter by 2x.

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
import math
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

#: every timed loop runs this many times, the fastest kept (`--repeat`: on a shared machine)
REPEAT = 1
#: the clock of every timing (`--clock`): wall time, or this process's CPU time (on a machine
#: whose other jobs take turns on the cores, the time the loops themselves ran)
CLOCK = time.perf_counter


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


def _trim_loop(specs, model, mode_of, fdm=None, reps=None):
    """(seconds, trims JSBSim reported as done) of JSBSim's own trim, mode ``mode_of(spec)``
    (on ``fdm``, else a new FDM of ``model``); a spec's airframe parameters (`TrimSpec.params`,
    SI as declared) written before its IC, as a user would set them."""
    fdm = open_fdm(model) if fdm is None else fdm
    best = None
    for _ in range(REPEAT if reps is None else reps):
        ok = 0
        t0 = CLOCK()
        for s in specs:
            for path, value in s.params:
                prop = P.parameter(path)
                fdm[prop.name] = value / prop.to_si
            _set_ic(fdm, s)
            try:
                fdm[P.trim_mode.name] = mode_of(s)
                ok += 1
            except RuntimeError:
                pass
        dt = CLOCK() - t0
        best = dt if best is None else min(best, dt)
    return best, ok


def rate(solver, specs, reps=None):
    """(trims/s, converged fraction) of ``solver.solve_many(specs)``, the fastest of REPEAT runs."""
    best = None
    for _ in range(REPEAT if reps is None else reps):
        t0 = CLOCK()
        res = solver.solve_many(specs)
        dt = CLOCK() - t0
        best = dt if best is None else min(best, dt)
    return len(specs) / best, sum(r.converged for r in res) / len(specs)


#: specs per solve_many call of the side-by-side timings (`--batch`): 150, the sideslip (and the
#: crab) specs of the default --n 300 in one call, as issues 15-22 measured; the factory's
#: batch is 25 (the root-finder's batched warm start costs ~5 ms CPU a call, ~190 us a trim
#: at 25 specs, ~55 at 250)
DEFAULT_BATCH = 150
BATCH = DEFAULT_BATCH


def side_by_side(specs, model, mode_of, solvers, chunk=None):
    """The reference loop (`_trim_loop`, mode ``mode_of(spec)``) and each solver timed in turn on
    the same chunks of ``chunk`` specs (default BATCH, the solve_many batch), REPEAT rounds
    over all the chunks, each chunk's and method's fastest round, summed: on a shared machine
    the load then weighs on the reference and the solvers alike. The rounds, not back-to-back
    repeats: this machine's CPU time for the same trims flips between two rates for seconds
    at a time (150 sideslip specs solved 30 times in one process: 1,524-2,240 and 2,850-3,359
    trims/s, no page faults or context switches between them), and five back-to-back repeats
    of a 0.05 s solve could all fall in the slow state while the reference's 0.7 s chunks
    average over it (sideslip 7.97x-18.1x over identical runs). Returns [(trims/s, converged
    fraction)] for the reference, then the solvers."""
    chunk = chunk or BATCH
    fdm = open_fdm(model)
    parts = [specs[c0:c0 + chunk] for c0 in range(0, len(specs), chunk)]
    best = [[math.inf] * (1 + len(solvers)) for _ in parts]
    ok = [[0] * (1 + len(solvers)) for _ in parts]
    for _ in range(REPEAT):
        for p, part in enumerate(parts):
            dt, ok[p][0] = _trim_loop(part, model, mode_of, fdm, reps=1)
            best[p][0] = min(best[p][0], dt)
            for k, solver in enumerate(solvers, start=1):
                r = rate(solver, part, reps=1)
                best[p][k] = min(best[p][k], len(part) / r[0])
                ok[p][k] = round(r[1] * len(part))
    seconds = [sum(b[k] for b in best) for k in range(1 + len(solvers))]
    done = [sum(o[k] for o in ok) for k in range(1 + len(solvers))]
    return [(len(specs) / t, n / len(specs)) for t, n in zip(seconds, done, strict=True)]


def randomised_line(path, sides, n):
    """JSBSim root-finder against the plain mode-1 loop on the same randomised sideslip specs
    (sample i's airframe: `RandomiseSpec.draw(0, i)`, as a build with seed 0 draws them)."""
    from dataclasses import replace

    from wind_factory.model.airframe import load_airframe
    from wind_factory.randomise.spec import load_randomise
    rs = load_randomise(path, load_airframe("maraal", fidelity="full"))
    specs = [replace(s, params=rs.draw(0, i)) for i, s in enumerate(sides[:n])]
    solver = make_solver(backend="jsbsim", fidelity="full", method="root")
    ref, r = side_by_side(specs, "maraal", lambda s: 1, [solver])
    res = solver.solve_many(specs)
    c = solver._counts
    print(f"-- JSBSim, full level, randomised airframes ({path}), {len(specs)} sideslip specs")
    print(f"{'plain mode 1, randomised':24s} {ref[0]:10.0f} {ref[1]:10.3f}   (the reference)")
    print(f"{'jsbsim-root, randomised':24s} {r[0]:10.0f} {r[1]:10.3f}   {r[0] / ref[0]:5.2f}x"
          "   target >= 5x, "
          f"<= 4 iterations a trim: {sum(x.iterations for x in res) / len(res):.2f} "
          f"({c['evaluations'] / max(c['trims'], 1):.1f} evaluations, "
          f"{c['fd_jacobians'] / max(c['trims'], 1):.2f} FD Jacobians a trim)")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=300)
    ap.add_argument("--n-batched", type=int, default=20000)
    ap.add_argument("--fidelity", default="both", choices=("both", "paper", "full"))
    ap.add_argument("--randomise", metavar="FILE", default=None,
                    help="also the full level on sideslip specs with randomised airframes (a randomise "
                         "file, e.g. aircraft/maraal/randomise.toml)")
    ap.add_argument("--batch", type=int, default=DEFAULT_BATCH,
                    help=f"specs per solve_many call in the JSBSim timings (default {DEFAULT_BATCH}; the "
                         "factory's is 25)")
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                    help="time with the wall clock (default) or this process's CPU time (a shared machine)")
    ap.add_argument("--repeat", "--reps", type=int, default=1,
                    help="run every timed loop this many times and keep the fastest (default 1)")
    ap.add_argument("--cpu", dest="clock", action="store_const", const="cpu", help="the same as --clock cpu")
    ap.add_argument("--aircraft", default=None,
                    help="an airframe with engine states (pa28, c172x): engine_airframe_bench only")
    args = ap.parse_args()
    global REPEAT, CLOCK, BATCH
    REPEAT = max(1, args.repeat)
    BATCH = max(1, args.batch)
    CLOCK = time.process_time if args.clock == "cpu" else time.perf_counter
    print(f"(clock: {args.clock}{', the fastest of %d runs' % REPEAT if REPEAT > 1 else ''})")
    if args.aircraft is not None:
        engine_airframe_bench(args.aircraft, args.n, REPEAT, clock=CLOCK)
        return
    specs = crosscheck_specs(args.n, seed=1)
    print(f"{'method':24s} {'trims/s':>10s} {'converged':>10s}")
    batched = make_solver(backend="inhouse", method="batched")
    bspecs = crosscheck_specs(args.n_batched, seed=1)
    batched.solve_table(bspecs[:200])   # warm: both rates below without first-call costs
    r_batched = rate(batched, bspecs)
    print(f"{'inhouse-batched':24s} {r_batched[0]:10.0f} {r_batched[1]:10.3f}   (a TrimResult per trim)")
    dt = math.inf
    for _ in range(REPEAT):   # the fastest of REPEAT runs, as `rate`
        t0 = CLOCK()
        table = batched.solve_table(bspecs)
        dt = min(dt, CLOCK() - t0)
    r_table = len(bspecs) / dt, float(table.converged.mean())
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
        solvers = [make_solver(backend="jsbsim", fidelity=fidelity, method=m) for m in ("jsbsim", "root")]
        refs, got = {}, {}
        for what, sp, mode_of in (("sideslip", sides, lambda s: 1), ("crab", crabs, lambda s: 5),
                                  ("mixed", specs, lambda s: 1 if s.lateral == "sideslip" else 5)):
            refs[what], *got[what] = side_by_side(sp, model, mode_of, solvers)
        print(f"-- JSBSim, {fidelity} level: references (JSBSim's own do_simple_trim, bare loops), each "
              f"timed side by side with the methods below on the same chunks of {BATCH} specs")
        print(f"{'plain mode 1, sideslip':24s} {refs['sideslip'][0]:10.0f} {refs['sideslip'][1]:10.3f}"
              f"   (the goals' reference)")
        print(f"{'plain mode 5, crab':24s} {refs['crab'][0]:10.0f} {refs['crab'][1]:10.3f}"
              f"   (closest JSBSim mode to a crab: turn, phi = 0)")
        print(f"{'alternating 1/5, mixed':24s} {refs['mixed'][0]:10.0f} {refs['mixed'][1]:10.3f}"
              f"   (issues 15-22's bare loop)")
        print(f"{'':24s} {'sideslip':>17s} {'crab':>17s} {'mixed':>17s}   ratio to its reference")
        for k, (method, solver) in enumerate(zip(("jsbsim", "root"), solvers, strict=True)):
            cells, ratios = [], []
            for what in ("sideslip", "crab", "mixed"):
                r = got[what][k]
                cells.append(f"{r[0]:7.0f}/s {r[1]:6.3f}c")
                ratios.append(f"{r[0] / refs[what][0]:5.2f}x")
            extra = ""
            if method == "root":
                c = solver._counts
                extra = (f"   target >= 10x plain mode 1 ({c['evaluations'] / max(c['trims'], 1):.1f} "
                         f"evaluations and {c['fd_jacobians'] / max(c['trims'], 1):.2f} FD Jacobians a trim)")
            print(f"{'jsbsim-' + method:24s} " + " ".join(f"{x:>17s}" for x in cells)
                  + "   " + " ".join(ratios) + extra)
    if args.randomise:
        randomised_line(args.randomise, sides, args.n)



# -- airframes whose engines have a state of their own (issue 23) -------------------------
def engine_airframe_bench(aircraft: str, n: int, reps: int = 3, clock=time.perf_counter) -> None:
    """Sideslip specs from the airframe's own envelope (what ``scripts/build_dataset.py
    --aircraft NAME`` samples, seed 0): the plain mode-1 loop (as `plain_trim_loop`), the
    same loop with the engines started (``propulsion/set-running = -1`` after the IC: without
    it JSBSim's trim fails on every spec of a piston airframe, faster than it trims), and the
    root-finder's ``solve_many``, side by side, best of ``reps`` runs each, timed by ``clock``
    (``--cpu``: process time, steadier on a shared machine); the ratios to both loops, the
    evaluations and forward-difference Jacobians a trim (`JSBSimSolver._counts`; the level
    polar and its Jacobians are built before the timing).

    Measured (issue 23, fourth push; 2 cores shared, load ~3-4, ``--n 200 --repeat 5 --clock
    cpu``, two rounds, main 27ed192 then this tree back to back): c172x main 2.79x / 3.04x the
    plain loop (140 / 163 trims/s against 390 / 496) -> 2.66x / 3.02x (221 / 148 against
    589 / 446), 3.15x / 4.09x -> 3.25x / 3.18x the engines-run one; pa28 3.57x / 3.77x ->
    4.04x / 3.92x (4.97x / 4.85x -> 5.23x / 5.14x); 7.7 (c172x) and 9.0 (pa28, 0.17 forward-
    difference Jacobians) evaluations a trim, unchanged. The plain loop itself moves by
    ~50 % between rounds on this machine, more than this push's cuts (the Newton's algebra,
    a few per cent; rows identical bit for bit), so c172x sits at ~3x, within the noise.
    Where a c172x trim's time goes (the same tree, quiet repeated-call costs): per
    evaluation run_ic ~28-33 us, GetSteadyState ~24-30, a frozen pass ~15 (~3 a step), the
    IC and command writes ~20 us of Python, the settling test ~13; fixed a trim: the
    canonical IC load ~37 us, the final start ~61 and steady state ~64, and Python before
    the first evaluation: `SpecArrays.from_specs` 44 us and `equations.bounds` 15 (in
    `JSBSimSolver._solve_root`), the guess's density 30 (US76 on 0-d numpy arrays),
    `envelope.polar_guess` 21, the first step's Jacobian ~27.
    Third push (main 3a81419 -> its tree): pa28 2.58-3.11x -> 3.58-3.69x the plain loop,
    c172x 1.86-2.04x -> 2.28-2.38x.
    c172x's floor then (third push, before `jsbsim.outputs`): its JSBSim calls alone (per
    trim 7.7 run_ic, 34 passes, 7.7 + 2 GetSteadyState, a canonical IC load, 2 resets) cost
    ~0.85 ms at their repeated-call costs (run_ic 27 us, of which its <output> elements'
    re-initialisation ~19 us; run 10.5; GetSteadyState 26; the IC load 32), ~5x the plain
    loop's time a trim (4.3 ms at 230/s) with no Python at all; timed in the trim's own
    sequence those calls were ~55 % of a trim, Python (the evaluations' writes and settling
    tests, the Newton algebra, the guess and the verification's reads) ~45 % (a perf
    profile: _jsbsim.so + libm ~50 %, libpython + numpy ~43 %)."""
    from wind_factory.factory.config import BuildConfig
    from wind_factory.factory.sampling import sample_specs

    plan = BuildConfig(aircraft=aircraft, samples=n).resolve()
    specs = sample_specs(plan.sampling, 0, range(n))
    solver = make_solver(backend="jsbsim", aircraft=aircraft, method="root")
    solver.solve(_mid_level_spec(solver))   # the level polar and its Jacobians, built once
    best = {"plain": 0.0, "running": 0.0, "root": 0.0}
    done = {}
    for _ in range(reps):
        for what in ("plain", "running"):
            dt, done[what] = _engine_trim_loop(specs, aircraft, what == "running", clock)
            best[what] = max(best[what], n / dt)
        c0 = dict(solver._counts)
        t0 = clock()
        res = solver.solve_many(specs)
        best["root"] = max(best["root"], n / (clock() - t0))
        done["root"] = sum(r.converged for r in res)
        counts = {k: solver._counts[k] - c0[k] for k in c0}
    print(f"-- {aircraft}: {n} sideslip specs of its own envelope, best of {reps} "
          f"({'CPU' if clock is time.process_time else 'wall'} time)")
    print(f"{'method':28s} {'trims/s':>10s} {'done':>10s}")
    print(f"{'plain mode 1':28s} {best['plain']:10.0f} {done['plain'] / n:10.3f}   (as plain_trim_loop)")
    print(f"{'plain mode 1, engines run':28s} {best['running']:10.0f} {done['running'] / n:10.3f}"
          f"   (propulsion/set-running = -1)")
    print(f"{'jsbsim-root':28s} {best['root']:10.0f} {done['root'] / n:10.3f}   "
          f"{best['root'] / best['plain']:.2f}x plain, {best['root'] / best['running']:.2f}x engines run"
          f"   target >= 3x plain mode 1 ({counts['evaluations'] / n:.1f} evaluations and "
          f"{counts['fd_jacobians'] / n:.2f} FD Jacobians a trim)")


def _mid_level_spec(solver):
    """A level spec at the middle of the solver's level polar (built by this call)."""
    from wind_factory.trim.envelope import level_spec
    band = solver.level_polar().band_mps
    return level_spec(0.5 * (band[0] + band[1]))


def _engine_trim_loop(specs, model, running, clock):
    """`plain_trim_loop` in mode 1 timed by ``clock``, with the engines started after the IC
    where ``running``: (seconds, trims JSBSim reported as done)."""
    fdm = open_fdm(model)
    ok = 0
    t0 = clock()
    for s in specs:
        _set_ic(fdm, s)
        if running:
            fdm[P.set_running.name] = -1
        try:
            fdm[P.trim_mode.name] = 1
            ok += 1
        except RuntimeError:
            pass
    return clock() - t0, ok


if __name__ == "__main__":
    main()
