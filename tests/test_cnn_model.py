"""Table 2's 1-D CNN: architecture, hand parameter count, standardisation, the two
output modes and the dense-equivalent evaluation (docs/paper-departures.md §10)."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from cnn.columns import INPUT_COLUMNS, OUTPUT_COLUMNS
from cnn.model import CNNConfig, MLPConfig, WindCNN1D, WindMLP, build_model, count_parameters, stack_networks

# ---- hand count from Table 2 (input 1 x 8: one channel, length 8) -------------------
# a Conv1d layer has (in_channels * kernel + 1) * filters parameters (weights + biases)
CONV1 = (1 * 8 + 1) * 32          # layer 1: kernel 8, 32 filters              =   288
CONV2 = (32 * 1 + 1) * 32         # layer 2: kernel 1, 32 filters, stride 4    =  1056
CONV3 = (32 * 1 + 1) * 64         # layer 3: kernel 1, 64 filters, stride 4    =  2112
CONV4 = (64 * 1 + 1) * 64         # layer 4: kernel 1, 64 filters, stride 4    =  4160
CONV5 = (64 * 1 + 1) * 128        # layer 5: kernel 1, 128 filters, stride 4   =  8320
CONV6 = (128 * 1 + 1) * 128       # layer 6: kernel 1, 128 filters, stride 4   = 16512
# flatten: 128 channels x length 1 = 128 features (the length is 1 after layer 1)
DENSE7 = (128 + 1) * 50           # layer 7: dense 50                          =  6450
DENSE8 = (50 + 1) * 1             # layer 8: dense 1, linear                   =    51
TABLE2_ONE_OUTPUT = CONV1 + CONV2 + CONV3 + CONV4 + CONV5 + CONV6 + DENSE7 + DENSE8
JOINT_THREE_OUTPUTS = TABLE2_ONE_OUTPUT - DENSE8 + (50 + 1) * 3


def test_hand_count_arithmetic():
    assert TABLE2_ONE_OUTPUT == 38_949
    assert JOINT_THREE_OUTPUTS == 39_051


def test_table2_single_output_parameter_count():
    model = build_model("cnn", outputs="joint", n_outputs=1)
    assert count_parameters(model) == TABLE2_ONE_OUTPUT


def test_per_component_is_three_table2_networks():
    model = build_model("cnn", outputs="per-component")
    assert model.groups == 3
    assert count_parameters(model) == 3 * TABLE2_ONE_OUTPUT
    for k in range(3):
        assert count_parameters(model.network(k)) == TABLE2_ONE_OUTPUT


def test_joint_three_outputs_parameter_count():
    model = build_model("cnn", outputs="joint")
    assert count_parameters(model) == JOINT_THREE_OUTPUTS


def test_layer_shapes_follow_table2():
    model = WindCNN1D(CNNConfig(outputs="joint", n_outputs=1))
    convs = list(model.convs)
    assert [c.kernel_size[0] for c in convs] == [8, 1, 1, 1, 1, 1]
    assert [c.out_channels for c in convs] == [32, 32, 64, 64, 128, 128]
    assert [c.stride[0] for c in convs] == [1, 4, 4, 4, 4, 4]
    assert all(c.padding[0] == 0 for c in convs)
    assert model.dense.out_features == 50 and model.out.out_features == 1
    # docs/paper-departures.md §10: the first convolution reduces the length 8 to 1
    assert model.config.lengths() == [1, 1, 1, 1, 1, 1]
    assert model.flat_features == 128
    assert model.use_dense_path


def test_conv_activations_have_length_one():
    model = WindCNN1D(CNNConfig(outputs="joint", n_outputs=1))
    h = torch.randn(5, 1, 8)
    lengths = []
    for conv in model.convs:
        h = torch.relu(conv(h))
        lengths.append(h.shape[-1])
    assert lengths == [1] * 6


@pytest.mark.parametrize("outputs", ["joint", "per-component"])
def test_dense_path_equals_convolution_path(outputs):
    torch.manual_seed(0)
    model = build_model("cnn", outputs=outputs)
    model.set_standardization(np.arange(8.0), np.linspace(0.5, 2.0, 8), [1.0, -2.0, 0.5], [3.0, 2.0, 1.0])
    x = torch.randn(64, 8) * 4
    with torch.no_grad():
        fast = model(x)
        model.use_dense_path = False
        ref = model(x)
    assert fast.shape == (64, 3)
    torch.testing.assert_close(fast, ref, rtol=1e-5, atol=1e-5)


def test_standardisation_is_inside_the_model():
    torch.manual_seed(1)
    model = build_model("cnn", outputs="joint")
    x_mean, x_std = np.linspace(-1, 1, 8), np.linspace(1, 3, 8)
    y_mean, y_std = np.array([2.0, -1.0, 0.3]), np.array([5.0, 4.0, 1.5])
    model.set_standardization(x_mean, x_std, y_mean, y_std)
    x = torch.randn(10, 8, dtype=torch.float32)
    with torch.no_grad():
        z = (x - torch.tensor(x_mean, dtype=torch.float32)) / torch.tensor(x_std, dtype=torch.float32)
        expected = model.forward_standardized(z) * torch.tensor(y_std, dtype=torch.float32) + torch.tensor(
            y_mean, dtype=torch.float32)
        torch.testing.assert_close(model(x), expected)
    state = model.state_dict()
    for name in ("input_mean", "input_std", "output_mean", "output_std"):
        assert name in state  # buffers travel with the checkpoint and the export
    assert count_parameters(model) == JOINT_THREE_OUTPUTS  # buffers are not parameters


def test_zero_std_becomes_one():
    model = build_model("cnn", outputs="joint")
    model.set_standardization(np.zeros(8), np.r_[np.zeros(1), np.ones(7)], np.zeros(3), np.ones(3))
    assert model.input_std[0].item() == 1.0


def test_per_component_networks_are_independent():
    torch.manual_seed(2)
    nets = []
    for _ in range(3):
        net = WindCNN1D(CNNConfig(outputs="joint", n_outputs=1))
        nets.append(net)
    for k, net in enumerate(nets):
        net.set_standardization(np.zeros(8), np.ones(8), [float(k)], [1.0 + k])
    stacked = stack_networks(nets)
    x = torch.randn(20, 8)
    with torch.no_grad():
        together = stacked(x)
        alone = torch.cat([net(x) for net in nets], dim=1)
        torch.testing.assert_close(together, alone, rtol=1e-5, atol=1e-6)
        for k in range(3):  # and back again
            torch.testing.assert_close(stacked.network(k)(x), nets[k](x), rtol=1e-5, atol=1e-6)
    # a gradient of component k's output reaches only network k's slice
    stacked.zero_grad()
    stacked(x)[:, 1].sum().backward()
    for name, p in stacked.named_parameters():
        g = p.grad.view(3, -1)
        assert g[0].abs().max() == 0 and g[2].abs().max() == 0, name


def test_output_order_and_shape():
    model = build_model("cnn")
    assert model.config.outputs == "per-component"  # the paper's single output neuron
    assert model(torch.zeros(4, len(INPUT_COLUMNS))).shape == (4, len(OUTPUT_COLUMNS))
    assert INPUT_COLUMNS == ("elevator_rad", "aileron_rad", "rudder_rad", "throttle", "airspeed_mps",
                             "altitude_m", "gamma_rad", "u_b_mps")
    assert OUTPUT_COLUMNS == ("wind_n_mps", "wind_e_mps", "wind_d_mps")


@pytest.mark.parametrize("outputs", ["joint", "per-component"])
def test_mlp_option(outputs):
    model = WindMLP(MLPConfig(outputs=outputs, hidden=(16, 8)))
    assert model(torch.randn(3, 8)).shape == (3, 3)
    per_net = (8 + 1) * 16 + (16 + 1) * 8 + (8 + 1) * (1 if outputs == "per-component" else 3)
    assert count_parameters(model) == per_net * (3 if outputs == "per-component" else 1)


def test_bad_configs():
    with pytest.raises(ValueError):
        CNNConfig(outputs="both")
    with pytest.raises(ValueError):
        CNNConfig(conv1_kernel=9)
    with pytest.raises(ValueError):
        build_model("transformer")
