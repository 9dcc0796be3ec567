"""Trims under a set steady 3-D wind, on the in-house model and on JSBSim.

`make_solver` is the one entry point the dataset factory and scripts use:

    solver = make_solver(backend="jsbsim", fidelity="full", aircraft="maraal")
    result = solver.solve(spec)              # TrimResult
    results = solver.solve_many(specs)       # list[TrimResult], same order
    table = solver.solve_table(specs)        # in-house: TrimTable, the same numbers as columns

Backends: ``"inhouse"`` (the in-house model of Eqs. 1-24; paper-equivalent physics only)
and ``"jsbsim"`` (JSBSim at the chosen fidelity). ``method`` picks the algorithm:
in-house ``"root"`` (default), ``"slsqp"`` (the paper's Eqs. 25-27), ``"batched"``;
JSBSim ``"root"`` (default: our root-finder driving JSBSim's own accelerations at frozen
states) or ``"jsbsim"`` (JSBSim's own trim, `simulation/do_simple_trim`). The root-finder
is the default on JSBSim: over 500 random specs at the full level it converged on all
(JSBSim's own trim on 97.4 %), to a residual of 1e-10 m/s^2 (JSBSim's trim stops at
3e-4 m/s^2), and it is ~5.5x faster than a bare loop of JSBSim's own trim on the same specs
(benchmarks/bench_trim.py; Maraal: the in-house trim as the warm start and its analytic
Jacobian as the Newton Jacobian, `jsbsim_fast`).

Steady coordinated turns (``TrimSpec(lateral="coordinated", turn_rate_radps=...)``) go to
`turning` (in-house) and `turning_jsbsim` whatever the method (docs/turning-trims.md).

May import: `wind_factory.model`, `jsbsim`, `randomise`, `dataset`, `errors`, `fileio`,
`cliargs`; `crosscheck` (the cross-validation command) also the factory's spec sampling.
Never the flights, the runners or the learning side.
"""

from __future__ import annotations

from typing import Protocol, Sequence

from ..model.airframe import FIDELITIES
from .spec import ALTITUDE_RANGE_M, LATERAL_MODES, EngineState, TrimError, TrimResult, TrimSpec, TrimTable

__all__ = ["TrimSpec", "TrimResult", "TrimTable", "EngineState", "TrimError", "LATERAL_MODES",
           "ALTITUDE_RANGE_M", "Solver", "make_solver", "BACKENDS", "DEFAULT_FIDELITY", "FIDELITIES",
           "default_fidelity"]

#: Each backend's own fidelity level (the one definition: make_solver, the factory, the CLIs):
#: the in-house model has only the paper-equivalent physics of Eqs. 1-24; JSBSim flies 'full'.
DEFAULT_FIDELITY: dict[str, str] = {"inhouse": "paper", "jsbsim": "full"}
BACKENDS: tuple[str, ...] = tuple(DEFAULT_FIDELITY)


def default_fidelity(backend: str) -> str:
    """The fidelity a backend flies when none is asked for ('full' for a backend this
    package does not know, e.g. a user's solver factory)."""
    return DEFAULT_FIDELITY.get(backend, "full")


class Solver(Protocol):
    backend: str
    method: str

    def solve(self, spec: TrimSpec) -> TrimResult: ...

    def solve_many(self, specs: Sequence[TrimSpec]) -> list[TrimResult]: ...


def make_solver(*, backend: str, fidelity: str | None = None, aircraft: str = "maraal",
                method: str | None = None, time_limit_s: float | None = None) -> Solver:
    """Build a solver. ``fidelity`` defaults to the backend's own level: 'paper' for the
    in-house model (the only one it has), 'full' for JSBSim. Raises ValueError for an
    unknown backend/method/fidelity and `wind_factory.jsbsim.errors.AircraftLoadError` (a
    ValueError) for an aircraft that cannot be loaded."""
    if fidelity is None:
        fidelity = default_fidelity(backend)
    if fidelity not in FIDELITIES:
        raise ValueError(f"fidelity: must be 'full' or 'paper', got {fidelity!r}")
    if backend == "inhouse":
        from .inhouse import InhouseSolver
        return InhouseSolver(aircraft=aircraft, fidelity=fidelity, method=method or "root")
    if backend == "jsbsim":
        from .jsbsim_trim import JSBSimSolver
        return JSBSimSolver(aircraft=aircraft, fidelity=fidelity, method=method or "root",
                            time_limit_s=time_limit_s)
    raise ValueError(f"backend: must be 'inhouse' or 'jsbsim', got {backend!r}")
