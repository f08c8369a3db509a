"""Pong test helpers: small agent files (untrained Nature CNNs in the two shapes a checkpoint can
take: the tests that use them check how an agent is loaded and fed, not how well it plays), and
our paddle's height read from the console's RAM.
"""

from __future__ import annotations

from pathlib import Path

import torch

from dqn.agent import AgentDQN
from dqn.checkpoint import save_weights
from dqn.config import get_preset

PLAYER_Y_RAM = 51  # RAM byte with the right (our) paddle's vertical position; smaller is higher


def paddle_y(session) -> int:
    """Our paddle's height in a PongSession's game (smaller = higher on screen)."""
    return int(session.env.unwrapped.ale.getRAM()[PLAYER_Y_RAM])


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
