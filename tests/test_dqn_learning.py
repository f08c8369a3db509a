"""The fast learning test: on a tiny chain MDP the agent's Q-values converge to the analytic Q*."""

import gymnasium as gym
import numpy as np
import pytest
import torch

from dqn.agent import AgentDQN
from dqn.config import get_preset
from dqn.replay import build_replay_buffer
from dqn.seeding import set_config_seed

# ~5 CPU-s of training; the fast loop keeps the Bellman target's and one update's unit tests
# (test_dqn_agent.py).
pytestmark = pytest.mark.slow

N_STATES = 5  # 0..3 are ordinary, 4 is the goal (terminal)
GAMMA = 0.9


class ChainEnv(gym.Env):
    """A deterministic corridor: action 1 steps right, action 0 steps left (walls at 0).

    Reaching the goal gives reward 1 and ends the episode; every other step gives 0. Episodes
    start in a random ordinary state, so every state is visited, and are cut after 20 steps
    (a truncation, not a terminal state).
    """

    observation_space = gym.spaces.Box(0.0, 1.0, (N_STATES,), np.float32)
    action_space = gym.spaces.Discrete(2)

    def _obs(self):
        obs = np.zeros(N_STATES, dtype=np.float32)
        obs[self.position] = 1.0
        return obs

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.position = int(self.np_random.integers(0, N_STATES - 1))
        self.t = 0
        return self._obs(), {}

    def step(self, action):
        self.position = self.position + 1 if action == 1 else max(self.position - 1, 0)
        self.t += 1
        terminated = self.position == N_STATES - 1
        return self._obs(), float(terminated), terminated, self.t >= 20 and not terminated, {}


def analytic_q() -> np.ndarray:
    """Q*(s, right) = γ^(3−s); Q*(s, left) = γ·V*(max(s−1, 0)) with V*(s) = γ^(3−s)."""
    q = np.zeros((N_STATES - 1, 2))
    for s in range(N_STATES - 1):
        q[s, 1] = GAMMA ** (N_STATES - 2 - s)
        q[s, 0] = GAMMA * GAMMA ** (N_STATES - 2 - max(s - 1, 0))
    return q


def test_q_values_converge_to_the_analytic_values_on_a_chain():
    torch.set_num_threads(1)
    config = get_preset("cartpole").with_overrides({
        "gamma": str(GAMMA), "mlp_hidden": "32", "learning_rate": "0.002", "buffer_size": "2000",
        "batch_size": "32", "learning_starts": "200", "train_frequency": "1",
        "target_update_interval": "100", "epsilon_start": "1.0", "epsilon_min": "0.3",
        "epsilon_decay_steps": "1000", "total_steps": "1500", "seed": "3",
    })
    set_config_seed(config.seed)
    env = ChainEnv()
    agent = AgentDQN.from_env(config, env, device="cpu")
    buffer = build_replay_buffer(config, env.observation_space.shape, "cpu")
    for _ in agent.train(env, buffer):
        pass
    assert agent.step == 1500
    eye = torch.eye(N_STATES)[: N_STATES - 1]
    with torch.no_grad():
        learned = agent.q_online(eye).numpy()
    expected = analytic_q()
    assert np.abs(learned - expected).max() < 0.02, f"learned\n{learned}\nexpected\n{expected}"
    # And the greedy policy is the optimal one: always step right.
    assert (learned.argmax(axis=1) == 1).all()
