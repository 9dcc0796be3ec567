"""The estimator's frame, inside the model: raw columns in, NED wind out, whatever the axes
the network itself works in (`cnn.inputs` describes the frames).

`FramedEstimator` wraps a network (`cnn.model`, holding its own standardisation) with the
feature map of `cnn.inputs.feature_names` and, for the ``heading`` and ``track`` frames, the
rotation of the estimate back to NED. It is the one implementation of that map: training
prepares its features and frame-axis targets with the same module (in float64), the
exported ONNX / TorchScript graphs contain it (in float32).

Rotation by the frame angle chi (the heading psi, or the track atan2(v_e, v_n)):
``fwd = c n + s e``, ``right = -s n + c e``, and back ``n = c fwd - s right``,
``e = s fwd + c right`` with c = cos chi, s = sin chi (for the track: v_n / v_h, v_e / v_h).
"""
from __future__ import annotations

import torch
from torch import nn

from cnn.inputs import feature_names, resolve_frame

__all__ = ["FramedEstimator", "build_estimator", "is_identity"]

_FRAME_CODE = {"ned": 0, "heading": 1, "track": 2}


def is_identity(columns, frame: str) -> bool:
    """True when the frame changes nothing (``ned`` without a heading column)."""
    return resolve_frame(columns, frame) == "ned" and "psi_rad" not in columns


class FramedEstimator(nn.Module):
    """``forward(x [N, len(columns)] raw SI) -> wind [N, 3] NED m/s``."""

    def __init__(self, columns, frame: str, network: nn.Module) -> None:
        super().__init__()
        columns = list(columns)
        self.frame_name = resolve_frame(columns, frame)
        self.frame = _FRAME_CODE[self.frame_name]
        self.columns = columns
        self.feature_columns = feature_names(columns, self.frame_name)
        replaced = {0: ("psi_rad",), 1: ("v_n_mps", "v_e_mps", "psi_rad"),
                    2: ("v_n_mps", "v_e_mps", "psi_rad")}
        keep = [i for i, c in enumerate(columns) if c not in replaced[self.frame]]
        self.register_buffer("keep", torch.tensor(keep, dtype=torch.long), persistent=False)
        self.i_vn = columns.index("v_n_mps") if "v_n_mps" in columns else -1
        self.i_ve = columns.index("v_e_mps") if "v_e_mps" in columns else -1
        self.i_psi = columns.index("psi_rad") if "psi_rad" in columns else -1
        self.network = network
        self.config = getattr(network, "config", None)

    # -- the feature map and the rotation ------------------------------------------------
    def _rotation(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(cos chi, sin chi) [N] of the frame angle."""
        if self.frame == 1:
            psi = x[:, self.i_psi]
            return torch.cos(psi), torch.sin(psi)
        vn = x[:, self.i_vn]
        ve = x[:, self.i_ve]
        vh = torch.sqrt(vn * vn + ve * ve)
        return vn / vh, ve / vh

    def features(self, x: torch.Tensor) -> torch.Tensor:
        kept = x.index_select(1, self.keep)
        if self.frame == 0:
            if self.i_psi < 0:
                return kept
            psi = x[:, self.i_psi]
            return torch.cat([kept, torch.stack([torch.sin(psi), torch.cos(psi)], 1)], 1)
        c, s = self._rotation(x)
        vn = x[:, self.i_vn]
        ve = x[:, self.i_ve]
        if self.frame == 1:
            return torch.cat([kept, torch.stack([c * vn + s * ve, c * ve - s * vn], 1)], 1)
        vh = torch.sqrt(vn * vn + ve * ve)
        if self.i_psi < 0:
            return torch.cat([kept, vh.unsqueeze(1)], 1)
        psi = x[:, self.i_psi]
        sp, cp = torch.sin(psi), torch.cos(psi)
        return torch.cat([kept, torch.stack([vh, sp * c - cp * s, cp * c + sp * s], 1)], 1)

    def to_frame(self, x: torch.Tensor, wind_ned: torch.Tensor) -> torch.Tensor:
        """NED wind [N, 3] -> the frame's axes (identity for ``ned``)."""
        if self.frame == 0:
            return wind_ned
        c, s = self._rotation(x)
        n, e = wind_ned[:, 0], wind_ned[:, 1]
        return torch.stack([c * n + s * e, c * e - s * n, wind_ned[:, 2]], 1)

    def from_frame(self, x: torch.Tensor, wind: torch.Tensor) -> torch.Tensor:
        if self.frame == 0:
            return wind
        c, s = self._rotation(x)
        f, r = wind[:, 0], wind[:, 1]
        return torch.stack([c * f - s * r, s * f + c * r, wind[:, 2]], 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.from_frame(x, self.network(self.features(x)))

    # -- what the export and training code ask of a model ----------------------------------
    @property
    def groups(self) -> int:
        return int(self.network.groups)

    @property
    def matmul_layout(self) -> bool:
        return bool(self.network.matmul_layout)

    @torch.jit.ignore
    def set_matmul_layout(self, on: bool = True) -> None:
        self.network.set_matmul_layout(on)


def build_estimator(columns, frame: str, network: nn.Module) -> nn.Module:
    """``network`` itself when the frame changes nothing (the paper's set), else a
    `FramedEstimator` around it."""
    if is_identity(columns, frame):
        return network
    return FramedEstimator(columns, frame, network)


def _np(model: nn.Module, method: str, *arrays):
    """Apply a `FramedEstimator` method to float64 numpy arrays (identity for a bare network)."""
    import numpy as np

    if not isinstance(model, FramedEstimator):
        return arrays[-1]
    with torch.no_grad():
        out = getattr(model, method)(*(torch.from_numpy(np.ascontiguousarray(a, dtype=np.float64))
                                       for a in arrays))
    return out.numpy()


def features_np(model: nn.Module, x):
    """The network's features [N, F] for raw inputs x [N, k] (float64)."""
    return _np(model, "features", x)


def to_frame_np(model: nn.Module, x, wind_ned):
    """NED wind [N, 3] in the frame of the rows x (float64)."""
    return _np(model, "to_frame", x, wind_ned)


def from_frame_np(model: nn.Module, x, wind):
    """Frame-axis wind [N, 3] back to NED for the rows x (float64)."""
    return _np(model, "from_frame", x, wind)
