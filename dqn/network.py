"""Q-networks: the Nature CNN for stacked frames, a small MLP for vector observations.

Both output one raw Q-value per action, with no activation: Q-values are returns, which can be
negative or larger than 1, so squashing them (sigmoid, softmax) would be wrong.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import torch
from torch import Tensor, nn

if TYPE_CHECKING:
    from dqn.config import Config


class Network(nn.Module):
    """The Nature CNN. Input [B, input_size, 84, 84] float in [0, 1]; output [B, actions]."""

    def __init__(self, input_size: int = 4, actions: int = 3, frame_size: int = 84) -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(input_size, 32, kernel_size=8, stride=4)
        self.relu1 = nn.ReLU()
        self.conv2 = nn.Conv2d(32, 64, kernel_size=4, stride=2)
        self.relu2 = nn.ReLU()
        self.conv3 = nn.Conv2d(64, 64, kernel_size=3, stride=1)
        self.relu3 = nn.ReLU()
        self.flatten = nn.Flatten()
        # LazyLinear works out its input size (64·7·7 = 3136 for 84×84) on the first forward.
        self.linear1 = nn.LazyLinear(512)
        self.relu4 = nn.ReLU()
        self.linear2 = nn.Linear(512, actions)
        # Run that first forward now, so every parameter exists before an optimizer is built
        # or a state_dict is loaded (a lazy parameter would be missed by both).
        with torch.no_grad():
            self.forward(torch.zeros(1, input_size, frame_size, frame_size))

    def forward(self, x: Tensor) -> Tensor:
        x = self.relu1(self.conv1(x))
        x = self.relu2(self.conv2(x))
        x = self.relu3(self.conv3(x))
        x = self.relu4(self.linear1(self.flatten(x)))
        return self.linear2(x)


class MLPNetwork(nn.Module):
    """A small fully connected Q-network for vector observations (CartPole)."""

    def __init__(self, obs_size: int, actions: int, hidden: Sequence[int] = (120, 84)) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        width = obs_size
        for units in hidden:
            layers += [nn.Linear(width, units), nn.ReLU()]
            width = units
        layers.append(nn.Linear(width, actions))
        self.layers = nn.Sequential(*layers)

    def forward(self, x: Tensor) -> Tensor:
        return self.layers(x)


def build_network(config: Config, obs_shape: Sequence[int], n_actions: int) -> nn.Module:
    """The Q-network a Config asks for, sized for `obs_shape` and `n_actions`."""
    obs_shape = tuple(int(d) for d in obs_shape)
    if config.network == "cnn":
        if len(obs_shape) != 3 or obs_shape[1] != obs_shape[2]:
            raise ValueError(f"network 'cnn' needs a square [C, H, W] observation, got {obs_shape}")
        return Network(input_size=obs_shape[0], actions=n_actions, frame_size=obs_shape[1])
    if config.network == "mlp":
        if len(obs_shape) != 1:
            raise ValueError(f"network 'mlp' needs a flat observation, got shape {obs_shape}")
        return MLPNetwork(obs_shape[0], n_actions, tuple(config.mlp_hidden))
    raise ValueError(f"unknown network {config.network!r}")
