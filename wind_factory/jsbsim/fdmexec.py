"""Opening an FGFDMExec: quiet (JSBSim's messages captured, `last_error` reads the last
one), no output files, every model initialised once at a flying state. Plus the context
manager for frozen evaluation (`suspended`) and JSBSim's own trim (`simple_trim`).

With `wind_factory.jsbsim.engines`, the only modules that touch an FGFDMExec's methods; this
one is the only one that imports ``jsbsim``.
"""

from __future__ import annotations

import os

os.environ.setdefault("JSBSIM_DEBUG", "0")
import jsbsim  # noqa: E402

from .errors import AircraftLoadError  # noqa: E402
from .location import locate_aircraft  # noqa: E402
from .outputs import aircraft_dir_without_outputs  # noqa: E402
from .properties import P, put  # noqa: E402

DT = 1.0 / 120.0           # the time step every FDM runs at
#: FGFDMExec::ResetToInitialConditions mode flag: re-initialise the models, run no IC
DONT_EXECUTE_RUN_IC = 2


class _CapturingLogger(jsbsim.FGLogger):
    """Keeps JSBSim's messages instead of printing them; errors are reported by us."""

    def __init__(self) -> None:
        super().__init__()
        self.records: list[tuple[int, str]] = []
        self.count = 0   # messages flushed so far (`records` keeps the last 50)
        self._level = 0
        self._buf: list[str] = []

    def set_level(self, level) -> None:
        self._level = int(level)
        self._buf = []

    def file_location(self, filename: str, line: int) -> None:
        self._buf.append(f"{filename}:{line}: ")

    def message(self, message: str) -> None:
        self._buf.append(message)

    def format(self, fmt) -> None:
        pass

    def flush(self) -> None:
        text = "".join(self._buf).strip()
        if text:
            self.records.append((self._level, text))
            self.count += 1
            del self.records[:-50]
        self._buf = []

    def last_error(self, since: int = 0) -> str:
        """The last error message, of those after the first `since` (a `count` taken before
        the call that failed: an error an earlier case logged is not this one's reason)."""
        new = self.records[max(0, len(self.records) - (self.count - since)):]
        for level, text in reversed(new):
            if level >= int(jsbsim.LogLevel.ERROR):
                return " ".join(text.split())
        return ""


_LOGGER: _CapturingLogger | None = None


def _quiet() -> _CapturingLogger:
    global _LOGGER
    if _LOGGER is None:
        _LOGGER = _CapturingLogger()
        jsbsim.set_logger(_LOGGER)
    return _LOGGER


def last_error() -> str:
    """JSBSim's last error message in this process, on one line ('' if none)."""
    return _quiet().last_error()


def open_fdm(aircraft: str | os.PathLike = "maraal",
             root: str | os.PathLike | None = None) -> "jsbsim.FGFDMExec":
    """A quiet FGFDMExec with the aircraft loaded without its own <output> elements (no
    output file or socket, `outputs`), output disabled.
    Raises AircraftLoadError naming the file and JSBSim's reason."""
    loc = locate_aircraft(aircraft, root)
    name, xml = loc.name, loc.xml_path
    since = _quiet().count
    fdm = jsbsim.FGFDMExec(str(loc.root_dir))
    fdm.set_debug_level(0)
    # An aircraft's own <output> elements are re-initialised at every run_ic(), whatever
    # disable_output() says (a CSV file opened again, ~14 us of c172x's ~30 us run_ic): load a
    # copy without them (`outputs`; docs/jsbsim-behaviour.md §6), and point output at a folder
    # that cannot exist should one remain.
    fdm.set_output_path(os.devnull)
    try:
        copy = aircraft_dir_without_outputs(xml)
    except OSError:  # nowhere to put the copy: load the original, outputs and all
        copy = None
    try:
        if copy is not None:
            ok = fdm.load_model_with_paths(name, str(copy), str(loc.support_dir("engine")),
                                           str(loc.support_dir("systems")), False)
        elif loc.standard_layout and (loc.root_dir / "engine").is_dir():
            ok = fdm.load_model(name)
        else:  # a file outside a JSBSim root, or a root without engines: JSBSim's for those
            ok = fdm.load_model_with_paths(name, str(xml.parent), str(loc.support_dir("engine")),
                                           str(loc.support_dir("systems")), False)
        if ok:
            fdm.disable_output()
            fdm.set_dt(DT)
            # Initialise every model once at a flying state (100 ft/s, 3000 ft, in JSBSim's
            # units): at zero speed the rate terms (c/2V) are NaN, and one-frame lags would
            # carry that NaN into the first case.
            fdm[P.ic_vt.name] = 100.0
            fdm[P.ic_h.name] = 3000.0
            fdm.run_ic()
    except Exception as exc:  # JSBSim raises its own exception types, at load or first run
        raise AircraftLoadError(f"aircraft file {xml}: {' '.join(str(exc).split())}") from None
    if not ok:
        why = _quiet().last_error(since)
        raise AircraftLoadError(f"aircraft file {xml}: JSBSim could not load it{': ' + why if why else ''}")
    return fdm


class suspended:
    """Integration suspended and trim status on (so lagged actuators follow their commands
    at dt = 0): ``run()`` inside ``with suspended(fdm):`` evaluates the models at a frozen
    state. Both are undone on leaving, also on an exception. (A class, not a generator:
    it runs at every evaluation.)"""

    __slots__ = ("fdm",)

    def __init__(self, fdm) -> None:
        self.fdm = fdm

    def __enter__(self) -> None:
        self.fdm.suspend_integration()
        self.fdm.set_trim_status(True)

    def __exit__(self, *exc) -> None:
        self.fdm.set_trim_status(False)
        self.fdm.resume_integration()


def simple_trim(fdm, mode: int) -> str | None:
    """JSBSim's own trim (``simulation/do_simple_trim``) in ``mode``: None when JSBSim
    reports success (check the accelerations anyway: modes 0 and 3 leave residuals), else
    its reason on one line: JSBSim's last error message of this trim (never one an earlier
    trim in this process logged: the reason would then depend on what the process solved
    before), else the exception's."""
    since = _quiet().count
    try:
        put(fdm, P.trim_mode, mode)
    except RuntimeError as exc:  # jsbsim.TrimFailureError
        return " ".join((_quiet().last_error(since) or str(exc)).split())
    return None
