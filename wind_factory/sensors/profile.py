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
for a ``*_rad`` column (deg/s for a ``*_radps`` one). The per-flight terms are the per-flight
part of the airframe randomisation's spread (`NoiseTerm.bias`: one distribution spec and one draw code,
`wind_factory.randomise.distribution`). The profiles shipped with the package: `BUNDLED` (``none``,
``typical``, ``conservative``, ``field``); any other ``.toml`` file is accepted by path.

Field terms (`FIELD_KINDS`; the ``field`` profile uses them; `sensors.field` applies them,
after the three terms above)::

    [airspeed_mps]
    uniform_scale = { low = 0.75, high = 1.25, source = "..." }  # per flight: x u, u ~ U[low, high]
    [v_n_mps]
    gauss_markov = { sigma = 0.15, tau_s = 5.0, source = "..." } # first-order Gauss-Markov error
    sampling = { rate_hz = 5.0, latency_low_s = 0.1, latency_high_s = 0.2, source = "..." }

``gauss_markov``: stationary standard deviation ``sigma`` (or ``sigma_deg``), correlation
time ``tau_s``: e_k = a e_(k-1) + sigma sqrt(1 - a^2) n_k, a = exp(-dt / tau), started
stationary, dt the flight's median sample interval (rows each their own flight, as trims:
one stationary draw). ``sampling``: the column comes from a sensor at ``rate_hz`` whose
reading reaches the log ``latency`` later (per flight ~ U[low, high]; columns with the same
sampling table share one draw: one receiver), held between fixes: at log time t the value
is the (noisy) signal at the last fix time floor((t - latency) rate) / rate; needs a
``time_s`` column (a frame without one, a trim dataset, is left as it is: a steady trim is
unchanged by a delay). Gyro columns ``p/q/r_radps`` (`RATE_COLUMNS`) may carry terms too.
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

#: The signals every profile may perturb: what an autopilot logs (and the trim dataset holds);
#: the gyro rates (`RATE_COLUMNS`) too. A flight log measures these and its commands
#: (`flight.log.MEASURED_COLUMNS`).
PERTURBABLE_COLUMNS: tuple[str, ...] = (
    "airspeed_mps", "v_n_mps", "v_e_mps", "v_d_mps", "phi_rad", "theta_rad", "psi_rad",
    "altitude_m", "elevator_rad", "aileron_rad", "rudder_rad", "throttle")
#: white: independent per sample; offset: one additive bias per flight; scale: one
#: multiplicative bias per flight (x -> x (1 + b)).
KINDS: tuple[str, ...] = ("white", "offset", "scale")
#: gyro rates: measured columns of a flight log (and of turning trims), not of every frame
RATE_COLUMNS: tuple[str, ...] = ("p_radps", "q_radps", "r_radps")
#: the field terms (see the module docstring) and the keys each takes besides ``source``
FIELD_KINDS: dict[str, tuple[str, ...]] = {"uniform_scale": ("low", "high"),
                                           "gauss_markov": ("sigma", "tau_s"),
                                           "sampling": ("rate_hz", "latency_low_s", "latency_high_s")}
BUNDLED: tuple[str, ...] = ("none", "typical", "conservative", "field")
DEFAULT_PROFILE = "typical"


class NoiseProfileError(InputError):
    """A profile that cannot be used; the message is one line naming the problem."""


@dataclass(frozen=True)
class NoiseTerm:
    column: str
    kind: str          # one of KINDS
    sigma: float       # SI unit of the column (rad for *_rad); dimensionless for 'scale'
    source: str
    params: tuple[tuple[str, float], ...] = ()   # a field term's numbers (FIELD_KINDS), SI

    def param(self, key: str) -> float:
        return dict(self.params)[key]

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
        return all(t.sigma == 0.0 and not t.params for t in self.terms)

    def field_terms(self, column: str) -> tuple[NoiseTerm, ...]:
        return tuple(t for t in self.terms if t.column == column and t.kind in FIELD_KINDS)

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


def _number_key(spec: dict, key: str, column: str, kind: str, where: str) -> float:
    v = spec.get(key)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
        raise NoiseProfileError(f"{where}: [{column}].{kind}.{key} must be a number >= 0, got {v!r}")
    return float(v)


