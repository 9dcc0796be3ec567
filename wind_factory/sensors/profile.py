"""Sensor noise profiles: what each logged signal's error is, and where the figure comes from.

A profile is a TOML file: ``name``, ``description``, then one table per measured column
(`PERTURBABLE_COLUMNS`, the dataset's / flight log's column names) holding up to three terms,
each a standard deviation with its ``source`` (required: a figure without a source is
refused)::

    [airspeed_mps]
    white = { sigma = 0.08, source = "..." }     # per sample
    scale = { sigma = 0.01, source = "..." }     # per flight: x (1 + b), b ~ N(0, 0.01^2) truncated at 3 sd

    [psi_rad]
    white  = { sigma_deg = 0.03, source = "..." }
    offset = { sigma_deg = 1.0,  source = "..." } # per flight: x + b

``sigma`` is in the column's unit (``scale`` is dimensionless); ``sigma_deg`` may replace it
for a ``*_rad`` column. The per-flight terms are the per-flight part of the airframe
randomisation's spread (`NoiseTerm.bias`: one distribution spec and one draw code,
`wind_factory.randomise.distribution`). The profiles shipped with the package: `BUNDLED` (``none``,
``typical``, ``conservative``); any other ``.toml`` file is accepted by path.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path
from typing import Any, Iterable

from ..errors import InputError
from ..fileio import TomlMessages, read_toml
from ..randomise.distribution import Distribution

#: The signals a profile may perturb: what an autopilot logs (and the trim dataset holds).
#: A flight log measures these and more (`flight.log.MEASURED_COLUMNS`: gyro rates, commands).
PERTURBABLE_COLUMNS: tuple[str, ...] = (
    "airspeed_mps", "v_n_mps", "v_e_mps", "v_d_mps", "phi_rad", "theta_rad", "psi_rad",
    "altitude_m", "elevator_rad", "aileron_rad", "rudder_rad", "throttle")
#: white: independent per sample; offset: one additive bias per flight; scale: one
#: multiplicative bias per flight (x -> x (1 + b)).
KINDS: tuple[str, ...] = ("white", "offset", "scale")
BUNDLED: tuple[str, ...] = ("none", "typical", "conservative")
DEFAULT_PROFILE = "typical"


class NoiseProfileError(InputError):
    """A profile that cannot be used; the message is one line naming the problem."""


@dataclass(frozen=True)
class NoiseTerm:
    column: str
    kind: str          # one of KINDS
    sigma: float       # SI unit of the column (rad for *_rad); dimensionless for 'scale'
    source: str

    @property
    def bias(self) -> Distribution | None:
        """A per-flight term (offset, scale) as the airframe randomisation's distribution
        spec (`wind_factory.randomise.distribution`): the same draw code gives both the
        airframe's per-sample parameters and the sensors' per-flight biases (issue 13 item
        3). ``sigma`` stands for a normal truncated at 3 sd: offset N(0, sigma^2) (x + b),
        scale N(1, sigma^2) (x * (1 + b)). None for a white term."""
        if self.kind == "offset":
            return Distribution("normal", "offset", (0.0, self.sigma))
        if self.kind == "scale":
            return Distribution("normal", "scale", (1.0, self.sigma))
        return None


@dataclass(frozen=True)
class NoiseProfile:
    name: str
    description: str
    terms: tuple[NoiseTerm, ...]
    path: str | None = None

    def sigma(self, column: str, kind: str) -> float:
        """The standard deviation of one term (0 when the profile has none)."""
        return sum(t.sigma for t in self.terms if t.column == column and t.kind == kind)

    def term(self, column: str, kind: str) -> NoiseTerm:
        """The profile's term of one column and kind (sigma 0 when it has none)."""
        return next((t for t in self.terms if t.column == column and t.kind == kind),
                    NoiseTerm(column, kind, 0.0, "none"))

    @property
    def columns(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(t.column for t in self.terms))

    def is_zero(self) -> bool:
        return all(t.sigma == 0.0 for t in self.terms)

    def scaled(self, factor: float) -> "NoiseProfile":
        """Every standard deviation times ``factor`` (>= 0)."""
        if not (factor >= 0 and math.isfinite(factor)):
            raise NoiseProfileError(f"noise scale must be a finite number >= 0, got {factor}")
        return replace(self, terms=tuple(replace(t, sigma=t.sigma * factor) for t in self.terms))

    def total_sigma(self, column: str, value=None):
        """Standard deviation of one sample's error when every sample is its own flight
        (white, offset and scale combined: sqrt(w^2 + o^2 + (s x)^2)); ``value`` is the true
        value x (array or float), needed only when the column has a scale term."""
        w, o, s = (self.sigma(column, k) for k in KINDS)
        if s == 0.0 or value is None:
            return math.sqrt(w * w + o * o)
        import numpy as np
        x = np.asarray(value, dtype=float)
        return np.sqrt(w * w + o * o + (s * x) ** 2)

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "description": self.description, "path": self.path,
                "terms": [{"column": t.column, "kind": t.kind, "sigma": t.sigma, "source": t.source}
                          for t in self.terms]}


