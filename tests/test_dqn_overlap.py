"""Overlapped learning: the updates stay DQN's exactly, the acting copy lags exactly one update.

Every test trains a small Nature CNN on the real PongNoFrameskip-v4 (through Gymnasium's Atari
preprocessing) with the frame replay buffer, as the `nature` preset does, at sizes that run in
seconds: batch 8, learning from step 16, an update every 4 steps, the target synced every 12
steps (so syncs fall both on training steps, while an update is in flight, and between them).
"""

from __future__ import annotations

import sys
import threading

import pytest
import torch

from dqn.agent import AgentDQN
from dqn.config import get_preset
from dqn.envs import make_env
from dqn.events import StepEvent
from dqn.overlap import SWITCH_INTERVAL_S, OverlappedLearner, SameThreadLearner
from dqn.replay import build_replay_buffer
from dqn.seeding import set_config_seed

SMALL = {"buffer_size": "200", "batch_size": "8", "learning_starts": "16", "train_frequency": "4",
         "target_update_interval": "12", "total_steps": "0", "episodes": "1", "seed": "3"}


# Small networks on a shared 2-core CPU: one torch thread is faster and repeatable.
pytestmark = pytest.mark.usefixtures("one_torch_thread")


def build(env=None, **overrides):
    """A small nature-preset agent, its env (`env` if given, else a new one) and its buffer."""
    config = get_preset("nature").with_overrides({**SMALL, **overrides})
    set_config_seed(config.seed)
    env = make_env(config) if env is None else env
    agent = AgentDQN.from_env(config, env, device="cpu")
    buffer = build_replay_buffer(config, env.observation_space.shape, "cpu", agent.map_env2model)
    return agent, env, buffer


@pytest.fixture(scope="module")
def nature_env():
    """One env for the module's fast tests (building one loads the ROM, ~0.3 CPU-s): every agent
    built on it makes its own seeded first reset (seed + episodes), so no game carries over.
    The overrides these tests pass change no env setting."""
    env = make_env(get_preset("nature").with_overrides(SMALL))
    yield env
    env.close()


def weights(network: torch.nn.Module) -> list[torch.Tensor]:
    return [p.detach().clone() for p in network.parameters()]


def same(a: list[torch.Tensor], b: list[torch.Tensor]) -> bool:
    return all(torch.equal(x, y) for x, y in zip(a, b, strict=True))


def test_the_nature_preset_overlaps_and_the_others_do_not(nature_env):
    assert get_preset("nature").overlap and get_preset("nature").torch_threads == 1
    assert not get_preset("seed").overlap and not get_preset("cartpole").overlap
    agent, _, _ = build(nature_env)
    assert agent.q_actor is not agent.q_online and not any(p.requires_grad for p in agent.q_actor.parameters())
    assert same(weights(agent.q_actor), weights(agent.q_online))
    assert isinstance(agent.learner, OverlappedLearner) and agent.q_actor is agent.learner.q_actor
    agent, _, _ = build(nature_env, overlap="false")
    assert isinstance(agent.learner, SameThreadLearner) and agent.q_actor is agent.q_online


@pytest.mark.parametrize("overlap", [True, False])
@pytest.mark.slow  # real training, ~1 CPU-s each (the fast loop keeps four overlap tests)
def test_the_short_switch_interval_lasts_while_overlapped_training_runs(overlap):
    """Set on the first step, put back when the loop stops early; the one-thread loop leaves it."""
    sys.setswitchinterval(0.005)
    agent, env, buffer = build(overlap=str(overlap))
    seen = []
    events = agent.train(env, buffer, steps=40)
    for event in events:
        seen.append(sys.getswitchinterval())
        if isinstance(event, StepEvent) and event.step == 30:
            break
    events.close()  # the caller stops: the generator's cleanup runs now
    assert set(seen) == ({SWITCH_INTERVAL_S} if overlap else {0.005})
    assert sys.getswitchinterval() == 0.005
    assert not (overlap and agent.learner.thread.busy)  # the last update was waited for
    env.close()


