"""``simulate_flight.py`` / ``wf-simulate-flight``: fly missions on JSBSim and log them.

    python scripts/simulate_flight.py --wind 3 -4 0.3 --turbulence light --out runs/f.parquet
    python scripts/simulate_flight.py --flights 40 --workers 2 --wind-random 10 1 \\
        --rotate-mission --turbulence light --out data/flights/

    python scripts/simulate_flight.py --flights 1000 --runner dask --dask-address tcp://HOST:8786 \
        --wind-random 10 1 --rotate-mission --turbulence light --out data/flights/

One flight: ``--out`` is a .parquet file. ``--flights N`` (N > 1): ``--out`` is a folder
that receives ``flight_00000.parquet`` ...; flight k depends only on ``--seed`` and k, so
the files are the same for any ``--workers`` and ``--runner`` (the factory's runners:
local processes, or Dask). Every log is written here, atomically, as it comes back.
Exit codes: 0 done; 1 a flight failed in a worker, or workers kept dying (the flights
written so far are complete); 2 bad input, an unreachable Dask scheduler included (one
line, nothing written; an existing output is not touched without ``--overwrite``);
130 interrupted.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from ..cliargs import Parser, add_runner_arguments, command, error_line, positive_float, positive_int
from ..errors import BuildFailed, InputError
from ..runner import check_dask_address, make_runner
from . import log as flog
from . import turbulence as turb
from .autopilot import LONGITUDINAL_MODES
from .fleet import MP_CONTEXT, Randomize, check_randomize, flight_config, flight_path, fly_to, still_to_fly
from .mission import resolve_mission
from .simulate import FIDELITIES, FlightConfig, FlightFailed


def build_parser() -> Parser:
    p = Parser(prog="simulate_flight",
               description="Fly missions on JSBSim with an autopilot, a steady 3-D wind "
               "and Dryden turbulence; write flight logs (Parquet).")
    p.add_argument("--aircraft", default="maraal", help="aircraft name or path (default maraal)")
    p.add_argument("--fidelity", choices=FIDELITIES, default="full",
                   help="full (default) or the paper-equivalent level")
    p.add_argument("--mission", default="default",
                   help="'default', 'loiter' (one orbit for the duration), 'survey' (20-s legs, "
                        "180-deg turns) or a mission TOML file")
    p.add_argument("--wind", nargs=3, type=float, default=(0.0, 0.0, 0.0), metavar=("N", "E", "D"),
                   help="steady wind NED, direction the air moves [m/s] (default 0 0 0)")
    p.add_argument("--wind-random", nargs=2, type=float, metavar=("H_MAX", "V_MAX"), default=None,
                   help="per flight: horizontal wind ~ U[0, H_MAX] from a uniform direction, "
                        "vertical ~ U[-V_MAX, V_MAX] [m/s] (replaces --wind)")
    p.add_argument("--rotate-mission", action="store_true",
                   help="per flight: turn every track by a uniform angle")
    p.add_argument("--turbulence", choices=turb.LEVELS, default="none",
                   help="MIL-F-8785C level (default none)")
    p.add_argument("--turbulence-model", choices=turb.MODELS, default="milspec", help="JSBSim Dryden model")
    p.add_argument("--duration", type=positive_float, default=None,
                   help="seconds to fly (default: the mission's; legs repeat)")
    p.add_argument("--rate-hz", type=positive_float, default=50.0, help="log rate [Hz] (default 50)")
    p.add_argument("--seed", type=int, default=0, help="run seed (default 0)")
    p.add_argument("--noise", default="none", help="sensor noise profile (default none)")
    p.add_argument("--longitudinal", choices=LONGITUDINAL_MODES, default="tecs",
                   help="TECS (default) or classic loops")
    p.add_argument("--flights", type=positive_int, default=1, help="number of flights (default 1)")
    p.add_argument("--first-flight", type=int, default=0,
                   help="index of the first flight (default 0): flights K..K+N-1, each depending only on "
                        "--seed and its index")
    p.add_argument("--workers", type=positive_int, default=1,
                   help="worker processes, one simulator each (default 1: this process); with --dask-address "
                        "the cluster's workers are used instead")
    add_runner_arguments(p, work="flights", verb="fly")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--out", default=None, help="output .parquet (one flight) or folder (several)")
    p.add_argument("--overwrite", action="store_true", help="replace existing output files")
    p.add_argument("--resume", action="store_true",
                   help="fly only the flights whose file is not under --out yet (a file there must be that "
                        "flight of this run, else one line and exit 2)")
    p.add_argument("--schema", action="store_true", help="print the log's columns and exit")
    return p


@command("simulate_flight")
def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.schema:
        print(flog.schema_doc())
        return 0
    if args.out is None:
        parser.error("--out is required")
    if args.resume and args.overwrite:
        parser.error("--resume and --overwrite exclude each other")
    if args.wind_random is not None and min(args.wind_random) < 0:
        parser.error("--wind-random: H_MAX and V_MAX must be >= 0")
    out = Path(args.out)
    try:
        mission = resolve_mission(args.mission)
        base = FlightConfig(aircraft=args.aircraft, fidelity=args.fidelity, mission=mission,
                            wind_ned_mps=tuple(args.wind), turbulence=args.turbulence,
                            turbulence_model=args.turbulence_model, duration_s=args.duration,
                            rate_hz=args.rate_hz, noise=args.noise, seed=args.seed,
                            longitudinal=args.longitudinal)
        rnd = Randomize(wind_h_max_mps=args.wind_random[0] if args.wind_random else None,
                        wind_v_max_mps=args.wind_random[1] if args.wind_random else 0.0,
                        rotate_mission=args.rotate_mission)
        check_randomize(base, rnd)
        if args.first_flight < 0:
            parser.error("--first-flight must be >= 0")
        configs = [flight_config(base, k, rnd)
                   for k in range(args.first_flight, args.first_flight + args.flights)]
        if args.flights == 1:
            if out.suffix != ".parquet":
                parser.error(f"--out {out}: one flight is written to a .parquet file")
            if out.exists() and not (args.overwrite or args.resume):
                parser.error(f"--out {out} exists (use --overwrite to replace it)")
        else:
            if out.suffix == ".parquet" or out.is_file():
                parser.error(f"--out {out}: several flights need a folder")
            clash = [flight_path(out, c.flight_id) for c in configs if flight_path(out, c.flight_id).exists()]
            if clash and not (args.overwrite or args.resume):
                parser.error(f"--out {out} already holds {len(clash)} of these flights "
                             "(use --resume or --overwrite)")
        if args.dask_address is not None:
            if args.runner != "dask":
                parser.error("--dask-address: needs --runner dask")
            try:
                check_dask_address(args.dask_address)
            except ValueError as e:
                parser.error(f"--dask-address: {e}")
        paths = {c.flight_id: out if args.flights == 1 else flight_path(out, c.flight_id) for c in configs}
        n_all = len(configs)
        if args.resume:
            configs = still_to_fly(configs, paths)  # FlightError (exit 2) for a file of another run
            if not configs:
                print(f"all {n_all} flight(s) are already in {out}: nothing to fly")
                return 0
        runner = None
        if args.runner == "dask" or (args.workers > 1 and len(configs) > 1):
            runner = make_runner(args.runner, workers=min(args.workers, len(configs)), mp_context=MP_CONTEXT,
                                 dask_address=args.dask_address, dask_timeout_s=args.dask_timeout_s)
        t0 = time.perf_counter()
        try:
            if runner is not None:
                runner.open()  # InputError (an unreachable scheduler): still nothing written
            out.parent.mkdir(parents=True, exist_ok=True)
            if args.flights > 1:
                out.mkdir(exist_ok=True)
            fleet = fly_to(configs, paths, runner=runner, progress=not args.no_progress and args.flights > 1)
        finally:
            if runner is not None:
                runner.close()
        wall = time.perf_counter() - t0
    except InputError as exc:  # e.g. the Dask scheduler cannot be reached, or has no workers
        sys.stderr.write(f"simulate_flight: error: {error_line(exc)}\n")
        return 2
    except FlightFailed as exc:  # flown in this process: exit 1, as BuildFailed from a worker
        sys.stderr.write(f"simulate_flight: error: {' '.join(str(exc).split())} "
                         f"(the flights written so far are complete)\n")
        return 1
    except ValueError as exc:  # bad input found by a library (every InputError is caught above)
        sys.stderr.write(f"simulate_flight: error: {' '.join(str(exc).split())}\n")
        return 2
    except BuildFailed as exc:  # a flight raised in a worker, or workers kept dying
        sys.stderr.write(f"simulate_flight: error: {' '.join(str(exc).split())} "
                         f"(the flights written so far are complete)\n")
        return 1
    except KeyboardInterrupt:
        sys.stderr.write("simulate_flight: interrupted (the flights written so far are complete)\n")
        return 130
    flown = sum(c.flown_mission().duration_s for c in configs)
    again = f", {fleet.restarts} flown again after a lost worker" if fleet.restarts else ""
    kept = f" ({n_all - len(configs)} already there, kept)" if len(configs) < n_all else ""
    print(f"{len(fleet.paths)} flight(s){kept}, {flown:.0f} s flown in {wall:.1f} s wall "
          f"({flown / wall:.0f}x real time, {fleet.where}{again}) -> {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
