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

from ..errors import BuildFailed
from .aircraft import ResolvedAircraft, available_aircraft, check_jsbsim_loads, resolve_aircraft
from .build import build_dataset
from .config import BuildConfig, BuildPlan, FactoryError, default_output_path
from .parts import parts_dir_for
from .report import BuildReport, WindBin
from .sampling import SamplingConfig, load_config_toml, sample_spec, sample_specs

__all__ = ["BuildConfig", "BuildPlan", "build_dataset", "BuildReport", "BuildFailed",
           "FactoryError", "WindBin", "default_output_path", "parts_dir_for",
           "SamplingConfig", "load_config_toml", "sample_spec", "sample_specs",
           "ResolvedAircraft", "resolve_aircraft", "available_aircraft", "check_jsbsim_loads"]