def test_a_target_sync_during_an_update_waits_for_it(nature_env):
    """q_target never copies half-updated weights: the sync is applied once the update is done."""
    agent, _, _ = build(nature_env, overlap="true")
    learner = agent.learner
    release = threading.Event()
    target_before = weights(agent.q_target)

    def update() -> float:  # an update in flight: q_online changes only once released
        release.wait(5)
        with torch.no_grad():
            for p in agent.q_online.parameters():
                p.add_(1.0)
        return 0.5

    learner.thread.submit(update)
    assert agent._update_q_target(12)  # due (C = 12), but q_online is mid-update
    assert same(weights(agent.q_target), target_before)
    assert not agent._update_q_target(13)  # not due: nothing more is queued
    release.set()
    agent.wait_for_learner()
    assert same(weights(agent.q_target), weights(agent.q_online))
    assert not same(weights(agent.q_target), target_before)
    assert learner.thread.take_loss() == 0.5
    agent.close()


@pytest.mark.parametrize("tau,interval", [("1.0", "12"), ("0.5", "1")])
@pytest.mark.slow  # two real runs each, ~3.5 CPU-s (the one-update-behind test stays fast)
def test_with_random_actions_overlap_gives_bit_for_bit_the_one_thread_updates(tau, interval):
    """ε = 1: the policy is never asked, so both loops see the same transitions.

    Same batches, same targets, same order: the online and target weights, the optimizer's
    state and every loss agree exactly; only the loss reports come one training step later.
    τ = 0.5 syncs softly at every step: the four syncs deferred while an update runs must
    all be applied once it is done.
    """
    runs = {}
    for overlap in (False, True):
        agent, env, buffer = build(overlap=str(overlap), epsilon_start="1", epsilon_min="1", tau=tau,
                                     target_update_interval=interval)
        events = [e for e in agent.train(env, buffer, steps=60) if isinstance(e, StepEvent)]
        runs[overlap] = agent, events
        env.close()
    (serial, serial_events), (overlapped, overlapped_events) = runs[False], runs[True]
    assert [e.action for e in serial_events] == [e.action for e in overlapped_events]
    assert same(weights(serial.q_online), weights(overlapped.q_online))
    assert same(weights(serial.q_target), weights(overlapped.q_target))
    assert not same(weights(serial.q_target), weights(build()[0].q_target))  # it did learn
    serial_losses = [(e.step, e.loss) for e in serial_events if e.loss is not None]
    overlapped_losses = [(e.step, e.loss) for e in overlapped_events if e.loss is not None]
    assert [step for step, _ in serial_losses] == list(range(20, 61, 4))  # 11 updates
    # Each loss is reported at the next training step; the last one finished after the loop.
    assert overlapped_losses == [(step + 4, loss) for step, loss in serial_losses[:-1]]
    opt_a, opt_b = serial.optimizer.state_dict()["state"], overlapped.optimizer.state_dict()["state"]
    assert all(torch.equal(opt_a[k]["exp_avg"], opt_b[k]["exp_avg"]) for k in opt_a)


def test_the_acting_copy_is_exactly_one_update_behind(nature_env):
    """Greedy play: between two training steps the actions come from the weights of one update ago."""
    agent, env, buffer = build(nature_env, epsilon_start="0", epsilon_min="0")
    online_after: dict[int, list[torch.Tensor]] = {}  # training step -> weights after its update
    checked = 0
    previous_training_step = None
    for event in agent.train(env, buffer, steps=60):
        if not isinstance(event, StepEvent):
            continue
        agent.wait_for_learner()  # joins the update in flight; changes no value
        if event.step > 16 and event.step % 4 == 0:
            online_after[event.step] = weights(agent.q_online)
            if previous_training_step is not None:
                # Copied at this step, before its own update was handed over.
                assert same(weights(agent.q_actor), online_after[previous_training_step])
                assert not same(weights(agent.q_actor), online_after[event.step])
                checked += 1
            previous_training_step = event.step
    assert checked == 10


