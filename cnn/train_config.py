"""The training run's configuration (`TrainConfig`, checked when made) and its command line
(`build_parser`: every default is a `TrainConfig` field's own; `parse_args`)."""
from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from dataclasses import MISSING, dataclass, fields
from typing import Any

import numpy as np

from cnn.inputs import DEFAULT_INPUT_SET, FRAMES, INPUT_SETS
from cnn.model import ARCHITECTURES, OUTPUT_MODES
from wind_factory.cliargs import Parser, open_fraction, positive_float, positive_int
from wind_factory.errors import InputError

__all__ = ["TrainConfig", "TrainConfigError", "DEFAULTS", "build_parser", "parse_args", "PROG"]

PROG = "wf-train-cnn"


class TrainConfigError(InputError):
    """A `TrainConfig` field out of its range (one line naming the field)."""


def _is_int(v: Any) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, bool)


@dataclass(frozen=True)
class TrainConfig:
    """One training run (the CLI's options, whose defaults are these fields' own). Checked
    when made: `TrainConfigError` names the first field out of range."""
    data: str
    out: str = "runs/cnn"
    epochs: int = 100
    batch_size: int = 50
    lr: float = 1e-3
    seed: int = 0
    outputs: str = "joint"
    arch: str = "cnn"
    inputs: str = DEFAULT_INPUT_SET
    frame: str | None = None  # None: the input set's default
    noise: str = "none"
    noise_seed: int | None = None  # None: --seed
    test_fraction: float = 0.15
    val_fraction: float = 0.15
    threads: int = 1
    aircraft: str | None = None
    backend: str | None = None
    fidelity: str | None = None
    lateral_mode: str | None = None
    figures: bool = True
    export: bool = True
    progress: bool = True

    def __post_init__(self) -> None:
        for name in ("epochs", "batch_size", "threads"):
            v = getattr(self, name)
            if not (_is_int(v) and v >= 1):
                raise TrainConfigError(f"{name}: must be an integer >= 1, got {v!r}")
        for name in ("seed", "noise_seed"):
            v = getattr(self, name)
            if not (_is_int(v) or (v is None and name == "noise_seed")):
                raise TrainConfigError(f"{name}: must be an integer, got {v!r}")
        if not (isinstance(self.lr, (int, float)) and not isinstance(self.lr, bool)
                and math.isfinite(self.lr) and self.lr > 0):
            raise TrainConfigError(f"lr: must be a number > 0, got {self.lr!r}")
        for name in ("test_fraction", "val_fraction"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and 0 < v < 1):
                raise TrainConfigError(f"{name}: must lie in (0, 1), got {v!r}")
        for name, known in (("outputs", OUTPUT_MODES), ("arch", sorted(ARCHITECTURES)),
                            ("inputs", sorted(INPUT_SETS))):
            v = getattr(self, name)
            if v not in known:
                raise TrainConfigError(f"{name}: must be one of {', '.join(known)}, got {v!r}")
        if self.frame is not None and self.frame not in FRAMES:
            raise TrainConfigError(f"frame: must be one of {', '.join(FRAMES)} or None, got {self.frame!r}")


#: the CLI's defaults: `TrainConfig`'s own (the one definition)
DEFAULTS: dict[str, Any] = {f.name: f.default for f in fields(TrainConfig) if f.default is not MISSING}

def build_parser() -> argparse.ArgumentParser:
    """The CLI; every default is `TrainConfig`'s (`DEFAULTS`)."""
    d = DEFAULTS
    p = Parser(prog=PROG, description="Train the paper's 1-D CNN (Table 2) on converged trims, "
                                "evaluate RMSE/MAE in m/s, export ONNX and TorchScript.")
    p.add_argument("--data", required=True, help="trim table (.parquet or .csv) from the dataset factory")
    p.add_argument("--out", default=d["out"], help=f"run folder (default: {d['out']})")
    p.add_argument("--epochs", type=positive_int, default=d["epochs"])
    p.add_argument("--batch-size", type=positive_int, default=d["batch_size"])
    p.add_argument("--lr", type=positive_float, default=d["lr"],
                   help=f"Adam learning rate (default {d['lr']:.0e})".replace("e-0", "e-"))
    p.add_argument("--seed", type=int, default=d["seed"])
    p.add_argument("--outputs", choices=OUTPUT_MODES, default=d["outputs"],
                   help=f"{d['outputs']} (default): one Table 2 network with three outputs; per-component: "
                        "three single-output networks, the paper's single output neuron (3x the "
                        "arithmetic: batch-1 onnxruntime ~25 us instead of ~11 us)")
    p.add_argument("--arch", choices=sorted(ARCHITECTURES), default=d["arch"],
                   help="cnn: Table 2 (default, the reference); mlp: an alternative")
    p.add_argument("--inputs", choices=sorted(INPUT_SETS), default=d["inputs"],
                   help="named input set (cnn.inputs): paper (default, the paper's 8), autopilot (what an "
                        "autopilot logs: TAS, GNSS velocity NED, attitude, heading, altitude, controls), "
                        "autopilot_no_airspeed, autopilot_no_heading, autopilot_turning (autopilot "
                        "plus the gyro rates p, q, r)")
    p.add_argument("--frame", choices=FRAMES, default=d["frame"],
                   help="axes the network estimates the wind in (default: the input set's: ned for paper, "
                        "heading for autopilot, track without a heading); the model rotates back to NED")
    p.add_argument("--noise", default=d["noise"], metavar="NAME|FILE",
                   help="sensor noise profile (wind_factory.sensors: none, typical, conservative, or a TOML "
                        "file): a fresh draw each epoch in training, fixed seeded draws for validation/test")
    p.add_argument("--noise-seed", type=int, default=d["noise_seed"], metavar="S",
                   help="noise seed (default: --seed)")
    p.add_argument("--test-fraction", type=open_fraction, default=d["test_fraction"])
    p.add_argument("--val-fraction", type=open_fraction, default=d["val_fraction"],
                   help="fraction of the non-test samples")
    p.add_argument("--threads", type=positive_int, default=d["threads"],
                   help=f"torch intra-op threads (default {d['threads']})")
    for col in ("aircraft", "backend", "fidelity", "lateral-mode"):
        p.add_argument(f"--{col}", default=d[col.replace("-", "_")],
                       help=f"keep only rows with this {col.replace('-', '_')}")
    p.add_argument("--no-figures", dest="figures", action="store_false", help="skip the PNG figures")
    p.add_argument("--no-export", dest="export", action="store_false", help="skip model.onnx / model.pt")
    p.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")
    return p


def parse_args(argv: Sequence[str] | None = None) -> TrainConfig:
    a = build_parser().parse_args(argv)
    return TrainConfig(**{f.name: getattr(a, f.name) for f in fields(TrainConfig)})
