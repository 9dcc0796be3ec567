"""An airframe randomisation file (``build_dataset.py --randomise FILE.toml``): one table
per parameter, keyed by its property path (`parameters`)::

    [randomise."maraal/aero/CD0"]
    dist = "uniform"          # or "normal" (truncated at 3 sd)
    scale = [0.8, 1.2]        # multiply the airframe's value; or offset = [lo, hi]; or value = [lo, hi]

(for ``normal`` the pair is mean and standard deviation; `distribution`). Optional top-level
``description``. Every table is checked against the airframe when the file is loaded: an
unknown property, a bad distribution or a distribution whose support leaves the parameter's
physical range is a `RandomiseError` (one line).

Draws: sample i's values come from its own generator,
``Generator(Philox(key=[seed, i]).jumped(1))`` (the sampling's stream for the spec, jumped
by 2^128 draws, so the two never overlap), one uniform per parameter in the file's order:
sample i depends only on (seed, i) and the file.
"""

from __future__ import annotations

import hashlib
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from ..errors import InputError
from ..fileio import read_toml
from ..model.airframe import Airframe
from .distribution import Distribution, DistributionError
from .parameters import inhouse_field, nominal_parameters, physical_range

#: column name of a drawn parameter in the dataset
COLUMN_PREFIX = "param:"


class RandomiseError(InputError):
    """A randomisation file that cannot be used (one line naming the problem)."""


def column_name(path: str) -> str:
    return COLUMN_PREFIX + path


@dataclass(frozen=True)
class Parameter:
    path: str
    nominal: float
    distribution: Distribution
    physical: tuple[float, float]


@dataclass(frozen=True)
class RandomiseSpec:
    parameters: tuple[Parameter, ...]
    text: str                  # the file's contents, as read
    sha256: str
    path: str | None = None
    description: str = ""

    @property
    def paths(self) -> tuple[str, ...]:
        return tuple(p.path for p in self.parameters)

    @property
    def columns(self) -> tuple[str, ...]:
        return tuple(column_name(p) for p in self.paths)

    def draw(self, seed: int, i: int) -> tuple[tuple[str, float], ...]:
        """Sample i's parameter values, (path, value) in the file's order."""
        rng = np.random.Generator(np.random.Philox(key=[int(seed), int(i)]).jumped(1))
        u = rng.random(len(self.parameters))
        return tuple((p.path, float(p.distribution.draw(p.nominal, ui)))
                     for p, ui in zip(self.parameters, u, strict=True))

    def draw_many(self, seed: int, ids: Iterable[int]) -> list[tuple[tuple[str, float], ...]]:
        return [self.draw(seed, i) for i in ids]

    def metadata(self) -> dict[str, Any]:
        return {"path": self.path, "sha256": self.sha256, "contents": self.text,
                "parameters": {p.path: {"nominal": p.nominal, **p.distribution.to_dict(),
                                        "support": list(p.distribution.support(p.nominal))}
                               for p in self.parameters}}


def parse_randomise(text: str, airframe: Airframe, *, where: str = "randomise file",
                    path: str | None = None, inhouse: bool = False) -> RandomiseSpec:
    """Check a randomisation document against ``airframe`` (its nominal values and physical
    ranges). ``inhouse``: refuse parameters the in-house model does not have."""
    doc = read_toml(text=text, error=RandomiseError, where=where)
    extra = sorted(set(doc) - {"randomise", "description"})
    if extra:
        raise RandomiseError(f"{where}: unknown top-level key(s) {', '.join(extra)} "
                             f"(expected [randomise.\"PATH\"] tables)")
    tables = doc.get("randomise")
    if not isinstance(tables, dict) or not tables:
        raise RandomiseError(f"{where}: no [randomise.\"PATH\"] table")
    nominal = nominal_parameters(airframe)
    params = []
    for key, table in tables.items():
        if key not in nominal:
            raise RandomiseError(f"{where}: unknown property {key!r}: airframe {airframe.name} declares no "
                                 f"such parameter (its parameters: "
                                 f"`wind_factory.randomise.nominal_parameters`)")
        if inhouse and inhouse_field(key) is None:
            raise RandomiseError(f"{where}: {key!r}: the in-house model has no such parameter")
        try:
            dist = Distribution.from_table(table, f"{where}: [randomise.\"{key}\"]")
        except DistributionError as e:
            raise RandomiseError(str(e)) from None
        lo, hi = physical_range(key, airframe)
        s_lo, s_hi = dist.support(nominal[key])
        if s_lo < lo or s_hi > hi or not (math.isfinite(s_lo) and math.isfinite(s_hi)):
            raise RandomiseError(f"{where}: [randomise.\"{key}\"] reaches [{s_lo:g}, {s_hi:g}], outside the "
                                 f"physical range [{lo:g}, {hi:g}] (nominal {nominal[key]:g})")
        params.append(Parameter(key, nominal[key], dist, (lo, hi)))
    desc = doc.get("description", "")
    return RandomiseSpec(parameters=tuple(params), text=text,
                         sha256=hashlib.sha256(text.encode()).hexdigest(), path=path,
                         description=desc if isinstance(desc, str) else "")


def load_randomise(file: str | os.PathLike, airframe: Airframe, *, inhouse: bool = False) -> RandomiseSpec:
    p = Path(file)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise RandomiseError(f"randomise file not found: {p}") from None
    except (OSError, UnicodeDecodeError) as e:
        raise RandomiseError(f"cannot read randomise file {p}: {e}") from None
    return parse_randomise(text, airframe, where=str(p), path=str(p), inhouse=inhouse)
