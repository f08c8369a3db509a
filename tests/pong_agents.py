"""Small Pong agent files for tests: untrained Nature CNNs in the two shapes a checkpoint can take.

They are built in a second, not trained: the tests that use them check how an agent is loaded
and fed (its pipeline, its actions), not how well it plays.
"""

from __future__ import annotations

from pathlib import Path

import torch

from dqn.agent import AgentDQN
from dqn.checkpoint import save_weights
from dqn.config import get_preset


def pong_agent_file(folder: Path, preset: str = "pong", seed: int = 0) -> Path:
    """A weights-only file of an untrained agent of `preset` ("pong": 6 actions, atari pipeline;
    "seed": the article's 3 actions and wrapper)."""
    config = get_preset(preset)
    n_actions = 3 if config.reduce_actions else 6
    torch.manual_seed(seed)
    agent = AgentDQN(config, obs_shape=(4, 84, 84), n_actions=n_actions)
    try:
        return save_weights(Path(folder) / f"{preset}-agent.pt", agent, config, (4, 84, 84), n_actions)
    finally:
        agent.close()