@pytest.mark.slow  # two real runs, ~3 CPU-s (the one-update-behind test stays fast)
def test_overlapped_training_is_deterministic_and_runs_on_a_second_thread():
    """ε falls from 1 to 0 over 60 steps so the lagging policy chooses many actions."""
    threads: set[str] = set()
    denormals: set[float] = set()
    results = []
    for _ in range(2):
        agent, env, buffer = build(epsilon_start="1", epsilon_min="0", epsilon_decay_steps="60")
        step = agent._gradient_step

        def spy(*args, step=step):
            threads.add(threading.current_thread().name)
            denormals.add(float(torch.tensor([1e-39]) * 2))  # 0 where denormals are flushed
            return step(*args)

        agent._gradient_step = spy
        events = [e for e in agent.train(env, buffer, steps=80) if isinstance(e, StepEvent)]
        results.append(([(e.action, e.loss) for e in events], weights(agent.q_online)))
        env.close()
    assert results[0][0] == results[1][0]
    assert same(results[0][1], results[1][1])
    assert threads and all(name.startswith("dqn-learner") for name in threads)
    assert denormals == {0.0}  # flush_denormal reaches the learner thread too


@pytest.mark.slow  # real training and a twin, ~1.3 CPU-s (the one-update-behind test stays fast)
def test_state_dict_waits_for_the_update_and_keeps_the_acting_copy():
    agent, env, buffer = build(epsilon_start="0", epsilon_min="0")
    events = agent.train(env, buffer, steps=60)
    for event in events:
        if isinstance(event, StepEvent) and event.step == 28:  # an update is in flight now
            break
    state = agent.state_dict()
    assert state["optimizer"]["state"][0]["step"] == 3  # steps 20, 24 and 28: the last one finished
    twin, twin_env, _ = build(epsilon_start="0", epsilon_min="0")
    twin.load_state_dict(state)
    assert same(weights(twin.q_actor), weights(agent.q_actor))
    assert same(weights(twin.q_online), weights(agent.q_online))
    assert not same(weights(twin.q_actor), weights(twin.q_online))  # one update apart
    events.close()
    env.close()
    twin_env.close()


def test_an_error_in_the_learner_thread_reaches_the_training_loop(nature_env):
    agent, env, buffer = build(nature_env)

    def broken(*_args):
        raise FloatingPointError("loss is nan")

    agent._gradient_step = broken
    with pytest.raises(FloatingPointError, match="loss is nan"):
        for _ in agent.train(env, buffer, steps=40):
            pass


@pytest.mark.slow  # three Nature-CNN runs on Pong, ~3-4 CPU-s (test_dqn_agent's CartPole decay check stays fast)
def test_a_decaying_learning_rate_is_set_before_each_update_the_same_in_both_loops():
    """learning_rate falls linearly to learning_rate_end over learning_rate_decay_steps agent
    steps; each update uses the rate of its own step, overlapped or not, bit for bit."""
    from dqn.config import ConfigError
    from dqn.schedules import linear_learning_rate

    decay = {"epsilon_start": "1", "epsilon_min": "1", "learning_rate": "0.001",
             "learning_rate_end": "0.0001", "learning_rate_decay_steps": "40"}
    runs = {}
    for overlap in (False, True):
        agent, env, buffer = build(overlap=str(overlap), **decay)
        rates = [(e.step, agent.optimizer.param_groups[0]["lr"]) for e in agent.train(env, buffer, steps=60)
                 if isinstance(e, StepEvent) and e.step > 16 and e.step % 4 == 0]
        agent.wait_for_learner()
        runs[overlap] = agent, rates
        env.close()
    expected = [(step, linear_learning_rate(step, 1e-3, 1e-4, 40)) for step in range(20, 61, 4)]
    assert runs[False][1] == runs[True][1] == expected
    assert expected[-1][1] == pytest.approx(1e-4) and expected[0][1] == pytest.approx(1e-3 - 0.5 * 9e-4)
    assert same(weights(runs[False][0].q_online), weights(runs[True][0].q_online))
    constant, env, buffer = build(overlap="false", **{**decay, "learning_rate_decay_steps": "0"})
    for _ in constant.train(env, buffer, steps=60):
        pass
    env.close()
    assert constant.optimizer.param_groups[0]["lr"] == 1e-3  # 0 steps: the rate never moves
    assert not same(weights(constant.q_online), weights(runs[False][0].q_online))
    with pytest.raises(ConfigError, match="learning_rate_end must be > 0"):
        get_preset("nature").with_overrides({"learning_rate_decay_steps": "10"})
