"""The Nature CNN and the MLP: shapes, materialised lazy layer, raw (unsquashed) outputs."""

import pytest
import torch
from torch import nn

from dqn.config import get_preset
from dqn.network import MLPNetwork, Network, build_network


def test_network_output_is_one_q_value_per_action():
    torch.manual_seed(0)
    net = Network(input_size=4, actions=3)
    q = net(torch.rand(6, 4, 84, 84))
    assert q.shape == (6, 3) and q.dtype == torch.float32


def test_layers_follow_the_nature_paper():
    net = Network()
    convs = [m for m in net.modules() if isinstance(m, nn.Conv2d)]
    assert [(c.out_channels, c.kernel_size, c.stride) for c in convs] == [
        (32, (8, 8), (4, 4)), (64, (4, 4), (2, 2)), (64, (3, 3), (1, 1))]
    assert net.linear1.in_features == 64 * 7 * 7 and net.linear1.out_features == 512
    assert isinstance(net.linear2, nn.Linear) and net.linear2.out_features == 3


def test_lazy_layer_is_materialised_before_any_forward():
    net = Network(actions=6)
    for parameter in net.parameters():
        assert not isinstance(parameter, nn.parameter.UninitializedParameter)
    # So a state_dict can be loaded into a network that never ran forward.
    twin = Network(actions=6)
    twin.load_state_dict(net.state_dict())
    x = torch.rand(2, 4, 84, 84)
    assert torch.equal(twin(x), net(x))


def test_no_output_activation_negative_q_values_possible():
    torch.manual_seed(0)
    net = Network()
    q = net(torch.rand(64, 4, 84, 84))
    assert (q < 0).any() and (q > 0).any()
    # The last layer is linear: scaling its weights scales the output (no squashing).
    with torch.no_grad():
        before = net(torch.ones(1, 4, 84, 84)) - net.linear2.bias
        net.linear2.weight.mul_(100)
        after = net(torch.ones(1, 4, 84, 84)) - net.linear2.bias
    torch.testing.assert_close(after, before * 100, rtol=1e-4, atol=1e-4)


def test_mlp_network_and_build_network():
    mlp = MLPNetwork(4, 2, hidden=(16, 8))
    assert mlp(torch.rand(5, 4)).shape == (5, 2)
    assert isinstance(build_network(get_preset("seed"), (4, 84, 84), 3), Network)
    assert isinstance(build_network(get_preset("cartpole"), (4,), 2), MLPNetwork)
    with pytest.raises(ValueError, match="cnn"):
        build_network(get_preset("seed"), (4,), 3)
