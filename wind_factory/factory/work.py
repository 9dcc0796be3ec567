"""The factory's unit of work, whatever runs it: a chunk of consecutive sample ids becomes
a table of rows.

`ChunkJob` holds everything a worker needs (picklable: it travels to worker processes, and
later to other machines); `solve_chunk` turns one chunk id into its rows as columns.
A runner (`pool.PoolRunner`, `dask_runner.DaskRunner`; the seam is `runner`) only decides
where `solve_chunk` runs; the results (`ChunkRows`: numpy columns, so that a worker never
imports polars) come back to the client, which makes them a frame and writes it as a part
(`parts`). Sample i's
spec depends only on (seed, i) and every chunk is solved in sub-batches of `batch_size`
counted from the chunk's start, so a chunk's rows do not depend on which runner, worker
or attempt solved it (given a solver whose results depend on the spec alone, or
``solver_scope='chunk'``).
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, Callable, Sequence

import numpy as np

from .. import dataset as ds
from ..trim.spec import TrimResult, TrimSpec
from .sampling import SamplingConfig, sample_specs

if TYPE_CHECKING:  # pragma: no cover
    import polars as pl

#: 'worker': one solver per worker, built once and reused; 'chunk': a fresh one per chunk
SOLVER_SCOPES = ("worker", "chunk")


def call_solver_factory(factory: Callable[..., Any], kwargs: dict[str, Any]) -> Any:
    """Call `factory` with the make_solver keyword arguments, or with none if it takes none."""
    try:
        params = inspect.signature(factory).parameters.values()
    except (TypeError, ValueError):
        return factory(**kwargs)
    if not any(p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY, p.VAR_KEYWORD)
               for p in params):
        return factory()
    return factory(**kwargs)


@dataclass(frozen=True)
class ChunkJob:
    """What every chunk of one build shares. Chunk c holds sample ids
    [c * chunk_size, min((c + 1) * chunk_size, samples))."""

    solver_factory: Callable[..., Any]
    solver_kwargs: dict[str, Any]
    sampling: SamplingConfig
    seed: int
    samples: int
    chunk_size: int
    batch_size: int
    aircraft: str
    backend: str
    fidelity: str
    solver_scope: str = "worker"
    randomise: Any = None     # `wind_factory.randomise.RandomiseSpec`: per-sample airframes

    def sample_ids(self, chunk_id: int) -> range:
        return range(chunk_id * self.chunk_size, min((chunk_id + 1) * self.chunk_size, self.samples))

    @property
    def n_chunks(self) -> int:
        return -(-self.samples // self.chunk_size)

    def make_solver(self) -> Any:
        return call_solver_factory(self.solver_factory, self.solver_kwargs)

    # -- what a runner runs (`runner.TaskJob`): task c is chunk c ---------------------
    task_name = "chunk"   # class attributes (not fields): for the runners' messages
    state_name = "solver"

    def worker_state(self) -> Any:
        """A worker's reused solver (scope 'worker'); None: a fresh one per chunk."""
        return self.make_solver() if self.solver_scope == "worker" else None

    def run_task(self, state: Any, chunk_id: int,
                 report: Callable[[int, int], None] | None = None) -> "ChunkRows":
        return solve_chunk(self, chunk_id, state, report)

    def task_size(self, chunk_id: int) -> int:
        return len(self.sample_ids(chunk_id))

    def worker_fingerprint(self) -> dict[str, Any]:
        """What a worker on another host must find as the client did: the aircraft file."""
        arg = self.solver_kwargs.get("aircraft")
        if not arg:
            return {}
        from .aircraft import resolve_aircraft
        try:
            return {"aircraft file sha256": resolve_aircraft(arg).sha256}
        except ValueError as e:
            return {"aircraft file sha256": f"not found: {e}"}

    @staticmethod
    def result_progress(rows: "ChunkRows") -> tuple[int, int]:
        """(rows, converged rows) of a finished chunk."""
        return rows.height, rows.converged


@dataclass(frozen=True)
class ChunkRows:
    """A solved chunk's rows as the dataset's columns (`dataset.columns_from_rows`: numpy
    arrays, lists for strings): what a worker hands back, made and pickled without polars;
    `frame` is the DataFrame (the client's, which writes it)."""

    columns: dict[str, Any]

    @property
    def height(self) -> int:
        return len(self.columns["sample_id"])

    @property
    def converged(self) -> int:
        return int(np.count_nonzero(self.columns["converged"]))

    def frame(self) -> "pl.DataFrame":
        return ds.frame_from_columns(self.columns)


