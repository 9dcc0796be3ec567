"""An export-only form of a `cnn.framing.FramedEstimator` with fewer graph nodes: the same
function, its constants folded (onnxruntime spends about as much per node as per
multiply-add at batch 1, and the generic module's feature map and rotations add ~40
small nodes to the 19 of the paper's network).

Folded: the feature selection and the input standardisation into the first layer; the
heading's sin/cos as one ``Sin`` of (psi, psi, psi, psi) + (pi/2, 0, pi, pi/2) =
(c, s, -s, c); the two rotations as an element-wise product with those and a constant
matrix; the output standardisation into the last layer. Joint networks of Table 2 (or
the MLP) with the ``heading`` or ``ned`` frame; anything else is exported as it is.
`cnn.export` uses it; the export tests check it against the eager module.
"""
from __future__ import annotations

import math

import torch
from torch import nn

__all__ = ["fuse_for_export"]


def _dense_stack(network: nn.Module):
    layers = network.dense_layers() if hasattr(network, "dense_layers") else None
    if layers is None or int(network.groups) != 1:
        return None
    return [(w[0].detach().double(), b[0].detach().double()) for w, b in layers]


class _FusedHeading(nn.Module):
    """forward(x) == FramedEstimator(columns, 'heading' or 'ned', network)(x)."""

    def __init__(self, framed: nn.Module, layers) -> None:
        super().__init__()
        net = framed.network
        k = len(framed.columns)
        heading = framed.frame == 1
        mu_in, sd_in = net.input_mean.double(), net.input_std.double()
        mu_out, sd_out = net.output_mean.double(), net.output_std.double()
        keep = framed.keep.tolist()
        n_keep = len(keep)
        (w1, b1), hidden, (wo, bo) = layers[0], layers[1:-1], layers[-1]
        # first layer on standardised features z = (feat - mu) / sd: W1 z + b1
        w1s = w1 / sd_in[None, :]
        b1f = b1 - w1s @ mu_in
        w1x = torch.zeros(k, w1.shape[0], dtype=torch.float64)
        w1x[keep, :] = w1s[:, :n_keep].T
        # (c, s, -s, c, 1) in the heading frame, (sin, cos) in the ned frame: one Sin
        phase = [math.pi / 2, 0.0, math.pi, math.pi / 2, math.pi / 2] if heading else [0.0, math.pi / 2]
        e = torch.zeros(k, len(phase), dtype=torch.float64)
        e[framed.i_psi, :] = 1.0
        if heading:
            e[:, 4] = 0.0
        w1r = w1s[:, n_keep:].T                                    # (2, H): rows for the computed features
        if heading:
            g = torch.zeros(k, 5, dtype=torch.float64)             # (vn, ve, vn, ve, 0)
            g[framed.i_vn, 0] = g[framed.i_vn, 2] = 1.0
            g[framed.i_ve, 1] = g[framed.i_ve, 3] = 1.0
            pair = torch.tensor([[1.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, 1.0], [0.0, 0.0]],
                                dtype=torch.float64)
            w1r = pair @ w1r                                       # (c vn, s ve, -s vn, c ve, 0) -> layer 1
        else:
            g = torch.zeros(k, 2, dtype=torch.float64)
        # one first layer on [x, rotated features]
        self.register_buffer("w1", torch.cat([w1x, w1r], 0).float())
        self.register_buffer("b1", b1f.float())
        self.register_buffer("e", e.float())
        self.register_buffer("g", g.float())
        self.register_buffer("phase", torch.tensor(phase, dtype=torch.float32))
        self.heading = heading
        self.hidden_w = nn.ParameterList([nn.Parameter(w.T.contiguous().float(), requires_grad=False)
                                          for w, _ in hidden])
        self.hidden_b = nn.ParameterList([nn.Parameter(b.float(), requires_grad=False) for _, b in hidden])
        wo_d = wo * sd_out[:, None]                                # destandardised output layer
        bo_d = bo * sd_out + mu_out
        if heading:
            pick = torch.tensor([0, 0, 1, 1, 2])                   # (f, f, r, r, d) x (c, s, -s, c, 1)
            self.register_buffer("wo", wo_d[pick].T.contiguous().float())
            self.register_buffer("bo", bo_d[pick].float())
            self.register_buffer("t", torch.tensor([[1.0, 0, 0], [0, 1.0, 0], [1.0, 0, 0], [0, 1.0, 0],
                                                    [0, 0, 1.0]]))
        else:
            self.register_buffer("wo", wo_d.T.contiguous().float())
            self.register_buffer("bo", bo_d.float())
            self.register_buffer("t", torch.eye(3))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        cs = torch.sin(torch.matmul(x, self.e) + self.phase)
        rot = cs * torch.matmul(x, self.g) if self.heading else cs
        h = torch.relu(torch.addmm(self.b1, torch.cat([x, rot], 1), self.w1))
        for w, b in zip(self.hidden_w, self.hidden_b, strict=True):
            h = torch.relu(torch.addmm(b, h, w))
        out = torch.addmm(self.bo, h, self.wo)
        if self.heading:
            return torch.matmul(out * cs, self.t)
        return out


def fuse_for_export(model: nn.Module) -> nn.Module | None:
    """The folded module for a joint network in the heading frame, or in the ned frame with a
    heading column; None for anything else (export the module as it is)."""
    from cnn.framing import FramedEstimator

    if not isinstance(model, FramedEstimator) or model.frame not in (0, 1) or model.i_psi < 0:
        return None
    layers = _dense_stack(model.network)
    if layers is None:
        return None
    fused = _FusedHeading(model, layers)
    fused.columns = list(model.columns)
    return fused.eval()
