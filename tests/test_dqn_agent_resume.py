"""Resuming reads a run's random streams from `last` with the meaning they were saved with.

`last` keeps ε-greedy's two streams under extra["rng"]: "agent" (the coin) and "action_space"
(the random actions). Checkpoints written before the agent kept its own action space saved the
training env's space there, which was the same stream; a resumed run must draw its random actions
from exactly that saved state. The fixture is made at test time: a short real run writes `last`,
and its "action_space" entry is replaced by a stream the run never drew from.
"""

from __future__ import annotations

import random

import gymnasium as gym
import pytest

from dqn.checkpoint import load_checkpoint, write_atomic
from dqn.config import get_preset
from dqn.events import StepEvent
from dqn.training import new_session, resume_session

pytestmark = pytest.mark.usefixtures("one_torch_thread")


# ~0.85 CPU-s each (two real runs): the overlapped resume is slow (CI runs it); the one-thread
# one stays fast, and test_dqn_overlap shows the overlapped loop is the one-thread loop exactly.
@pytest.mark.parametrize("overlap", ["false", pytest.param("true", marks=pytest.mark.slow)])
def test_a_resumed_run_draws_its_random_actions_from_the_stream_saved_in_last(tmp_path, overlap):
    config = get_preset("cartpole").with_overrides(
        {"episodes": "0", "total_steps": "300", "learning_starts": "100", "overlap": overlap})
    session = new_session(config, tmp_path)
    list(session.events())
    session.close()

    path = tmp_path / "last"
    payload = load_checkpoint(path)
    rng = payload["extra"]["rng"]
    rng["action_space"] = gym.spaces.Discrete(2, seed=123).np_random.bit_generator.state
    write_atomic(path, payload)
    version, internal, gauss = rng["agent"]
    coin = random.Random()
    coin.setstate((version, tuple(internal), gauss))  # the saved coin, replayed beside the run

    resumed = resume_session(tmp_path, config.with_overrides({"total_steps": "500"}))
    steps = [e for e in resumed.events() if isinstance(e, StepEvent)]
    resumed.close()
    assert [e.step for e in steps] == list(range(301, 501))

    reference = gym.spaces.Discrete(2, seed=123)
    explored = 0
    for event in steps:
        if coin.random() < event.epsilon:  # the coin sent this step down the exploring branch
            assert event.action == int(reference.sample()), event.step
            explored += 1
    assert explored > 150  # ε ≈ 0.97 here: nearly every step explored, so the check bites
