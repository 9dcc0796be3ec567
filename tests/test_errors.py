"""One family of errors (wind_factory.errors): every exception class the project defines
is a `WindFactoryError`; every bad-input error is an `InputError` (and so still a
ValueError); the run-time failures are not. And the exit codes every command keeps
(`cliargs.command`): bad input 2, a failure while running 1, Ctrl-C 130."""

import importlib
import inspect
import pkgutil

import pytest

import cnn
import evaluation
import shift
import wind_factory
from wind_factory import errors
from wind_factory.cliargs import command

#: the run-time failures (exit 1); every other project error is bad input (exit 2)
RUN_TIME = {"BuildFailed", "WorkerMismatch", "FlightFailed", "TrimError", "TimeLimit"}


def _project_exceptions() -> dict[str, type]:
    """Every Exception subclass a project module defines (a KeyboardInterrupt subclass for
    a signal is not an error)."""
    found = {}
    for pkg in (wind_factory, cnn, evaluation, shift):
        for m in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
            mod = importlib.import_module(m.name)
            for name, obj in vars(mod).items():
                if inspect.isclass(obj) and issubclass(obj, Exception) and obj.__module__ == mod.__name__:
                    found[f"{mod.__name__}.{name}"] = obj
    return found


def test_every_project_error_is_in_the_family():
    found = _project_exceptions()
    assert len(found) >= 15, sorted(found)  # the walk sees them (20 classes before the family)
    outside = [n for n, c in found.items() if not issubclass(c, errors.WindFactoryError)]
    assert outside == [], outside
    for name, cls in found.items():
        short = name.rsplit(".", 1)[1]
        if short in RUN_TIME:
            assert not issubclass(cls, errors.InputError), name
        elif cls is not errors.WindFactoryError:
            assert issubclass(cls, errors.InputError) and issubclass(cls, ValueError), name


def test_run_time_failures_hang_directly_under_the_base():
    for cls in (errors.BuildFailed, errors.WorkerMismatch, errors.FlightFailed, errors.TrimError):
        assert errors.WindFactoryError in cls.__bases__, cls


@pytest.mark.parametrize("exc, code", [
    (errors.InputError("bad value", field="seed"), 2),
    (ValueError("not ours"), None),
    (errors.BuildFailed("workers died"), 1),
    (errors.FlightFailed("diverged"), 1),
    (KeyboardInterrupt(), 130),
])
def test_command_exit_codes(exc, code, capsys):
    @command("wf-test")
    def main() -> int:
        raise exc

    if code is None:  # not a project error: it is not swallowed
        with pytest.raises(ValueError):
            main()
        return
    assert main() == code
    err = capsys.readouterr().err
    assert err.startswith("wf-test: ") and err.count("\n") == 1, err
    if code == 2:
        assert err == "wf-test: error: --seed: bad value\n"
