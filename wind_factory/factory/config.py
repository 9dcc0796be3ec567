"""What a dataset build is.

`BuildConfig` is what a user asks for (frozen; every value is checked when it is made,
without touching any file). `BuildConfig.resolve()` finds and checks the aircraft (one
JSBSim load check, in a subprocess, remembered by the files' hash: `loadcache`), settles
the sampling (the airframe's envelope under
the user's settings), builds the solver once to see that it builds, and returns a
`BuildPlan`: everything the builder needs, the manifest that identifies the dataset, and
its hash. Nothing is written by either. Bad input raises `FactoryError` (a ValueError,
one line; ``field`` names the setting, which the command line maps to its option).

    from wind_factory.factory import BuildConfig, build_dataset
    report = build_dataset(BuildConfig(samples=1000, backend="inhouse",
                                       sampling={"wind_h_max_mps": 8.0}), "data/x.parquet")

What shapes the data (and so the manifest and its hash) is everything but where it is
computed (``workers``, ``mp_context``, ``runner``, ``dask_address``, ``dask_timeout_s``):
the dataset is the same for any runner and number of workers.
"""

from __future__ import annotations

import hashlib
import importlib
import json
import math
import multiprocessing as mp
import os
import pickle
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Any, Callable, Mapping

from .. import dataset as ds
from ..errors import InputError
from ..runner.seam import DEFAULT_DASK_TIMEOUT_S, DEFAULT_RUNNER, RUNNERS, check_dask_address
from ..trim import BACKENDS, FIDELITIES, default_fidelity
from .aircraft import (
    ResolvedAircraft,
    check_jsbsim_loads,
    default_envelope,
    file_sha256,
    resolve_aircraft,
    split_envelope,
)
from .provenance import factory_name
from .sampling import LEGACY_KEYS, SamplingConfig
from .work import SOLVER_SCOPES, ChunkJob, call_solver_factory

DEFAULT_SAMPLES = 25_000
DEFAULT_CHUNK_SIZE = 250
#: specs per solve_many call: a whole chunk. The JSBSim root-finder's batched warm start
#: (in-house trims of the batch at once, `trim.jsbsim_fast.prepare`) costs ~5 ms of CPU a
#: call, ~190 us a trim at 25 specs and ~20 us at 250; every row is the same in any batch
#: (tests/test_trim_fast_warm.py, tests/test_trim_table.py), so the size changes speed only
DEFAULT_BATCH_SIZE = DEFAULT_CHUNK_SIZE
DEFAULT_WORKERS = 2
DEFAULT_SOLVER_FACTORY = "wind_factory.trim:make_solver"
#: The factory's method where it differs from make_solver's default: the in-house model's
#: vectorised path (a chunk's batches solved at once; same equations and tolerance as 'root')
FACTORY_DEFAULT_METHOD: dict[str, str] = {"inhouse": "batched"}
SAMPLING_BASE_DEFAULTS = "built-in defaults (the paper's)"
SAMPLING_BASE_ENVELOPE = "airframe envelope from trim sweeps"
SAMPLING_BASE_GIVEN = "given"


class FactoryError(InputError):
    """Bad input to the factory, found before anything is written. ``field``: the
    BuildConfig field (or build argument) it concerns, None when the message names it."""


def default_output_path(aircraft: str, backend: str, fidelity: str, lateral: str, seed: int,
                        samples: int = DEFAULT_SAMPLES, base: str | Path = "data") -> Path:
    """``data/<aircraft>_<backend>_<fidelity>_<lateral>_s<seed>[_n<samples>].parquet``
    (the ``_n`` part only for a sample count other than the default 25,000)."""
    n = "" if samples == DEFAULT_SAMPLES else f"_n{samples}"
    return Path(base) / f"{aircraft}_{backend}_{fidelity}_{lateral}_s{seed}{n}.parquet"


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def load_solver_factory(spec: Callable[..., Any] | str | None) -> Callable[..., Any]:
    """The solver factory a config names: a callable, ``"module:callable"``, or None
    (`DEFAULT_SOLVER_FACTORY`, i.e. `wind_factory.trim.make_solver`)."""
    if callable(spec):
        return spec
    spec = spec or DEFAULT_SOLVER_FACTORY
    mod, _, attr = spec.partition(":")
    try:
        obj: Any = importlib.import_module(mod)
        for part in attr.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError) as e:
        raise FactoryError(f"cannot import {spec!r}: {e}", field="solver_factory") from None
    if not callable(obj):
        raise FactoryError(f"{spec!r} is not callable", field="solver_factory")
    return obj


