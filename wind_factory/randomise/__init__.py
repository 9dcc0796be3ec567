"""Airframe randomisation: per-sample airframe parameters drawn from a file's distributions
(`spec`), the parameters an airframe has (`parameters`), the one distribution spec shared
with the sensors' per-flight biases (`distribution`).

May import: numpy, `wind_factory.errors`, `fileio`, `xmlfiles`, the JSBSim boundary's pure
parts and `wind_factory.model` (the airframe a draw changes). Not the trims, factory,
flights or learning side.
"""

from .distribution import Distribution, DistributionError
from .parameters import airframe_with, nominal_parameters, physical_range
from .spec import COLUMN_PREFIX, RandomiseError, RandomiseSpec, column_name, load_randomise, parse_randomise

__all__ = ["Distribution", "DistributionError", "airframe_with", "nominal_parameters",
           "physical_range", "COLUMN_PREFIX", "RandomiseError", "RandomiseSpec", "column_name",
           "load_randomise", "parse_randomise"]
