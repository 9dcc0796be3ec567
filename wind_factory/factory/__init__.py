"""The dataset factory: sampled trims -> one Parquet dataset.

    from wind_factory.factory import BuildConfig, build_dataset
    report = build_dataset(BuildConfig(samples=1000, backend="inhouse"), "data/x.parquet")

Modules: `config` (BuildConfig, BuildPlan: what is built), `sampling` (specs per sample),
`aircraft` (finding and checking an airframe), `work` (a chunk of samples -> rows),
`parts` (the parts folder), `provenance` (metadata), `report` (the summary), `build`
(orchestration), `cli` (``wf-build-dataset``). Chunks run on a `wind_factory.runner`.

May import: `wind_factory.trim`, `jsbsim`, `model`, `randomise`, `dataset`, `runner`
(where chunks run), `versions`, `errors`, `fileio`, `cliargs`. Never the flights or the
learning side.
"""

from __future__ import annotations

import importlib
from typing import Any

#: what this package exports -> the module that defines it, imported at first use: a worker
#: that unpickles a `work.ChunkJob` imports `work` and what it needs, not the builder, the
#: parts folder or polars
_EXPORTS = {
    "BuildFailed": "..errors",
    "ResolvedAircraft": ".aircraft", "resolve_aircraft": ".aircraft",
    "available_aircraft": ".aircraft", "check_jsbsim_loads": ".aircraft",
    "build_dataset": ".build",
    "BuildConfig": ".config", "BuildPlan": ".config", "FactoryError": ".config",
    "default_output_path": ".config",
    "parts_dir_for": ".parts",
    "BuildReport": ".report", "WindBin": ".report",
    "SamplingConfig": ".sampling", "load_config_toml": ".sampling", "sample_spec": ".sampling",
    "sample_specs": ".sampling",
}

__all__ = ["BuildConfig", "BuildPlan", "build_dataset", "BuildReport", "BuildFailed",
           "FactoryError", "WindBin", "default_output_path", "parts_dir_for",
           "SamplingConfig", "load_config_toml", "sample_spec", "sample_specs",
           "ResolvedAircraft", "resolve_aircraft", "available_aircraft", "check_jsbsim_loads"]


def __getattr__(name: str) -> Any:
    where = _EXPORTS.get(name)
    if where is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(where, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