def _field_term(column: str, kind: str, spec: Any, where: str) -> NoiseTerm:
    if not isinstance(spec, dict):
        raise NoiseProfileError(f"{where}: [{column}].{kind} must be a table with "
                                f"{', '.join(FIELD_KINDS[kind])} and source")
    keys = set(FIELD_KINDS[kind]) | {"source"}
    if kind == "gauss_markov" and "sigma_deg" in spec:
        if not column.endswith(("_rad", "_radps")):
            raise NoiseProfileError(f"{where}: [{column}].{kind}: sigma_deg is only for a *_rad(ps) column")
        spec = {**spec, "sigma": math.radians(_number_key(spec, "sigma_deg", column, kind, where))}
        spec.pop("sigma_deg")
    unknown = sorted(set(spec) - keys)
    missing = sorted(keys - set(spec))
    if unknown or missing:
        what = f"unknown key(s) {', '.join(unknown)}" if unknown else f"missing {', '.join(missing)}"
        raise NoiseProfileError(f"{where}: [{column}].{kind}: {what}")
    source = spec.get("source")
    if not isinstance(source, str) or not source.strip():
        raise NoiseProfileError(f"{where}: [{column}].{kind} has no source: every figure must say where it "
                                f"comes from")
    params = tuple((k, _number_key(spec, k, column, kind, where)) for k in FIELD_KINDS[kind])
    d = dict(params)
    if kind == "uniform_scale" and not 0 < d["low"] <= d["high"]:
        raise NoiseProfileError(f"{where}: [{column}].{kind}: needs 0 < low <= high")
    if kind == "sampling" and not (d["rate_hz"] > 0 and d["latency_low_s"] <= d["latency_high_s"]):
        raise NoiseProfileError(f"{where}: [{column}].{kind}: needs rate_hz > 0 and latency_low_s <= "
                                f"latency_high_s")
    if kind == "gauss_markov" and not d["tau_s"] > 0:
        raise NoiseProfileError(f"{where}: [{column}].{kind}: tau_s must be > 0")
    # the term's standard deviation (of the scale for uniform_scale; none for sampling)
    sigma = ((d["high"] - d["low"]) / math.sqrt(12.0) if kind == "uniform_scale"
             else d["sigma"] if kind == "gauss_markov" else 0.0)
    return NoiseTerm(column, kind, sigma, source.strip(), params)


def _term(column: str, kind: str, spec: Any, where: str) -> NoiseTerm:
    if kind in FIELD_KINDS:
        return _field_term(column, kind, spec, where)
    if not isinstance(spec, dict):
        raise NoiseProfileError(f"{where}: [{column}].{kind} must be a table "
                                f"{{ sigma = ..., source = \"...\" }}")
    unknown = sorted(set(spec) - {"sigma", "sigma_deg", "source"})
    if unknown:
        raise NoiseProfileError(f"{where}: [{column}].{kind}: unknown key(s) {', '.join(unknown)}")
    has = [k for k in ("sigma", "sigma_deg") if k in spec]
    if len(has) != 1:
        raise NoiseProfileError(f"{where}: [{column}].{kind} needs exactly one of sigma, sigma_deg")
    if has[0] == "sigma_deg" and (not column.endswith(("_rad", "_radps")) or kind == "scale"):
        raise NoiseProfileError(f"{where}: [{column}].{kind}: sigma_deg is only for an offset or "
                                f"white term of a *_rad column")
    value = spec[has[0]]
    if (isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value)
            or value < 0):
        raise NoiseProfileError(f"{where}: [{column}].{kind}.{has[0]} must be a number >= 0, got {value!r}")
    source = spec.get("source")
    if not isinstance(source, str) or not source.strip():
        raise NoiseProfileError(f"{where}: [{column}].{kind} has no source: every standard deviation "
                                f"must say where it comes from")
    sigma = math.radians(value) if has[0] == "sigma_deg" else float(value)
    return NoiseTerm(column, kind, sigma, source.strip())


def profile_from_dict(doc: dict[str, Any], *, where: str = "profile",
                      path: str | None = None) -> NoiseProfile:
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
        if column not in PERTURBABLE_COLUMNS + RATE_COLUMNS:
            raise NoiseProfileError(f"{where}: unknown column {column!r} (a profile may perturb: "
                                    f"{', '.join(PERTURBABLE_COLUMNS + RATE_COLUMNS)})")
        if not isinstance(table, dict):
            raise NoiseProfileError(f"{where}: [{column}] must be a table of terms ({', '.join(KINDS)})")
        known = KINDS + tuple(FIELD_KINDS)
        bad = sorted(set(table) - set(known))
        if bad:
            raise NoiseProfileError(f"{where}: [{column}]: unknown term(s) {', '.join(bad)} "
                                    f"(known: {', '.join(known)})")
        terms += [_term(column, kind, table[kind], where) for kind in known if kind in table]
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
