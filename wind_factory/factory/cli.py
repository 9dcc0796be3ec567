"""``wf-build-dataset`` / ``python scripts/build_dataset.py``: build the trim dataset.

Defaults build the paper's dataset: 25,000 Maraal trims on JSBSim at full fidelity, into
``data/maraal_jsbsim_full_sideslip_s0.parquet``. Exit codes: 0 done, 1 build failed,
2 bad input (one line on stderr, nothing written), 130 / 143 interrupted by SIGINT /
SIGTERM (finished parts kept; rerun with --resume).
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path
from typing import Any, Sequence

from ..cliargs import Parser, add_runner_arguments, command, error_line, positive_float
from ..errors import BuildFailed, InputError
from ..trim import BACKENDS, DEFAULT_FIDELITY, FIDELITIES, LATERAL_MODES
from .aircraft import aircraft_listing
from .build import build_dataset
from .config import (
    DEFAULT_BATCH_SIZE,
    DEFAULT_CHUNK_SIZE,
    DEFAULT_SAMPLES,
    DEFAULT_WORKERS,
    SAMPLING_BASE_ENVELOPE,
    BuildConfig,
    BuildPlan,
    FactoryError,
)
from .parts import parts_dir_for
from .report import DEFAULT_WIND_BIN_MPS
from .sampling import (
    DEFAULT_LATITUDE_DEG,
    DEFAULT_LONGITUDE_DEG,
    TRACK_MODES,
    SamplingConfig,
    load_config_toml,
)

PROG = "wf-build-dataset"


def _pair(name: str, unit: str, default: tuple[float, float]) -> dict[str, Any]:
    return dict(nargs=2, type=float, metavar=("LO", "HI"), default=None,
                help=f"{name} range [{unit}] (default {default[0]:g} {default[1]:g})")


def _add_job_options(p: argparse.ArgumentParser) -> None:
    """What to build and where: size, seed, backend, aircraft, trim mode, output."""
    g = p.add_argument_group("job")
    g.add_argument("--samples", type=int, default=DEFAULT_SAMPLES, metavar="N",
                   help=f"number of trims to sample and solve, > 0 (default {DEFAULT_SAMPLES})")
    g.add_argument("--workers", type=int, default=DEFAULT_WORKERS, metavar="N",
                   help=f"worker processes, one solver each, > 0 (default {DEFAULT_WORKERS}); with "
                        f"--dask-address the cluster's workers are used instead")
    g.add_argument("--seed", type=int, default=0, metavar="S",
                   help="random seed, integer >= 0 (default 0)")
    g.add_argument("--backend", choices=BACKENDS, default="jsbsim",
                   help="trim backend (default jsbsim)")
    g.add_argument("--fidelity", choices=FIDELITIES, default=None,
                   help="model fidelity level (default: " + "; ".join(
                       f"{v} for {k}" for k, v in sorted(DEFAULT_FIDELITY.items(), reverse=True))
                   + ", the only level the in-house model of Eqs. 1-24 has)")
    g.add_argument("--aircraft", default="maraal", metavar="maraal|NAME|PATH|list",
                   help="aircraft: a name under aircraft/ in the repo, else one of JSBSim's bundled "
                        "aircraft, else a path to a JSBSim aircraft XML, its folder or a JSBSim root; "
                        "'list' prints what is available (default maraal). Without sampling options "
                        "an aircraft other than Maraal flies the envelope found by quick trim "
                        "sweeps of it (Maraal: the paper's)")
    g.add_argument("--list-aircraft", action="store_true",
                   help="print the aircraft --aircraft accepts (each checked in JSBSim) and exit")
    g.add_argument("--lateral", choices=LATERAL_MODES, default=None,
                   help="lateral trim mode: sideslip (nose on track, bank free), crab (wings "
                        "level, beta = 0) or coordinated (steady coordinated turns at "
                        "--turn-rate-range: beta = 0, bank free; --gamma-range is then the "
                        "air-relative flight-path angle, --track the heading) (default sideslip)")
    g.add_argument("--method", default=None,
                   help="trim algorithm (default: jsbsim 'root', the root-finder on JSBSim's "
                        "accelerations, or 'jsbsim', JSBSim's own trim; inhouse 'batched', or "
                        "'root', 'slsqp')")
    g.add_argument("--time-limit", type=float, default=None, metavar="SECONDS", dest="time_limit_s",
                   help="per-trim time limit [s] handed to the solver (default none; makes "
                        "results depend on machine speed)")
    g.add_argument("--out", type=Path, default=None, metavar="PATH",
                   help="output Parquet file (default data/<aircraft>_<backend>_<fidelity>_"
                        "<lateral>_s<seed>[_n<samples>].parquet, relative to the current folder)")
    g.add_argument("--resume", action="store_true",
                   help="finish an interrupted build from the parts in <out>.parts/ (refused if "
                        "they were made with a different config)")
    g.add_argument("--overwrite", action="store_true",
                   help="replace an existing output (and discard leftover parts unless --resume)")
    g.add_argument("--no-progress", action="store_true", help="no progress bar")
    g.add_argument("--schema", action="store_true",
                   help="print the dataset's columns (dtype, unit) and exit")


def _add_runner_options(p: argparse.ArgumentParser) -> None:
    """Where the chunks are solved (`cliargs.add_runner_arguments`)."""
    add_runner_arguments(p.add_argument_group("runner (where the chunks are solved; the data are "
                                              "the same)"), work="chunks", verb="solve")


def _add_sampling_options(p: argparse.ArgumentParser) -> None:
    """The sampling settings (`SamplingConfig`; None: the config file's or the default)."""
    d = SamplingConfig()
    s = p.add_argument_group("sampling (uniform, independent per sample)")
    s.add_argument("--config", type=Path, default=None, metavar="TOML",
                   help="TOML file with sampling settings (keys as in SamplingConfig: "
                        "airspeed_range_mps, altitude_range_m, gamma_range_deg, wind_h_max_mps, "
                        "wind_direction_range_deg, wind_v_max_mps, track_mode, track_deg, "
                        "lateral, latitude_deg, longitude_deg, turn_rate_range_degps), top level or "
                        "under [sampling] "
                        "(default: none)")
    s.add_argument("--randomise", type=Path, default=None, metavar="FILE.toml",
                   help="airframe randomisation: each sample draws airframe parameters (aerodynamic "
                        "coefficients, the thrust law, a payload mass and its location) from the "
                        "file's distributions, trims that airframe and stores the values in "
                        "param:<path> columns (format: wind_factory/randomise/spec.py; example: "
                        "aircraft/maraal/randomise.toml) (default: none, the nominal airframe)")
    s.add_argument("--airspeed-range", **_pair("true airspeed V", "m/s", d.airspeed_range_mps))
    s.add_argument("--altitude-range", **_pair("altitude above sea level h", "m", d.altitude_range_m))
    s.add_argument("--gamma-range", **_pair("ground-referenced flight-path angle gamma", "deg, "
                                            "stored in rad", d.gamma_range_deg))
    s.add_argument("--turn-rate-range", **_pair("heading rate of a coordinated turn, positive "
                                                "turning right (needs --lateral coordinated)", "deg/s, "
                                                "stored in rad/s", d.turn_rate_range_degps))
    s.add_argument("--wind-h-max", type=float, default=None, metavar="MPS",
                   help=f"horizontal wind speed ~ U[0, MPS] [m/s] (default {d.wind_h_max_mps:g})")
    s.add_argument("--wind-direction-range",
                   **_pair("direction the wind blows toward, clockwise from north", "deg",
                           d.wind_direction_range_deg))
    s.add_argument("--wind-v-max", type=float, default=None, metavar="MPS",
                   help=f"vertical wind ~ U[-MPS, +MPS] [m/s, NED down positive] "
                        f"(default {d.wind_v_max_mps:g})")
    s.add_argument("--track-mode", "--heading-mode", choices=TRACK_MODES, default=None,
                   dest="track_mode",
                   help="fixed: ground track = --track; uniform: track ~ U[0, 360) deg "
                        "(default fixed; --heading-mode is the schema-1 name)")
    s.add_argument("--track", "--heading", type=float, default=None, metavar="DEG", dest="track_deg",
                   help="ground track for --track-mode fixed [deg] (default 0); in sideslip mode "
                        "the heading equals it, in crab mode the trimmed heading differs "
                        "(--heading is the schema-1 name)")
    s.add_argument("--latitude", type=float, default=None, metavar="DEG", dest="latitude_deg",
                   help=f"geodetic latitude of the trims [deg] (default {DEFAULT_LATITUDE_DEG}, "
                        f"Cranfield)")
    s.add_argument("--longitude", type=float, default=None, metavar="DEG", dest="longitude_deg",
                   help=f"longitude of the trims [deg] (default {DEFAULT_LONGITUDE_DEG}, Cranfield)")


def _add_advanced_options(p: argparse.ArgumentParser) -> None:
    """Chunking, batching, solver scope, the summary's wind bins, the solver factory."""
    a = p.add_argument_group("advanced")
    a.add_argument("--chunk-size", type=int, default=DEFAULT_CHUNK_SIZE, metavar="N",
                   help=f"samples per part file / unit of work (default {DEFAULT_CHUNK_SIZE})")
    a.add_argument("--batch-size", type=int, default=DEFAULT_BATCH_SIZE, metavar="N",
                   help=f"specs per solve_many call (default {DEFAULT_BATCH_SIZE})")
    a.add_argument("--solver-scope", choices=("worker", "chunk"), default="worker",
                   help="worker: one solver per worker process, built once and reused; chunk: a "
                        "fresh solver per chunk, so results cannot depend on a solver's history "
                        "(default worker)")
    a.add_argument("--wind-bin", type=positive_float, default=DEFAULT_WIND_BIN_MPS, metavar="MPS",
                   help=f"width of the horizontal wind speed bins in the summary [m/s] "
                        f"(default {DEFAULT_WIND_BIN_MPS:g})")
    a.add_argument("--solver-factory", default=None, metavar="MODULE:CALLABLE",
                   help="callable that builds the Solver in each worker, called with make_solver's "
                        "keywords (default wind_factory.trim:make_solver)")


def build_parser() -> argparse.ArgumentParser:
    p = Parser(
        prog=PROG,
        description="Sample steady straight trims under a steady 3-D wind (paper Section 2.3) "
                    "and solve them on N worker processes (or a Dask cluster) into one Parquet "
                    "dataset. Sampling per sample i depends only on (seed, i): the dataset is the "
                    "same for any --workers and --runner.",
        epilog="Precedence: built-in defaults < --config file < command-line options. "
               "Exit codes: 0 done, 1 build failed, 2 bad input, 130/143 interrupted (rerun with "
               "--resume). Schema: see wind_factory.dataset.SCHEMA.",
    )
    _add_job_options(p)
    _add_runner_options(p)
    _add_sampling_options(p)
    _add_advanced_options(p)
    return p


def _sampling_overrides(args: argparse.Namespace) -> dict[str, Any]:
    """The sampling settings given on the command line (None: not given)."""
    cli = {
        "airspeed_range_mps": args.airspeed_range, "altitude_range_m": args.altitude_range,
        "gamma_range_deg": args.gamma_range, "wind_h_max_mps": args.wind_h_max,
        "wind_direction_range_deg": args.wind_direction_range, "wind_v_max_mps": args.wind_v_max,
        "track_mode": args.track_mode, "track_deg": args.track_deg,
        "lateral": args.lateral, "latitude_deg": args.latitude_deg,
        "longitude_deg": args.longitude_deg, "turn_rate_range_degps": args.turn_rate_range,
    }
    return cli


#: BuildConfig fields (and build arguments) whose option is not ``--<field with dashes>``
OPTION_OF_FIELD = {"time_limit_s": "--time-limit", "dask_timeout_s": "--dask-timeout"}


def config_from_args(args: argparse.Namespace) -> BuildConfig:
    """The BuildConfig the options ask for; sampling: --config file < command-line options,
    both over the airframe's default envelope (settled by `BuildConfig.resolve`)."""
    try:
        settings = load_config_toml(args.config) if args.config is not None else {}
    except ValueError as e:
        raise FactoryError(str(e)) from None
    settings.update({k: v for k, v in _sampling_overrides(args).items() if v is not None})
    return BuildConfig(samples=args.samples, seed=args.seed, backend=args.backend,
                       fidelity=args.fidelity, aircraft=args.aircraft, method=args.method,
                       time_limit_s=args.time_limit_s, sampling=settings,
                       chunk_size=args.chunk_size, batch_size=args.batch_size,
                       solver_factory=args.solver_factory, solver_scope=args.solver_scope,
                       workers=args.workers, runner=args.runner, dask_address=args.dask_address,
                       dask_timeout_s=args.dask_timeout_s, randomise=args.randomise)


class _Signalled(KeyboardInterrupt):
    pass


def local_runner(plan: BuildPlan, fresh_process: bool) -> Any:
    """The runner of a build the command line starts: one local worker in this process
    (`InProcessRunner`, on the solver the checks built: no spawned interpreter, no second
    JSBSim load) when `fresh_process` (this process was started for this build alone: the
    script and the console command; not a caller of `main` in a process with a history of
    its own, where JSBSim rows have differed from a pool's at round-off, see
    `wind_factory.runner.make_runner`) and the build asks for one local worker and no
    airframe envelope was swept here first (other JSBSim trims in this process); None
    (the config's runner: `BuildConfig.make_runner`) otherwise."""
    c = plan.config
    if not (fresh_process and c.runner == "multiprocessing" and c.workers == 1
            and plan.sampling_source.get("base") != SAMPLING_BASE_ENVELOPE):
        return None
    from ..runner.inprocess import InProcessRunner
    return InProcessRunner(state=plan.probe_solver if c.solver_scope == "worker" else None)


def script() -> int:
    """The console command ``wf-build-dataset`` (and scripts/build_dataset.py): `main` in a
    process started for this build alone."""
    return main(fresh_process=True)


@command(PROG)
def main(argv: Sequence[str] | None = None, *, fresh_process: bool = False) -> int:
    """The command; `fresh_process`: this process was started for this build alone, so one
    local worker solves here (`local_runner`)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # --help (0) or a usage error (2, already reported on one line)
        return int(e.code or 0) if not isinstance(e.code, str) else 2
    err = lambda msg: sys.stderr.write(f"{PROG}: error: {msg}\n")  # noqa: E731

    if args.schema:
        from ..dataset import schema_doc
        print(schema_doc())
        return 0
    if args.list_aircraft or args.aircraft == "list":
        print("\n".join(aircraft_listing()))
        return 0

    got_signal: list[int] = []
    out: Path | None = None
    try:
        plan = config_from_args(args).resolve()  # bad input: FactoryError, nothing written
        out = args.out if args.out is not None else plan.default_output_path()

        def on_signal(signum: int, frame: Any) -> None:
            got_signal.append(signum)
            raise _Signalled()

        old = {s: signal.signal(s, on_signal) for s in (signal.SIGTERM, signal.SIGINT)}
        try:
            report = build_dataset(plan, out, resume=args.resume, overwrite=args.overwrite,
                                   progress=not args.no_progress,
                                   runner=local_runner(plan, fresh_process))
        finally:
            for s, h in old.items():
                signal.signal(s, h)
    except InputError as e:  # FactoryError, or an InputError from the runner (the scheduler)
        err(error_line(e, OPTION_OF_FIELD))
        return 2
    except BuildFailed as e:
        err(str(e))
        return 1
    except KeyboardInterrupt:
        signum = got_signal[0] if got_signal else signal.SIGINT
        where = f" in {parts_dir_for(out)}" if out is not None else ""
        sys.stderr.write(f"{PROG}: interrupted ({signal.Signals(signum).name}); finished parts "
                         f"are kept{where} - rerun with --resume to finish\n")
        return 128 + int(signum)
    print(report.summary(args.wind_bin))
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
