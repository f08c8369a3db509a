"""Pong test helpers: small agent files (untrained Nature CNNs in the two shapes a checkpoint can
take: the tests that use them check how an agent is loaded and fed, not how well it plays), our
paddle's height read from the console's RAM, and a written run record (metrics.csv, eval.csv).
"""

from __future__ import annotations

import csv
from pathlib import Path

import torch

from dqn.agent import AgentDQN
from dqn.checkpoint import save_weights
from dqn.config import get_preset
from palace.runlog import EVAL_FIELDS, FIELDS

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


def write_run(folder: Path, episodes: int = 60) -> Path:
    """A run whose training return climbs from -21 by one point a game (+20 is reached at game
    42), 2,000 steps a game and 10 s a game, with an evaluation every 20,000 steps."""
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / "metrics.csv", "w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(FIELDS)
        for game in range(1, episodes + 1):
            reward = min(21, -22 + game)
            writer.writerow([game, 2000 * game, 8000 * game, reward, 0.01, 0.01, 2000, 10.0 * game])
    with open(folder / "eval.csv", "w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(EVAL_FIELDS)
        for step in range(20_000, 2000 * episodes + 1, 20_000):
            mean = min(20.0, -21.0 + step / 2000)
            wins = 10 if mean > 0 else 0
            writer.writerow([step, step // 2000, mean, 0.5, mean - 1, mean + 1, wins, 10 - wins,
                             0.05, " ".join([str(int(mean))] * 10), 30.0, step / 200 + 5])
    return folder
