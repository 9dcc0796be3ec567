"""The paper's 1-D CNN (Table 2) as a pure ``nn.Module`` configured by a dataclass.

Table 2, for an input of 1 x 8 (the 8 variables as the length axis, one channel):

====  ==========  ======  =======  =======  ==========
layer type        kernel  filters  stride   activation
====  ==========  ======  =======  =======  ==========
1     conv        8       32       1        ReLU
2     conv        1       32       4        ReLU
3     conv        1       64       4        ReLU
4     conv        1       64       4        ReLU
5     conv        1       128      4        ReLU
6     conv        1       128      4        ReLU
7     dense               50                ReLU
8     dense               1                 linear
====  ==========  ======  =======  =======  ==========

docs/paper-departures.md §10: with no padding the first convolution reduces the length 8 to 1, so
every later kernel-1 convolution (whatever its stride) is a dense layer on a length-1
sequence, and the flatten hands 128 features to the dense 50.

The output layer of Table 2 has one neuron. ``CNNConfig(outputs="per-component")``
builds one such network per wind component, side by side in one module whose output is
``[N, 3]`` (the three networks share nothing: their layers are grouped convolutions /
grouped dense layers with ``groups=3``, i.e. three independent Table 2 networks; see
:func:`stack_networks` and :meth:`WindCNN1D.network`). ``outputs="joint"`` builds one
network with a three-neuron output layer.

Standardisation (training-split mean and standard deviation of inputs and outputs) is
held in buffers, so ``forward`` takes raw SI inputs ``[N, 8]`` and returns the wind in
m/s; ``forward_standardized`` is the bare network (what training optimises).

Because the convolutions collapse to dense layers (item 10), ``forward`` evaluates them
as matrix products on the same weights (``use_dense_path``, on whenever the length is
1 after every convolution). It is the same function as the convolution path
(``use_dense_path = False``; a test checks both agree) and about three times faster on a
CPU at batch 50. :meth:`WindCNN1D.dense_layers` exposes the layers as ``(weight, bias)``
views, which :func:`cnn.train.fit` trains in a packed layout and writes back.

An MLP (:class:`WindMLP`) is available as an alternative architecture; Table 2's CNN
stays the reference.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import torch
import torch.nn.functional as F
from torch import nn

from cnn.columns import INPUT_COLUMNS, OUTPUT_COLUMNS

__all__ = [
    "CNNConfig",
    "MLPConfig",
    "GroupedLinear",
    "WindCNN1D",
    "WindMLP",
    "build_model",
    "stack_networks",
    "count_parameters",
]

OUTPUT_MODES = ("joint", "per-component")


def _check_outputs(outputs: str, n_outputs: int) -> None:
    if outputs not in OUTPUT_MODES:
        raise ValueError(f"outputs must be one of {OUTPUT_MODES}, got {outputs!r}")
    if n_outputs < 1:
        raise ValueError("n_outputs must be >= 1")


class _OutputModes:
    """How a config's ``outputs`` mode splits ``n_outputs`` over networks."""

    outputs: str
    n_outputs: int

    @property
    def n_networks(self) -> int:
        return self.n_outputs if self.outputs == "per-component" else 1

    @property
    def outputs_per_network(self) -> int:
        return 1 if self.outputs == "per-component" else self.n_outputs


@dataclass(frozen=True)
class CNNConfig(_OutputModes):
    """Table 2 by default. ``outputs``: ``"per-component"`` (one single-output network
    per wind component, the paper's) or ``"joint"`` (one network, ``n_outputs`` outputs)."""

    n_inputs: int = len(INPUT_COLUMNS)
    n_outputs: int = len(OUTPUT_COLUMNS)
    outputs: str = "per-component"
    conv1_kernel: int = 8
    conv1_filters: int = 32
    conv_filters: tuple[int, ...] = (32, 64, 64, 128, 128)
    conv_kernel: int = 1
    conv_stride: int = 4
    dense_units: int = 50

    def __post_init__(self) -> None:
        _check_outputs(self.outputs, self.n_outputs)
        object.__setattr__(self, "conv_filters", tuple(int(f) for f in self.conv_filters))
        if self.conv1_kernel > self.n_inputs:
            raise ValueError("conv1_kernel is longer than the input")
        if self.lengths()[-1] < 1:
            raise ValueError("the convolutions reduce the length below 1")

    def lengths(self) -> list[int]:
        """Sequence length after each convolution (no padding)."""
        n = self.n_inputs - self.conv1_kernel + 1
        out = [n]
        for _ in self.conv_filters:
            n = (n - self.conv_kernel) // self.conv_stride + 1
            out.append(n)
        return out

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["conv_filters"] = list(self.conv_filters)
        return d


