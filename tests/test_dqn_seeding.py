"""Same seed + same config ⇒ the same run: actions, rewards and losses step for step."""

import pytest
import torch

from dqn.agent import AgentDQN
from dqn.config import get_preset
from dqn.envs import make_env
from dqn.events import StepEvent
from dqn.replay import build_replay_buffer
from dqn.seeding import set_config_seed

# Two or three real runs per test (5-7 CPU-s each); the fast loop keeps exact repeats in
# test_dqn_checkpoint's resume test and test_dqn_training_run's evaluation streams.
pytestmark = pytest.mark.slow


def record(config, steps, fill_percent=0.0):
    set_config_seed(config.seed)
    env = make_env(config)
    agent = AgentDQN.from_env(config, env, device="cpu")
    buffer = build_replay_buffer(config, env.observation_space.shape, "cpu", agent.map_env2model)
    if fill_percent:
        agent.fill(env, buffer, fill_percent)
    trace = [(e.action, e.reward, e.loss, e.epsilon) for e in agent.train(env, buffer, steps=steps)
             if isinstance(e, StepEvent)]
    env.close()
    return trace, [p.detach().clone() for p in agent.q_online.parameters()]


def test_cartpole_first_1000_steps_repeat_exactly():
    torch.set_num_threads(1)
    config = get_preset("cartpole").with_overrides({"learning_starts": "100", "batch_size": "16",
                                                    "mlp_hidden": "32", "epsilon_decay_steps": "1000",
                                                    "train_frequency": "1"})
    first, weights_a = record(config, 1000)
    second, weights_b = record(config, 1000)
    assert len(first) == 1000 and sum(loss is not None for _, _, loss, _ in first) == 900
    assert first == second
    assert all(torch.equal(a, b) for a, b in zip(weights_a, weights_b, strict=True))
    other, _ = record(config.with_overrides({"seed": "43"}), 200)
    assert other != first[:200]  # the seed matters


def test_pong_seed_preset_short_run_repeats():
    torch.set_num_threads(1)
    config = get_preset("seed").with_overrides({"buffer_size": "100", "batch_size": "8",
                                                "epsilon_start": "0.5"})
    first, _ = record(config, 25, fill_percent=20)
    second, _ = record(config, 25, fill_percent=20)
    assert all(loss is not None for _, _, loss, _ in first)
    assert first == second
