"""Sampling of trim specs (paper Section 2.3, made explicit where the paper is silent).

Per sample i, independently, from its own generator
``np.random.Generator(np.random.Philox(key=[seed, i]))`` (so sample i is the same whatever
the number of workers, the chunking, or the number of samples), seven uniforms are drawn
in this fixed order and scaled:

  V        ~ U[airspeed_range_mps]                   true airspeed [m/s]      (20, 35)
  h        ~ U[altitude_range_m]                     altitude ASL [m]         (100, 2000)
  gamma    ~ U[gamma_range_deg], stored in radians   ground-referenced        (-10, +10) deg
  W_h      ~ U[0, wind_h_max_mps]                    horizontal wind speed    10 m/s
  chi_w    ~ U[wind_direction_range_deg)             direction the air moves TOWARD,
                                                     clockwise from north     [0, 360) deg
  W_d      ~ U[-wind_v_max_mps, +wind_v_max_mps]     vertical wind, NED down  2 m/s
  chi      ~ U[0, 2 pi) if track_mode == 'uniform', else track_deg (default 0)
                                                     ground track [rad] (= heading in
                                                     sideslip mode)

  wind_ned = (W_h cos chi_w, W_h sin chi_w, W_d)

The seventh draw is made even for a fixed track, so switching the track mode changes
nothing else. An eighth is drawn only for turns (lateral 'coordinated'; Philox's stream
gives the same first seven either way, so straight specs are unchanged):

  omega    ~ U[turn_rate_range_degps], stored in rad/s   heading rate, + turns right

and a turn's spec holds gamma as the air-relative flight-path angle (`gamma_air_rad`) and
chi as its heading (`heading_rad`): the ground gamma and track result.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from ..fileio import TomlMessages, read_toml
from ..trim.spec import ALTITUDE_RANGE_M, LATERAL_MODES, TrimSpec

#: Cranfield University (the paper's institution)
DEFAULT_LATITUDE_DEG = 52.07
DEFAULT_LONGITUDE_DEG = -0.63

TRACK_MODES = ("fixed", "uniform")
#: Sampling keys of schema version 1 (they held the ground track under a heading name).
LEGACY_KEYS = {"heading_mode": "track_mode", "heading_deg": "track_deg"}
N_DRAWS = 7
#: |turn rate| a sampling range may ask for [deg/s] (TrimSpec allows 1 rad/s)
MAX_TURN_RATE_DEGPS = 45.0


@dataclass(frozen=True)
class SamplingConfig:
    """Ranges are closed [lo, hi] pairs (lo == hi allowed: a constant). Units in the names."""

    airspeed_range_mps: tuple[float, float] = (20.0, 35.0)
    altitude_range_m: tuple[float, float] = (100.0, 2000.0)
    gamma_range_deg: tuple[float, float] = (-10.0, 10.0)
    wind_h_max_mps: float = 10.0
    wind_direction_range_deg: tuple[float, float] = (0.0, 360.0)
    wind_v_max_mps: float = 2.0
    track_mode: str = "fixed"
    track_deg: float = 0.0
    lateral: str = "sideslip"
    latitude_deg: float = DEFAULT_LATITUDE_DEG
    longitude_deg: float = DEFAULT_LONGITUDE_DEG
    turn_rate_range_degps: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name.endswith(("_range_mps", "_range_m", "_range_deg", "_range_degps")):
                try:
                    lo, hi = (float(x) for x in v)
                except (TypeError, ValueError):
                    raise ValueError(f"{f.name}: expected two numbers [lo, hi], got {v!r}") from None
                object.__setattr__(self, f.name, (lo, hi))
            elif f.name in ("track_mode", "lateral"):
                if not isinstance(v, str):
                    raise ValueError(f"{f.name}: expected a string, got {v!r}")
            else:
                try:
                    object.__setattr__(self, f.name, float(v))
                except (TypeError, ValueError):
                    raise ValueError(f"{f.name}: expected a number, got {v!r}") from None
        self.validate()

    def validate(self) -> None:
        """ValueError naming the first bad setting."""
        for name in ("airspeed_range_mps", "altitude_range_m", "gamma_range_deg",
                     "wind_direction_range_deg", "turn_rate_range_degps"):
            lo, hi = getattr(self, name)
            if not (math.isfinite(lo) and math.isfinite(hi)):
                raise ValueError(f"{name}: range must be finite, got [{lo}, {hi}]")
            if lo > hi:
                raise ValueError(f"{name}: inverted range [{lo}, {hi}] (lo must be <= hi)")
        for name in ("wind_h_max_mps", "wind_v_max_mps", "track_deg", "latitude_deg",
                     "longitude_deg"):
            v = getattr(self, name)
            if not math.isfinite(v):
                raise ValueError(f"{name}: must be finite, got {v}")
        if self.airspeed_range_mps[0] <= 0:
            raise ValueError(f"airspeed_range_mps: must be > 0 m/s, got {list(self.airspeed_range_mps)}")
        lo, hi = self.altitude_range_m
        if lo < ALTITUDE_RANGE_M[0] or hi > ALTITUDE_RANGE_M[1]:
            raise ValueError(f"altitude_range_m: must lie in [{ALTITUDE_RANGE_M[0]:g}, "
                             f"{ALTITUDE_RANGE_M[1]:g}] m, got [{lo}, {hi}]")
        lo, hi = self.gamma_range_deg
        if lo <= -90 or hi >= 90:
            raise ValueError(f"gamma_range_deg: must lie in (-90, 90) deg, got [{lo}, {hi}]")
        if self.wind_h_max_mps < 0:
            raise ValueError(f"wind_h_max_mps: inverted range [0, {self.wind_h_max_mps}] (must be >= 0)")
        if self.wind_v_max_mps < 0:
            raise ValueError(f"wind_v_max_mps: inverted range [{-self.wind_v_max_mps}, "
                             f"{self.wind_v_max_mps}] (must be >= 0)")
        if self.track_mode not in TRACK_MODES:
            raise ValueError(f"track_mode: must be one of {TRACK_MODES}, got {self.track_mode!r}")
        if self.lateral not in LATERAL_MODES:
            raise ValueError(f"lateral: must be one of {LATERAL_MODES}, got {self.lateral!r}")
        lo, hi = self.turn_rate_range_degps
        if max(abs(lo), abs(hi)) > MAX_TURN_RATE_DEGPS:
            raise ValueError(f"turn_rate_range_degps: must lie in [-{MAX_TURN_RATE_DEGPS:g}, "
                             f"{MAX_TURN_RATE_DEGPS:g}] deg/s, got [{lo}, {hi}]")
        if (lo, hi) != (0.0, 0.0) and self.lateral != "coordinated":
            raise ValueError(f"turn_rate_range_degps: turns need lateral 'coordinated' (beta = 0, bank "
                             f"free), not {self.lateral!r}")
        if not -90 <= self.latitude_deg <= 90:
            raise ValueError(f"latitude_deg: must be in [-90, 90], got {self.latitude_deg}")
        if not -180 <= self.longitude_deg <= 360:
            raise ValueError(f"longitude_deg: must be in [-180, 360], got {self.longitude_deg}")

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "SamplingConfig":
        d = {LEGACY_KEYS.get(k, k): v for k, v in d.items()}
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise ValueError(f"sampling config: unknown key(s) {', '.join(unknown)} "
                             f"(known: {', '.join(sorted(known))})")
        return cls(**dict(d))

    def updated(self, **changes: Any) -> "SamplingConfig":
        return replace(self, **{k: v for k, v in changes.items() if v is not None})


_TOML_MESSAGES = TomlMessages(missing="{where}: no such file: {path}",
                              invalid="{where}: {path}: invalid TOML: {reason}",
                              unreadable="{where}: cannot read {path}: {reason}")


def load_config_toml(path: str | Path) -> dict[str, Any]:
    """Read a sampling config TOML: `SamplingConfig` field names, at top level or under a
    ``[sampling]`` table. Returns the raw dict (validated by `SamplingConfig.from_dict`)."""
    doc = read_toml(path, error=ValueError, where="--config", messages=_TOML_MESSAGES)
    if "sampling" in doc and isinstance(doc["sampling"], dict):
        rest = {k: v for k, v in doc.items() if k != "sampling"}
        if rest:
            raise ValueError(f"--config: {path}: keys outside [sampling]: {', '.join(sorted(rest))}")
        doc = doc["sampling"]
    SamplingConfig.from_dict(doc)  # validate now, for a message naming the file's key
    return dict(doc)


def sample_generator(seed: int, sample_id: int) -> np.random.Generator:
    """The generator for one sample: depends only on (seed, sample_id)."""
    return np.random.Generator(np.random.Philox(key=np.array([seed, sample_id], dtype=np.uint64)))


class _Draws:
    """Sample draws from one reused Philox, its state set to what ``Philox(key=[seed, i])``
    starts from (counter 0, empty buffer) before each sample: the same numbers as
    `sample_generator` (tests/test_factory_sampling.py compares them), ~1.5 us a sample
    instead of ~16 us for a new bit generator."""

    def __init__(self) -> None:
        self.bits = np.random.Philox(key=np.zeros(2, dtype=np.uint64))
        self.gen = np.random.Generator(self.bits)
        self.zeros = np.zeros(4, dtype=np.uint64)

    def uniforms(self, seed: int, sample_id: int, n: int) -> list[float]:
        z = self.zeros
        self.bits.state = {"bit_generator": "Philox",
                           "state": {"counter": z, "key": np.array([seed, sample_id], dtype=np.uint64)},
                           "buffer": z, "buffer_pos": 4, "has_uint32": 0, "uinteger": 0}
        return self.gen.random(n).tolist()


def _scale(u: float, lo: float, hi: float) -> float:
    return lo + (hi - lo) * u


def sample_spec(cfg: SamplingConfig, seed: int, sample_id: int, draws: _Draws | None = None) -> TrimSpec:
    turning = cfg.lateral == "coordinated"
    u = (draws or _Draws()).uniforms(seed, sample_id, N_DRAWS + 1 if turning else N_DRAWS)
    v = _scale(u[0], *cfg.airspeed_range_mps)
    h = _scale(u[1], *cfg.altitude_range_m)
    gamma = math.radians(_scale(u[2], *cfg.gamma_range_deg))
    wh = _scale(u[3], 0.0, cfg.wind_h_max_mps)
    chi = math.radians(_scale(u[4], *cfg.wind_direction_range_deg))
    wd = _scale(u[5], -cfg.wind_v_max_mps, cfg.wind_v_max_mps)
    if cfg.track_mode == "uniform":
        track = 2.0 * math.pi * u[6]
    else:
        track = math.radians(cfg.track_deg)
    if turning:
        return TrimSpec(airspeed_mps=v, altitude_m=h, gamma_air_rad=gamma, heading_rad=track,
                        turn_rate_radps=math.radians(_scale(u[7], *cfg.turn_rate_range_degps)),
                        wind_ned_mps=(wh * math.cos(chi), wh * math.sin(chi), wd),
                        lateral=cfg.lateral, latitude_deg=cfg.latitude_deg,
                        longitude_deg=cfg.longitude_deg)
    return TrimSpec(airspeed_mps=v, altitude_m=h, gamma_rad=gamma, track_rad=track,
                    wind_ned_mps=(wh * math.cos(chi), wh * math.sin(chi), wd),
                    lateral=cfg.lateral, latitude_deg=cfg.latitude_deg,
                    longitude_deg=cfg.longitude_deg)


def sample_specs(cfg: SamplingConfig, seed: int, sample_ids: Iterable[int]) -> list[TrimSpec]:
    draws = _Draws()
    return [sample_spec(cfg, seed, int(i), draws) for i in sample_ids]
