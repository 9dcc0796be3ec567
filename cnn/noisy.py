"""Noisy views of the train / validation / test parts of a trim table.

The noise comes from `wind_factory.sensors.apply_noise` with a seed derived from the noise
seed and a label (`wind_factory.sensors.derive_seed`): ``("train", epoch)`` for the
training draw of each epoch (augmentation: fresh noise every epoch), ``("val",)`` and
``("test",)`` for the fixed evaluation draws. The split is by ``sample_id`` and the draws
are keyed by ``sample_id``, so no test row ever sees a training draw.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import polars as pl

from wind_factory.sensors import NoiseProfile, apply_noise, derive_seed, load_profile, noised_columns

__all__ = ["NoisySplit", "EXTRA_COLUMNS", "unperturbed_inputs"]

#: Columns read beside an input set when present: what the noise acts on or re-derives,
#: what the classical estimators and the reports need.
EXTRA_COLUMNS: tuple[str, ...] = (
    "airspeed_mps", "v_n_mps", "v_e_mps", "v_d_mps", "phi_rad", "theta_rad", "psi_rad", "altitude_m",
    "elevator_rad", "aileron_rad", "rudder_rad", "throttle", "gamma_rad", "track_rad", "ground_speed_mps",
    "u_b_mps", "v_b_mps", "w_b_mps", "alpha_rad", "beta_rad", "lateral_mode", "aircraft", "backend",
    "fidelity")

_DERIVED_FROM = {"gamma_rad": ("v_n_mps", "v_e_mps", "v_d_mps"), "track_rad": ("v_n_mps", "v_e_mps"),
                 "ground_speed_mps": ("v_n_mps", "v_e_mps", "v_d_mps"),
                 "u_b_mps": ("v_n_mps", "phi_rad"), "v_b_mps": ("v_n_mps", "phi_rad"),
                 "w_b_mps": ("v_n_mps", "phi_rad")}


def unperturbed_inputs(frame: pl.DataFrame, profile: NoiseProfile, columns) -> list[str]:
    """Input columns a non-zero profile leaves untouched in ``frame`` (neither noised nor
    re-derived from noised columns): worth a note, the estimate would be over-optimistic."""
    if profile.is_zero():
        return []
    noised = set(noised_columns(frame, profile))
    return [c for c in columns if c not in noised
            and not (c in _DERIVED_FROM and any(s in noised for s in _DERIVED_FROM[c]))]


@dataclass
class NoisySplit:
    parts: dict[str, pl.DataFrame]
    profile: NoiseProfile
    seed: int
    scale: float = 1.0
    _cache: dict = field(default_factory=dict, repr=False)

    @classmethod
    def from_frame(cls, frame: pl.DataFrame, masks: dict, profile, seed: int,
                   scale: float = 1.0) -> "NoisySplit":
        return cls({k: frame.filter(pl.Series(m)) for k, m in masks.items()}, load_profile(profile),
                   int(seed), float(scale))

    def frame(self, part: str, *labels, scale: float | None = None) -> pl.DataFrame:
        """Part ``part`` with the noise of draw ``labels`` (default: the part's name) at
        ``scale`` (default: the split's); the noise-free part when the noise is zero."""
        labels = labels or (part,)
        scale = self.scale if scale is None else float(scale)
        if self.profile.is_zero() or scale == 0.0:
            return self.parts[part]
        key = (part, labels, scale)
        if key not in self._cache:
            out = apply_noise(self.parts[part], self.profile, derive_seed(self.seed, *labels), scale=scale)
            if labels[0] == "train" and len(labels) > 1:
                return out  # per-epoch training draws are not kept
            self._cache[key] = out
        return self._cache[key]

    def describe(self) -> dict:
        return {"profile": self.profile.name, "path": self.profile.path, "seed": self.seed,
                "scale": self.scale,
                "train": "fresh draw each epoch, seed derive_seed(seed, 'train', epoch)",
                "eval": "fixed draws, seeds derive_seed(seed, 'val') and derive_seed(seed, 'test')",
                "terms": self.profile.to_dict()["terms"]}