@dataclass(frozen=True)
class MLPConfig(_OutputModes):
    """A plain multilayer perceptron on the same inputs (an option, not the reference)."""

    n_inputs: int = len(INPUT_COLUMNS)
    n_outputs: int = len(OUTPUT_COLUMNS)
    outputs: str = "joint"
    hidden: tuple[int, ...] = (64, 64)

    def __post_init__(self) -> None:
        _check_outputs(self.outputs, self.n_outputs)
        object.__setattr__(self, "hidden", tuple(int(h) for h in self.hidden))

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["hidden"] = list(self.hidden)
        return d


def _dense(h: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor, groups: int,
           matmul: bool = False) -> torch.Tensor:
    """``groups`` independent dense layers. ``weight``: [G, out, in]; ``bias``: [G, out];
    ``h``: [N, in] or, for groups > 1, [G, N, in] (a 2-D ``h`` is fed to every group);
    returns [N, out] for groups == 1, else [G, N, out]. ``matmul`` picks a broadcasting
    matmul over ``baddbmm`` for groups > 1 (same result; what the ONNX export uses)."""
    if groups == 1:
        return F.linear(h, weight[0], bias[0])
    if matmul:
        # exports to ONNX as one MatMul + Add per layer, with no Expand
        return torch.matmul(h, weight.transpose(1, 2)) + bias.unsqueeze(1)
    if h.dim() == 2:
        h = h.unsqueeze(0).expand(groups, h.shape[0], h.shape[1])
    return torch.baddbmm(bias.unsqueeze(1), h, weight.transpose(1, 2))  # fastest in eager torch


class GroupedLinear(nn.Module):
    """``groups`` independent dense layers side by side (``groups=1``: an ``nn.Linear``).

    Weight ``[groups, out, in]``, bias ``[groups, out]``, each group initialised as
    ``nn.Linear`` would be.
    """

    def __init__(self, in_features: int, out_features: int, groups: int = 1) -> None:
        super().__init__()
        self.in_features = in_features
        self.out_features = out_features
        self.groups = groups
        self.matmul = False
        self.weight = nn.Parameter(torch.empty(groups, out_features, in_features))
        self.bias = nn.Parameter(torch.empty(groups, out_features))
        self.reset_parameters()

    def reset_parameters(self) -> None:
        bound = 1.0 / math.sqrt(self.in_features)
        for g in range(self.groups):
            nn.init.kaiming_uniform_(self.weight[g], a=math.sqrt(5))  # nn.Linear's default
        nn.init.uniform_(self.bias, -bound, bound)

    def forward(self, h: torch.Tensor) -> torch.Tensor:
        return _dense(h, self.weight, self.bias, self.groups, self.matmul)

    def extra_repr(self) -> str:
        return f"in_features={self.in_features}, out_features={self.out_features}, groups={self.groups}"