@dataclass(frozen=True)
class BuildConfig:
    """A dataset build, as asked for.

    samples, seed      sample ids 0..samples-1; sample i's draws depend only on (seed, i)
    backend, fidelity  trim backend; fidelity None: the backend's own (`trim.default_fidelity`)
    aircraft           a name (repo, then JSBSim's bundled) or a path (`resolve_aircraft`)
    method             trim algorithm; None: 'batched' for inhouse, the solver's default else
    time_limit_s       per-trim time limit handed to the solver (None: none)
    sampling           None or a mapping of `SamplingConfig` keys: those settings over the
                       airframe's default envelope (Maraal: the paper's; another airframe on
                       JSBSim: found by trim sweeps); a `SamplingConfig`: exactly that
    chunk_size         samples per unit of work and part file; batch_size: specs per solve_many
    solver_factory     builds one solver (make_solver's keywords): callable, "module:callable"
                       or None (make_solver); it must be picklable unless mp_context is 'fork'
    solver_scope       'worker' (one solver per worker, reused) or 'chunk' (fresh per chunk)
    workers, mp_context  how many local worker processes, started how
    runner             'multiprocessing' (a local process pool) or 'dask' (a Dask cluster)
    dask_address       runner 'dask': an existing scheduler, tcp://HOST:PORT (None: a
                       LocalCluster of `workers` single-threaded processes on this machine)
    dask_timeout_s     runner 'dask': how long to try to reach the scheduler and to wait for
                       its first worker
    randomise          None, or a randomisation TOML file (`wind_factory.randomise`): each sample
                       draws airframe parameters from its distributions (sample i's depend only
                       on seed and i), trims that airframe and stores them in ``param:<path>``
                       columns
    """

    samples: int = DEFAULT_SAMPLES
    seed: int = 0
    backend: str = "jsbsim"
    fidelity: str | None = None
    aircraft: str | os.PathLike = "maraal"
    method: str | None = None
    time_limit_s: float | None = None
    sampling: SamplingConfig | Mapping[str, Any] | None = None
    chunk_size: int = DEFAULT_CHUNK_SIZE
    batch_size: int = DEFAULT_BATCH_SIZE
    solver_factory: Callable[..., Any] | str | None = None
    solver_scope: str = "worker"
    workers: int = DEFAULT_WORKERS
    mp_context: str = "spawn"
    runner: str = DEFAULT_RUNNER
    dask_address: str | None = None
    dask_timeout_s: float = DEFAULT_DASK_TIMEOUT_S
    randomise: str | os.PathLike | None = None

    def __post_init__(self) -> None:
        for name in ("samples", "workers", "chunk_size", "batch_size"):
            v = getattr(self, name)
            if not _is_int(v) or v <= 0:
                raise FactoryError(f"must be a positive integer, got {v!r}", field=name)
        if not _is_int(self.seed) or not 0 <= self.seed < 2**63:
            raise FactoryError(f"must be an integer in [0, 2^63), got {self.seed!r}", field="seed")
        t = self.time_limit_s
        if t is not None and not (isinstance(t, (int, float)) and math.isfinite(t) and t > 0):
            raise FactoryError(f"must be a positive number of seconds, got {t!r}", field="time_limit_s")
        if self.solver_scope not in SOLVER_SCOPES:
            raise FactoryError(f"must be one of {SOLVER_SCOPES}, got {self.solver_scope!r}",
                               field="solver_scope")
        if self.mp_context not in mp.get_all_start_methods():
            raise FactoryError(f"must be one of {tuple(mp.get_all_start_methods())}, got "
                               f"{self.mp_context!r}", field="mp_context")
        if self.runner not in RUNNERS:
            raise FactoryError(f"must be one of {RUNNERS}, got {self.runner!r}", field="runner")
        if self.dask_address is not None:
            if self.runner != "dask":
                raise FactoryError("a Dask scheduler's address needs runner 'dask'",
                                   field="dask_address")
            try:
                check_dask_address(self.dask_address)
            except ValueError as e:
                raise FactoryError(str(e), field="dask_address") from None
        t = self.dask_timeout_s
        if not (isinstance(t, (int, float)) and not isinstance(t, bool) and math.isfinite(t) and t > 0):
            raise FactoryError(f"must be a positive number of seconds, got {t!r}",
                               field="dask_timeout_s")
        if self.randomise is not None and not isinstance(self.randomise, (str, os.PathLike)):
            raise FactoryError(f"expected a path to a TOML file, got {self.randomise!r}", field="randomise")
        if not isinstance(self.backend, str) or not self.backend:
            raise FactoryError(f"must be a name, got {self.backend!r}", field="backend")
        if self.solver_factory is None and self.backend not in BACKENDS:
            raise FactoryError(f"must be one of {BACKENDS}, got {self.backend!r}", field="backend")
        if self.fidelity is not None and self.fidelity not in FIDELITIES:
            raise FactoryError(f"must be 'full' or 'paper', got {self.fidelity!r}", field="fidelity")
        sf = self.solver_factory
        if not (sf is None or callable(sf) or (isinstance(sf, str) and sf.count(":") == 1
                                              and all(sf.split(":")))):
            raise FactoryError(f"expected a callable or MODULE:CALLABLE, got {sf!r}",
                               field="solver_factory")
        if self.sampling is not None and not isinstance(self.sampling, SamplingConfig):
            if not isinstance(self.sampling, Mapping):
                raise FactoryError(f"expected a SamplingConfig or a mapping of its keys, got "
                                   f"{type(self.sampling).__name__}", field="sampling")
            settings = {LEGACY_KEYS.get(k, k): v for k, v in self.sampling.items()}
            try:  # every setting checked now (each is checked on its own, whatever the base)
                SamplingConfig.from_dict({**SamplingConfig().to_dict(), **settings})
            except ValueError as e:
                raise FactoryError(str(e)) from None
            object.__setattr__(self, "sampling", settings)

    # -- the settled build ------------------------------------------------------------
    def resolve(self) -> "BuildPlan":
        """Find and check the aircraft, settle the sampling, build the solver once.
        FactoryError for anything that would make the build fail before it started."""
        factory = load_solver_factory(self.solver_factory)
        if self.mp_context != "fork":
            try:
                pickle.dumps(factory)
            except Exception as e:
                raise FactoryError(f"{factory!r} cannot be pickled for '{self.mp_context}' "
                                   f"workers ({e}); use a module-level function",
                                   field="solver_factory") from None
        try:
            ac = resolve_aircraft(self.aircraft)
            check_jsbsim_loads(ac)  # the one load check: JSBSim's own complaint, in a subprocess
        except ValueError as e:
            raise FactoryError(str(e)) from None
        fidelity = self.fidelity or default_fidelity(self.backend)
        method = self.method if self.method is not None else FACTORY_DEFAULT_METHOD.get(self.backend)
        sampling, source = self._settle_sampling(ac, fidelity)
        plan = BuildPlan(config=self, aircraft=ac, fidelity=fidelity, method=method,
                         sampling=sampling, sampling_source=source, solver_factory=factory,
                         randomise=self._load_randomise(ac, fidelity))
        try:  # the solver must build here too, before anything is written
            probe = call_solver_factory(factory, plan.solver_kwargs)
        except (ValueError, ImportError) as e:
            msg = " ".join(str(e).split())
            raise FactoryError(f"cannot build the {self.backend} solver: {msg}") from None
        if sampling.lateral == "coordinated" and not getattr(probe, "supports_turns", True):
            raise FactoryError(f"lateral 'coordinated': the {self.backend} solver of aircraft {ac.name} "
                               f"cannot trim turns (they need an in-house model of the airframe and no "
                               f"engine states)")
        return replace(plan, solver_method=str(getattr(probe, "method", method)), probe_solver=probe)

    def _load_randomise(self, ac: ResolvedAircraft, fidelity: str):
        """The randomisation file checked against the airframe the build flies (its paper
        model for the in-house backend and the paper level)."""
        if self.randomise is None:
            return None
        from ..model.airframe import load_airframe
        from ..randomise import RandomiseError, load_randomise
        try:
            airframe = load_airframe(ac.solver_arg,
                                     fidelity="paper" if self.backend == "inhouse" else fidelity)
        except ValueError as e:
            raise FactoryError(f"aircraft {ac.name} cannot be randomised: {e}", field="randomise") from None
        try:
            return load_randomise(self.randomise, airframe, inhouse=self.backend == "inhouse")
        except RandomiseError as e:
            raise FactoryError(str(e), field="randomise") from None

    def _settle_sampling(self, ac: ResolvedAircraft, fidelity: str) -> tuple[SamplingConfig, dict]:
        """Built-in defaults < the airframe's envelope (JSBSim backend) < the given settings."""
        if isinstance(self.sampling, SamplingConfig):
            return self.sampling, {"base": SAMPLING_BASE_GIVEN, "overridden": []}
        settings = dict(self.sampling or {})
        base: dict[str, Any] = {}
        source: dict[str, Any] = {"base": SAMPLING_BASE_DEFAULTS}
        if self.backend == "jsbsim":
            try:
                env = default_envelope(ac, fidelity=fidelity)
            except ValueError as e:
                raise FactoryError(f"aircraft {ac.name}: no default sampling envelope: {e}") from None
            if env is not None:
                base, notes = split_envelope(env)
                source = {"base": SAMPLING_BASE_ENVELOPE, "envelope": base, "envelope_notes": notes}
        source["overridden"] = sorted(settings)
        try:
            return SamplingConfig.from_dict({**base, **settings}), source
        except ValueError as e:
            raise FactoryError(str(e)) from None

    def make_runner(self):
        """The runner this config asks for (`runner.make_runner`; nothing started yet)."""
        from ..runner import make_runner
        return make_runner(self.runner, workers=self.workers, mp_context=self.mp_context,
                           dask_address=self.dask_address, dask_timeout_s=self.dask_timeout_s)



