"""The windowed 1-D CNN: the paper's Fig. 3 taken literally - each input variable with
"n number of samples", the filters traversing the time axis - on windows of a flight log.

Input: raw SI ``[N, C, n]``, the columns `WINDOW_COLUMNS` (what a fixed-wing autopilot
logs: the issue-11 ``autopilot`` input set) over n samples at the model's rate. Output: the
steady wind NED ``[N, 3]`` [m/s].

Inside ``forward``, in this order (all exportable to ONNX):

1. **heading frame**: the window's mean heading psi_bar (from the mean of cos psi, sin psi)
   turns the ground velocity into (along the nose, to its right); the heading enters as
   sin and cos of (psi - psi_bar). A steady flight does not depend on its heading once the
   wind turns with it, so the estimate is heading-equivariant by construction (the trims'
   ``heading`` frame of issue 11, here per window).
2. **the wind triangle as the prior**: the window mean of ``v_ground - V x_body`` (alpha =
   beta = 0) in the heading frame; the network estimates the *correction* to it (mostly
   V sin alpha in the vertical, which the controls, airspeed and altitude carry: alpha is
   what the lift needs). A network that learns nothing reproduces the wind triangle.
3. standardisation (training-split statistics, buffers), then the convolutions along time
   (ReLU), a global average over time, dense layers, the correction in the heading frame,
   rotated back to NED with psi_bar.

The network corrects all three components: the triangle is its input and its prior, not
its output. Horizontally the triangle's errors on a steady straight piece come from
per-flight sensor biases (a 1 deg heading offset is 0.44 m/s across the track at 25 m/s; a
1 % airspeed scale 0.25 m/s along it) and from the flow angles it assumes zero (against
the steady wind, also from the turbulence's mean); what of them a window shows, the
network may learn
(tests/test_windowed_cnn.py: a pitot mis-scaled in every training window is corrected on
north and east), what it does not show (a bias drawn afresh per flight) it cannot.

`WindowedCNNConfig` defaults: 3 convolutions of kernel 5 (32, 64, 64 filters, strides 1, 2,
2: the receptive field covers 21 samples, 2 s at 10 Hz), a dense 64. Training lives apart
(`evaluation.train_windowed`).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import torch
from torch import nn

__all__ = ["WINDOW_COLUMNS", "WindowedCNNConfig", "WindowedCNN", "N_FEATURES"]

#: raw input channels, in order (the issue-11 'autopilot' input set's columns)
WINDOW_COLUMNS: tuple[str, ...] = ("airspeed_mps", "v_n_mps", "v_e_mps", "v_d_mps", "phi_rad", "theta_rad",
                                   "psi_rad", "altitude_m", "elevator_rad", "aileron_rad", "rudder_rad",
                                   "throttle")
#: features after the heading frame: V, v_fwd, v_right, v_d, phi, theta, sin dpsi, cos dpsi,
#: altitude, 3 deflections, throttle, and the per-sample triangle (fwd, right, down)
N_FEATURES = 16


@dataclass(frozen=True)
class WindowedCNNConfig:
    n_channels: int = len(WINDOW_COLUMNS)
    window: int = 100
    rate_hz: float = 10.0
    conv_filters: tuple[int, ...] = (32, 64, 64)
    conv_kernel: int = 5
    conv_strides: tuple[int, ...] = (1, 2, 2)
    dense_units: int = 64

    def __post_init__(self) -> None:
        object.__setattr__(self, "conv_filters", tuple(int(f) for f in self.conv_filters))
        object.__setattr__(self, "conv_strides", tuple(int(s) for s in self.conv_strides))
        if self.n_channels != len(WINDOW_COLUMNS):
            raise ValueError(f"n_channels must be {len(WINDOW_COLUMNS)} (WINDOW_COLUMNS)")
        if len(self.conv_strides) != len(self.conv_filters):
            raise ValueError("conv_strides and conv_filters must have the same length")
        n = self.window
        for s in self.conv_strides:
            n = (n - self.conv_kernel) // s + 1
        if n < 1:
            raise ValueError(f"a window of {self.window} samples is too short for the convolutions")

    @property
    def duration_s(self) -> float:
        return self.window / self.rate_hz

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["conv_filters"] = list(self.conv_filters)
        d["conv_strides"] = list(self.conv_strides)
        return d


class WindowedCNN(nn.Module):
    """See the module docstring. ``forward(x)``: raw ``[N, C, n]`` -> wind NED ``[N, 3]``."""

    def __init__(self, config: WindowedCNNConfig = WindowedCNNConfig()) -> None:
        super().__init__()
        self.config = config
        self.register_buffer("feature_mean", torch.zeros(N_FEATURES))
        self.register_buffer("feature_std", torch.ones(N_FEATURES))
        self.register_buffer("output_std", torch.ones(3))
        layers: list[nn.Module] = []
        c_in = N_FEATURES
        for f, s in zip(config.conv_filters, config.conv_strides, strict=True):
            layers += [nn.Conv1d(c_in, f, config.conv_kernel, stride=s), nn.ReLU()]
            c_in = f
        self.convs = nn.Sequential(*layers)
        self.dense = nn.Sequential(nn.Linear(c_in, config.dense_units), nn.ReLU(),
                                   nn.Linear(config.dense_units, 3))

    # ----------------------------------------------------------------------------------
    @staticmethod
    def frame(x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """(features [N, F, n], triangle prior in the heading frame [N, 3], cos psi_bar,
        sin psi_bar [N, 1])."""
        V, vn, ve, vd, phi, theta, psi, h, de, da, dr, thr = x.unbind(1)
        cpsi, spsi = torch.cos(psi), torch.sin(psi)
        c_m, s_m = cpsi.mean(-1, keepdim=True), spsi.mean(-1, keepdim=True)
        norm = torch.sqrt(c_m * c_m + s_m * s_m).clamp_min(1e-6)
        c, s = c_m / norm, s_m / norm
        v_fwd = c * vn + s * ve
        v_right = -s * vn + c * ve
        sd = spsi * c - cpsi * s         # sin(psi - psi_bar)
        cd = cpsi * c + spsi * s         # cos(psi - psi_bar)
        ct = torch.cos(theta)
        # the wind triangle per sample (alpha = beta = 0), heading frame
        t_fwd = v_fwd - V * ct * cd
        t_right = v_right - V * ct * sd
        t_down = vd + V * torch.sin(theta)
        feats = torch.stack([V, v_fwd, v_right, vd, phi, theta, sd, cd, h, de, da, dr, thr,
                             t_fwd, t_right, t_down], 1)
        prior = torch.stack([t_fwd.mean(-1), t_right.mean(-1), t_down.mean(-1)], 1)
        return feats, prior, c, s

    def correction(self, feats: torch.Tensor) -> torch.Tensor:
        """The network on standardised features: the correction in the heading frame,
        in units of the training correction's standard deviation."""
        z = (feats - self.feature_mean[None, :, None]) / self.feature_std[None, :, None]
        h = self.convs(z).mean(-1)
        return self.dense(h)

    def forward_heading(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """(wind in the heading frame [N, 3], cos psi_bar, sin psi_bar)."""
        feats, prior, c, s = self.frame(x)
        return prior + self.correction(feats) * self.output_std, c, s

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        w, c, s = self.forward_heading(x)
        c, s = c[:, 0], s[:, 0]
        wn = c * w[:, 0] - s * w[:, 1]
        we = s * w[:, 0] + c * w[:, 1]
        return torch.stack([wn, we, w[:, 2]], 1)
