"""Level-1 cases for the Nature CNN (room 2, the Drawing Compass)."""

from __future__ import annotations

import torch

from dqn.network import Network
from palace.workshop.families import Case, family


@family("dqn.network:Network.forward")
def forward_cases() -> list[Case]:
    def on(batch: int, channels: int = 4, actions: int = 3, seed: int = 0, scale: float = 1.0):
        def run(fn):
            torch.manual_seed(seed)
            net = Network(input_size=channels, actions=actions)
            x = torch.rand(batch, channels, 84, 84, generator=torch.Generator().manual_seed(seed + 1)) * scale
            with torch.no_grad():
                return fn(net, x)
        return run

    return [
        Case("a batch of 2 stacks [2, 4, 84, 84] → [2, 3]", on(2)),
        Case("one state [1, 4, 84, 84] → [1, 3]", on(1, seed=1)),
        Case("6 actions, a batch of 5", on(5, actions=6, seed=2)),
        Case("one channel in, 3 actions", on(3, channels=1, seed=3)),
        Case("a black screen (all zeros)", on(2, seed=4, scale=0.0)),
    ]