class _Standardized(nn.Module):
    """Holds the input/output standardisation as buffers; subclasses define the network."""

    def __init__(self, n_inputs: int, n_outputs: int) -> None:
        super().__init__()
        self.register_buffer("input_mean", torch.zeros(n_inputs))
        self.register_buffer("input_std", torch.ones(n_inputs))
        self.register_buffer("output_mean", torch.zeros(n_outputs))
        self.register_buffer("output_std", torch.ones(n_outputs))
        # grouped layers as broadcasting matmuls rather than baddbmm (set_matmul_layout)
        self.matmul_layout = False

    @torch.jit.ignore
    def set_matmul_layout(self, on: bool = True) -> None:
        """Evaluate grouped layers as broadcasting matmuls (an ONNX graph of MatMul + Add,
        faster in onnxruntime) instead of ``baddbmm`` (faster to train). Same function."""
        for mod in self.modules():
            if hasattr(mod, "matmul"):
                mod.matmul = bool(on)
        self.matmul_layout = bool(on)

    @torch.jit.ignore
    def set_standardization(self, input_mean, input_std, output_mean, output_std) -> None:
        """Set the statistics (array-likes); standard deviations below 1e-12 become 1."""
        for name, value in (("input_mean", input_mean), ("input_std", input_std),
                            ("output_mean", output_mean), ("output_std", output_std)):
            t = torch.as_tensor(value, dtype=torch.float64).reshape(getattr(self, name).shape)
            if name.endswith("std"):
                t = torch.where(t > 1e-12, t, torch.ones_like(t))
            getattr(self, name).copy_(t.to(getattr(self, name).dtype))

    def forward_standardized(self, z: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Raw SI inputs ``[N, n_inputs]`` -> wind ``[N, n_outputs]`` in m/s."""
        z = (x - self.input_mean) / self.input_std
        return self.forward_standardized(z) * self.output_std + self.output_mean


class WindCNN1D(_Standardized):
    """Table 2's 1-D CNN (see the module docstring). Parameters of network ``k`` are the
    ``k``-th slice along dimension 0 of every parameter tensor."""

    def __init__(self, config: CNNConfig = CNNConfig()) -> None:
        super().__init__(config.n_inputs, config.n_outputs)
        self.config = config
        g = config.n_networks
        self.groups = g
        self.outputs_per_network = config.outputs_per_network
        # convs[0] is Table 2's layer 1 (kernel 8), convs[1:] layers 2-6 (kernel 1, stride 4)
        convs = [nn.Conv1d(g, g * config.conv1_filters, config.conv1_kernel, stride=1, groups=g)]
        c_in = config.conv1_filters
        for c_out in config.conv_filters:
            convs.append(nn.Conv1d(g * c_in, g * c_out, config.conv_kernel, stride=config.conv_stride,
                                   groups=g))
            c_in = c_out
        self.convs = nn.ModuleList(convs)
        lengths = config.lengths()
        self.flat_features = c_in * lengths[-1]
        self.dense = GroupedLinear(self.flat_features, config.dense_units, g)
        self.out = GroupedLinear(config.dense_units, config.outputs_per_network, g)
        # docs/paper-departures.md §10: length 1 after every convolution -> they are dense layers.
        self.use_dense_path = all(n == 1 for n in lengths)

    def forward_standardized(self, z: torch.Tensor) -> torch.Tensor:
        """Standardised inputs ``[N, n_inputs]`` -> standardised outputs ``[N, n_outputs]``."""
        g = self.groups
        n = z.shape[0]
        if self.use_dense_path:
            h = z  # [N, 8]; the first layer feeds it to each of the G networks
            for conv in self.convs:
                w = conv.weight
                b = conv.bias
                assert b is not None
                h = torch.relu(_dense(h, w.reshape(g, -1, w.shape[1] * w.shape[2]), b.reshape(g, -1), g,
                                      self.matmul_layout))
        else:
            h = z.unsqueeze(1)  # [N, 1, L]: one channel, the 8 variables along the length
            if g > 1:
                h = h.expand(n, g, z.shape[1])  # each network sees the same input
            for conv in self.convs:
                h = torch.relu(conv(h))
            h = h.reshape(n, g, -1)  # channels are group-major: flatten each network's features
            h = h[:, 0, :] if g == 1 else h.transpose(0, 1)
        h = torch.relu(self.dense(h))
        h = self.out(h)
        if g == 1:
            return h
        return h.transpose(0, 1).flatten(1)  # [G, N, k] -> [N, G * k], network-major

    @torch.jit.ignore
    def dense_layers(self) -> list[tuple[torch.Tensor, torch.Tensor]] | None:
        """Each layer as ``(weight [G, out, in], bias [G, out])`` views of the parameters
        (ReLU after all but the last), or None when the convolutions do not collapse to
        dense layers. :func:`cnn.train.fit` trains through these."""
        if not self.use_dense_path:
            return None
        g = self.groups
        layers = []
        for conv in self.convs:
            w = conv.weight
            layers.append((w.view(g, -1, w.shape[1] * w.shape[2]), conv.bias.view(g, -1)))
        layers += [(self.dense.weight, self.dense.bias), (self.out.weight, self.out.bias)]
        return layers

    @torch.jit.ignore
    def network(self, k: int) -> "WindCNN1D":
        """Network ``k`` on its own (a ``joint`` model with ``outputs_per_network`` outputs),
        with its slice of the output standardisation."""
        cfg = CNNConfig(**{**self.config.to_dict(), "outputs": "joint",
                           "n_outputs": self.outputs_per_network,
                           "conv_filters": self.config.conv_filters})
        single = WindCNN1D(cfg)
        src = dict(self.named_parameters())
        with torch.no_grad():
            for name, p in single.named_parameters():
                p.copy_(src[name].reshape(self.groups, -1)[k].reshape(p.shape))
            sl = slice(k * self.outputs_per_network, (k + 1) * self.outputs_per_network)
            single.set_standardization(self.input_mean, self.input_std,
                                       self.output_mean[sl], self.output_std[sl])
        return single


class WindMLP(_Standardized):
    """An MLP on the standardised inputs: ReLU hidden layers, linear output."""

    def __init__(self, config: MLPConfig = MLPConfig()) -> None:
        super().__init__(config.n_inputs, config.n_outputs)
        self.config = config
        g = config.n_networks
        self.groups = g
        self.outputs_per_network = config.outputs_per_network
        sizes = [config.n_inputs, *config.hidden]
        self.hidden = nn.ModuleList([GroupedLinear(a, b, g)
                                     for a, b in zip(sizes[:-1], sizes[1:], strict=False)])
        self.out = GroupedLinear(sizes[-1], config.outputs_per_network, g)

    @torch.jit.ignore
    def dense_layers(self) -> list[tuple[torch.Tensor, torch.Tensor]] | None:
        """Each layer as ``(weight [G, out, in], bias [G, out])`` (ReLU after all but the last)."""
        return [(layer.weight, layer.bias) for layer in self.hidden] + [(self.out.weight, self.out.bias)]

    def forward_standardized(self, z: torch.Tensor) -> torch.Tensor:
        g = self.groups
        h = z
        for layer in self.hidden:
            h = torch.relu(layer(h))
        h = self.out(h)
        if g == 1:
            return h
        return h.transpose(0, 1).flatten(1)  # [G, N, k] -> [N, G * k], network-major


ARCHITECTURES = {"cnn": (WindCNN1D, CNNConfig), "mlp": (WindMLP, MLPConfig)}


def build_model(arch: str = "cnn", **config: Any) -> _Standardized:
    """``build_model("cnn", outputs="joint")`` etc.; ``config`` are the dataclass fields."""
    try:
        cls, cfg_cls = ARCHITECTURES[arch]
    except KeyError:
        raise ValueError(f"unknown architecture {arch!r} (choose from {sorted(ARCHITECTURES)})") from None
    return cls(cfg_cls(**config))


def stack_networks(networks: list[WindCNN1D]) -> WindCNN1D:
    """Wrap single-output Table 2 networks (one per wind component) into one
    ``per-component`` module returning ``[N, len(networks)]``.

    The networks must share the input standardisation; each keeps its own output
    standardisation.
    """
    if not networks:
        raise ValueError("no networks")
    base = networks[0].config
    for net in networks:
        if net.config.outputs != "joint" or net.config.n_outputs != 1:
            raise ValueError("stack_networks takes single-output networks")
        if net.config.to_dict() != base.to_dict():
            raise ValueError("networks differ in architecture")
        if not (torch.equal(net.input_mean, networks[0].input_mean)
                and torch.equal(net.input_std, networks[0].input_std)):
            raise ValueError("networks differ in input standardisation")
    g = len(networks)
    model = WindCNN1D(CNNConfig(**{**base.to_dict(), "outputs": "per-component", "n_outputs": g,
                                   "conv_filters": base.conv_filters}))
    with torch.no_grad():
        for name, p in model.named_parameters():
            parts = [dict(net.named_parameters())[name].reshape(-1) for net in networks]
            p.copy_(torch.stack(parts).reshape(p.shape))
        model.set_standardization(networks[0].input_mean, networks[0].input_std,
                                  torch.cat([n.output_mean for n in networks]),
                                  torch.cat([n.output_std for n in networks]))
    return model


def count_parameters(model: nn.Module) -> int:
    """Trainable parameters (the standardisation buffers are not counted)."""
    return sum(p.numel() for p in model.parameters() if p.requires_grad)
