"""The project's one family of errors.

    WindFactoryError                 everything this project raises on purpose
    ├── InputError (also a ValueError)   bad input, found before anything is written:
    │                                    a command prints one line and exits 2
    └── the failures while running       a command prints one line and exits 1:
        BuildFailed, WorkerMismatch, FlightFailed, TrimError

Every bad-input error of every package (`FactoryError`, `MissionError`, `LogError`, ...)
is an `InputError`; a command catches `InputError` for exit 2, then `WindFactoryError` for
exit 1 (`cliargs.exit_code`), and Ctrl-C is 130. `InputError` stays a `ValueError`, so
code that caught `ValueError` still catches it.

This module imports nothing of the project: every package may import it.
"""

from __future__ import annotations


class WindFactoryError(Exception):
    """The base of every error this project raises on purpose."""


class InputError(WindFactoryError, ValueError):
    """Bad input (a file, an option, a value), found before anything is written.
    ``field``: the setting it concerns (a config field or an option), None when the
    message names it; ``reason``: the message without the field."""

    def __init__(self, message: str = "", *, field: str | None = None):
        super().__init__(f"{field}: {message}" if field else message)
        self.field = field
        self.reason = message


class BuildFailed(WindFactoryError):
    """A run could not finish: a dataset build, or the flights of a fleet (a runner
    raises it when a task raises or its workers keep dying); finished results are kept."""


class WorkerMismatch(WindFactoryError):
    """A remote worker's code, libraries or files differ from the client's."""


class FlightFailed(WindFactoryError):
    """A flight could not be flown (its first leg does not trim, it diverged)."""


class TrimError(WindFactoryError, RuntimeError):
    """A trim that could not be set up at all (not: a spec that does not trim, which is a
    `TrimResult` with ``converged=False``). Also a RuntimeError, as JSBSim's own trim
    failure is."""
