"""What every command-line tool of the project shares: `Parser`, an ``ArgumentParser`` whose
errors are one line and exit code 2, and argparse value types that turn a bad value into that
one-line error."""

from __future__ import annotations

import argparse
import functools
import math
import sys
from typing import Any, Callable, Mapping

from .errors import InputError, WindFactoryError
from .runner.seam import DEFAULT_DASK_TIMEOUT_S, DEFAULT_RUNNER, RUNNERS


class Parser(argparse.ArgumentParser):
    """``argparse.ArgumentParser`` with one-line errors: ``PROG: error: MESSAGE``, exit 2
    (argparse's own prints the usage first, two or more lines)."""

    def error(self, message: str) -> None:
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


def positive_int(text: str) -> int:
    v = int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text}")
    return v


def positive_float(text: str) -> float:
    v = float(text)
    if not (v > 0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return v


def open_fraction(text: str) -> float:
    v = float(text)
    if not 0 < v < 1:
        raise argparse.ArgumentTypeError(f"must lie in (0, 1), got {text}")
    return v


def probability(text: str) -> float:
    v = float(text)
    if not 0.0 <= v <= 1.0:
        raise argparse.ArgumentTypeError(f"must lie in [0, 1], got {text}")
    return v


def nonnegative_int(text: str) -> int:
    v = int(text)
    if v < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
    return v


def error_line(e: InputError, options: Mapping[str, str] | None = None) -> str:
    """The one line for an `InputError`, naming the option of the field it concerns
    (``--field-name`` unless `options` maps the field to another option)."""
    if e.field is None:
        return " ".join(str(e).split())
    opt = (options or {}).get(e.field, "--" + e.field.replace("_", "-"))
    return " ".join(f"{opt}: {e.reason}".split())


def add_runner_arguments(p: Any, *, work: str, verb: str) -> None:
    """``--runner`` (also spelt ``--engine``), ``--dask-address``, ``--dask-timeout`` (dest
    ``dask_timeout_s``) on the parser or group `p`, for a tool whose `work` (chunks, flights)
    the runners `verb`."""
    p.add_argument("--runner", "--engine", dest="runner", choices=RUNNERS, default=DEFAULT_RUNNER,
                   help="multiprocessing: --workers local processes; dask: a Dask cluster, the "
                        "one at --dask-address or else a LocalCluster of --workers "
                        "single-threaded processes on this machine (default multiprocessing)")
    p.add_argument("--dask-address", default=None, metavar="tcp://HOST:PORT",
                   help=f"with --runner dask: the address of a running Dask scheduler (started by "
                        f"'dask scheduler', dask-jobqueue, dask-kubernetes, ...) whose workers {verb} "
                        f"the {work}; results come back here and are written here (default: none, "
                        f"a LocalCluster)")
    p.add_argument("--dask-timeout", type=positive_float, default=DEFAULT_DASK_TIMEOUT_S, metavar="SECONDS",
                   dest="dask_timeout_s",
                   help="how long to try to reach the scheduler, and to wait for its first "
                        f"worker [s] (default {DEFAULT_DASK_TIMEOUT_S:g})")


def command(prog: str) -> Callable[[Callable[..., int]], Callable[..., int]]:
    """Decorate a command's ``main``: the exit codes every command keeps. An `InputError`
    (bad input) is one line and exit 2, any other `WindFactoryError` (a failure while
    running) one line and exit 1, Ctrl-C exit 130; what ``main`` catches itself is its own."""

    def wrap(main: Callable[..., int]) -> Callable[..., int]:
        @functools.wraps(main)
        def run(*args: Any, **kwargs: Any) -> int:
            try:
                return main(*args, **kwargs)
            except InputError as e:
                sys.stderr.write(f"{prog}: error: {error_line(e)}\n")
                return 2
            except WindFactoryError as e:
                sys.stderr.write(f"{prog}: error: {' '.join(str(e).split()) or type(e).__name__}\n")
                return 1
            except KeyboardInterrupt:
                sys.stderr.write(f"{prog}: interrupted\n")
                return 130
        return run
    return wrap