def _term(column: str, kind: str, spec: Any, where: str) -> NoiseTerm:
    if not isinstance(spec, dict):
        raise NoiseProfileError(f"{where}: [{column}].{kind} must be a table "
                                f"{{ sigma = ..., source = \"...\" }}")
    unknown = sorted(set(spec) - {"sigma", "sigma_deg", "source"})
    if unknown:
        raise NoiseProfileError(f"{where}: [{column}].{kind}: unknown key(s) {', '.join(unknown)}")
    has = [k for k in ("sigma", "sigma_deg") if k in spec]
    if len(has) != 1:
        raise NoiseProfileError(f"{where}: [{column}].{kind} needs exactly one of sigma, sigma_deg")
    if has[0] == "sigma_deg" and (not column.endswith("_rad") or kind == "scale"):
        raise NoiseProfileError(f"{where}: [{column}].{kind}: sigma_deg is only for an offset or "
                                f"white term of a *_rad column")
    value = spec[has[0]]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
        raise NoiseProfileError(f"{where}: [{column}].{kind}.{has[0]} must be a number >= 0, got {value!r}")
    source = spec.get("source")
    if not isinstance(source, str) or not source.strip():
        raise NoiseProfileError(f"{where}: [{column}].{kind} has no source: every standard deviation "
                                f"must say where it comes from")
    sigma = math.radians(value) if has[0] == "sigma_deg" else float(value)
    return NoiseTerm(column, kind, sigma, source.strip())


def profile_from_dict(doc: dict[str, Any], *, where: str = "profile", path: str | None = None) -> NoiseProfile:
    """Validate a parsed TOML document (see the module docstring)."""
    name = doc.get("name")
    if not isinstance(name, str) or not name:
        raise NoiseProfileError(f"{where}: missing 'name'")
    description = doc.get("description", "")
    if not isinstance(description, str):
        raise NoiseProfileError(f"{where}: 'description' must be a string")
    terms = []
    for column, table in doc.items():
        if column in ("name", "description"):
            continue
        if column not in PERTURBABLE_COLUMNS:
            raise NoiseProfileError(f"{where}: unknown column {column!r} "
                                    f"(a profile may perturb: {', '.join(PERTURBABLE_COLUMNS)})")
        if not isinstance(table, dict):
            raise NoiseProfileError(f"{where}: [{column}] must be a table of terms ({', '.join(KINDS)})")
        bad = sorted(set(table) - set(KINDS))
        if bad:
            raise NoiseProfileError(f"{where}: [{column}]: unknown term(s) {', '.join(bad)} "
                                    f"(known: {', '.join(KINDS)})")
        terms += [_term(column, kind, table[kind], where) for kind in KINDS if kind in table]
    return NoiseProfile(name=name, description=description, terms=tuple(terms), path=path)


_TOML_MESSAGES = TomlMessages(missing="noise profile file not found: {path}",
                              unreadable="cannot read noise profile {path}: {reason}")


def _read(path: Path, where: str) -> NoiseProfile:
    doc = read_toml(path, error=NoiseProfileError, where=where, messages=_TOML_MESSAGES)
    return profile_from_dict(doc, where=where, path=str(path))


def load_profile(name_or_path: "str | os.PathLike | NoiseProfile") -> NoiseProfile:
    """A bundled profile by name (`BUNDLED`) or a TOML file by path. Raises
    `NoiseProfileError` (one line) for an unknown name, a missing or invalid file."""
    if isinstance(name_or_path, NoiseProfile):
        return name_or_path
    text = os.fspath(name_or_path)
    if text in BUNDLED:
        res = resources.files("wind_factory.sensors") / "profiles" / f"{text}.toml"
        with resources.as_file(res) as p:
            return _read(Path(p), f"noise profile {text!r}")
    p = Path(text)
    if p.suffix.lower() == ".toml" or p.exists():
        return _read(p, str(p))
    raise NoiseProfileError(f"unknown noise profile {text!r} (bundled: {', '.join(BUNDLED)}; "
                            f"or a path to a .toml file)")


def profile_names() -> Iterable[str]:
    return BUNDLED