@dataclass(frozen=True)
class BuildPlan:
    """A resolved `BuildConfig`: the aircraft found and checked, fidelity, method and
    sampling settled, the solver known to build. `manifest()` is what identifies the
    dataset (resume refuses parts of another); `config_hash` its sha256."""

    config: BuildConfig
    aircraft: ResolvedAircraft
    fidelity: str
    method: str | None
    sampling: SamplingConfig
    sampling_source: dict[str, Any]
    solver_factory: Callable[..., Any]
    solver_method: str | None = None
    randomise: Any = None        # a `wind_factory.randomise.RandomiseSpec`, or None
    #: the solver `BuildConfig.resolve` built to see that it builds (no trim solved on it):
    #: the command line's one in-process worker solves on it (`cli.local_runner`)
    probe_solver: Any = field(default=None, repr=False, compare=False)

    @property
    def solver_kwargs(self) -> dict[str, Any]:
        return dict(backend=self.config.backend, fidelity=self.fidelity,
                    aircraft=self.aircraft.solver_arg, method=self.method,
                    time_limit_s=self.config.time_limit_s)

    @cached_property
    def paper_variant(self) -> tuple[Path, str] | None:
        """(file, sha256) of the airframe's paper-equivalent model NAME_paper (as for
        maraal), when fidelity is 'paper' and it exists: it is what JSBSim flies then."""
        ac = self.aircraft
        xml = ac.root_dir / "aircraft" / f"{ac.name}_paper" / f"{ac.name}_paper.xml"
        return (xml, file_sha256(xml)) if self.fidelity == "paper" and xml.is_file() else None

    def manifest(self) -> dict[str, Any]:
        c = self.config
        return {
            "schema_version": ds.SCHEMA_VERSION,
            "samples": c.samples, "seed": c.seed, "chunk_size": c.chunk_size,
            "batch_size": c.batch_size, "backend": c.backend, "fidelity": self.fidelity,
            "method": self.method, "time_limit_s": c.time_limit_s,
            "aircraft": self.aircraft.name, "aircraft_sha256": self.aircraft.sha256,
            "paper_variant_sha256": self.paper_variant[1] if self.paper_variant else None,
            "sampling": self.sampling.to_dict(),
            "solver_factory": factory_name(self.solver_factory),
            "solver_scope": c.solver_scope,
            # only when given: a build without it keeps the hash it always had
            **({"randomise_sha256": self.randomise.sha256} if self.randomise is not None else {}),
        }

    @cached_property
    def config_hash(self) -> str:
        return hashlib.sha256(json.dumps(self.manifest(), sort_keys=True).encode()).hexdigest()

    def job(self) -> ChunkJob:
        c = self.config
        return ChunkJob(solver_factory=self.solver_factory, solver_kwargs=self.solver_kwargs,
                        sampling=self.sampling, seed=c.seed, samples=c.samples,
                        chunk_size=c.chunk_size, batch_size=c.batch_size,
                        aircraft=self.aircraft.name, backend=c.backend, fidelity=self.fidelity,
                        solver_scope=c.solver_scope, randomise=self.randomise)

    def default_output_path(self, base: str | Path = "data") -> Path:
        return default_output_path(self.aircraft.name, self.config.backend, self.fidelity,
                                   self.sampling.lateral, self.config.seed, self.config.samples,
                                   base)