def as_frame(result: Any) -> "pl.DataFrame":
    """A chunk's result as a DataFrame: `ChunkRows`' frame, or the frame a job returned."""
    return result.frame() if isinstance(result, ChunkRows) else result


def _failed_result(spec: TrimSpec, method: str, exc: BaseException) -> TrimResult:
    msg = " ".join(str(exc).split())[:300]
    return TrimResult(spec=spec, method=method, converged=False,
                      fail_reason=f"exception: {type(exc).__name__}: {msg}")


def solve_batch(solver: Any, specs: Sequence[TrimSpec]) -> list[TrimResult]:
    """`solver.solve_many`, falling back to one `solve` per spec if it raises; a spec whose
    solve raises becomes a failed result (fail_reason 'exception: ...')."""
    method = str(getattr(solver, "method", "unknown"))
    try:
        results = list(solver.solve_many(list(specs)))
        if len(results) != len(specs):
            raise RuntimeError(f"solve_many returned {len(results)} results for {len(specs)} specs")
    except Exception:
        results = []
        for s in specs:
            try:
                results.append(solver.solve(s))
            except Exception as e:  # noqa: BLE001 - a failed trim is data
                results.append(_failed_result(s, method, e))
    for s, r in zip(specs, results, strict=True):
        if r.spec != s:
            raise RuntimeError(f"solver returned a result for {r.spec} where {s} was asked "
                               f"(solve_many must keep the order and the spec)")
    return results


def result_rows(solver: Any, specs: Sequence[TrimSpec]) -> list[dict[str, Any]]:
    """The dataset rows of ``specs`` (`TrimResult.as_row`'s): from the solver's columnar
    `solve_table` where it has one (no TrimResult per row; the in-house solver's), else
    from `solve_batch`'s results (also when ``solve_table`` raises or loses a spec)."""
    table = getattr(solver, "solve_table", None)
    if table is not None:
        try:
            t = table(list(specs))
        except Exception:  # noqa: BLE001 - solve_batch's fallback says what failed, per spec
            t = None
        if t is not None and len(t) == len(specs) and all(
                a == b for a, b in zip(t.specs, specs, strict=True)):
            return t.as_rows()
    return [r.as_row() for r in solve_batch(solver, specs)]


def solve_rows(solver: Any, job: ChunkJob, ids: Sequence[int],
               on_batch: Callable[[int, int], None] | None = None) -> list[dict[str, Any]]:
    """The dataset rows of sample `ids`, solved in batches of ``job.batch_size``;
    ``on_batch(rows done, rows converged)`` after each batch."""
    rows: list[dict[str, Any]] = []
    converged = 0
    for b0 in range(0, len(ids), job.batch_size):
        bid = ids[b0:b0 + job.batch_size]
        specs = sample_specs(job.sampling, job.seed, bid)
        if job.randomise is not None:   # sample i's airframe: its own draws (seed, i)
            specs = [replace(s, params=job.randomise.draw(job.seed, i))
                     for s, i in zip(specs, bid, strict=True)]
        for i, s, row in zip(bid, specs, result_rows(solver, specs), strict=True):
            row.update(sample_id=int(i), aircraft=job.aircraft, backend=job.backend,
                       fidelity=job.fidelity)
            if s.params:
                row.update({ds.PARAM_PREFIX + k: v for k, v in s.params})
            converged += bool(row["converged"])
            rows.append(row)
        if on_batch is not None:
            on_batch(len(rows), converged)
    return rows


def solve_chunk(job: ChunkJob, chunk_id: int, solver: Any = None,
                on_batch: Callable[[int, int], None] | None = None) -> ChunkRows:
    """Chunk `chunk_id`'s rows (the dataset schema's columns). `solver`: the worker's reused
    solver (scope 'worker'); a fresh one is built when it is None or the scope is 'chunk'."""
    if solver is None or job.solver_scope == "chunk":
        solver = job.make_solver()
    return ChunkRows(ds.columns_from_rows(solve_rows(solver, job, list(job.sample_ids(chunk_id)), on_batch)))
