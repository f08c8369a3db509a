"""AgentDQN on real envs: acting, the Bellman update, target sync, ε, events, resume state."""

import io

import gymnasium as gym
import numpy as np
import pytest
import torch

from dqn.actions import map_env2model
from dqn.agent import AgentDQN
from dqn.config import get_preset
from dqn.envs import make_env
from dqn.events import EpisodeEvent, StepEvent
from dqn.replay import Experience, ReplayBuffer, build_replay_buffer
from dqn.seeding import set_config_seed

# Small networks on a shared 2-core CPU: one torch thread is faster and repeatable.
pytestmark = pytest.mark.usefixtures("one_torch_thread")


def cartpole(**overrides):
    base = {"learning_starts": "0", "batch_size": "16", "buffer_size": "500", "mlp_hidden": "32"}
    config = get_preset("cartpole").with_overrides({**base, **overrides})
    set_config_seed(config.seed)
    env = make_env(config)
    agent = AgentDQN.from_env(config, env, device="cpu")
    buffer = build_replay_buffer(config, env.observation_space.shape, "cpu", agent.map_env2model)
    return config, env, agent, buffer


def pong_config():
    return get_preset("seed").with_overrides({"buffer_size": "64", "batch_size": "8"})


@pytest.fixture(scope="module")
def pong_env():
    # One emulator for the module (building one loads the ROM, ~0.3 CPU-s): every test that
    # plays resets it first with a seed (its own, or the fresh agent's first reset), so no
    # game carries over from another test.
    env = make_env(pong_config())
    yield env
    env.close()


@pytest.fixture
def pong(pong_env):
    # A fresh agent per test: a module-wide one was trained by one test and then seen, no
    # longer a frozen copy of its twin, by another (the order decided the verdict).
    config = pong_config()
    set_config_seed(config.seed)
    agent = AgentDQN.from_env(config, pong_env, device="cpu")
    return config, pong_env, agent


def params_equal(a, b):
    return all(torch.equal(x, y) for x, y in zip(a.parameters(), b.parameters(), strict=True))


def test_target_twin_is_a_frozen_copy(pong):
    _, _, agent = pong
    assert params_equal(agent.q_online, agent.q_target)
    assert not agent.q_target.training and agent.q_online.training
    assert not any(p.requires_grad for p in agent.q_target.parameters())
    assert isinstance(agent.optimizer, torch.optim.RMSprop)


def test_select_action_random_at_epsilon_one_greedy_at_zero(pong):
    _, env, agent = pong
    state, _ = env.reset(seed=0)
    random_actions = {agent.select_action(1.0, state) for _ in range(200)}
    assert random_actions == {0, 2, 3}  # reduced env actions, all three seen
    q = agent.q_values(state)
    assert q.shape == (3,)
    greedy = (0, 3, 2)[int(q.argmax())]
    assert {agent.select_action(0.0, state) for _ in range(20)} == {greedy}
    # numpy states work too (the nature pipeline gives numpy arrays)
    assert agent.select_action(0.0, state.numpy()) == greedy


def test_the_agent_draws_its_random_actions_from_its_own_action_space(pong):
    """No env needed to act: Pong's 6 env actions are drawn and reduced, as from the env's space."""
    config, env, agent = pong
    state, _ = env.reset(seed=0)
    assert agent.action_space == gym.spaces.Discrete(6) == env.action_space
    bare = AgentDQN(config, (4, 84, 84), 3, device="cpu")  # built with no env at all
    assert bare.action_space == gym.spaces.Discrete(6)
    assert AgentDQN(get_preset("cartpole"), (4,), 2, device="cpu").action_space == gym.spaces.Discrete(2)
    bare.action_space.seed(7)  # at ε = 1 every call explores, whatever the coin says
    drawn = [bare.select_action(1.0, state) for _ in range(50)]
    reference = gym.spaces.Discrete(6, seed=7)  # the stream the env's own space gave before
    assert drawn == [(0, 0, 2, 3, 2, 3)[int(reference.sample())] for _ in range(50)]
    bare.action_space.seed(7)
    assert [bare.select_action(1.0, state) for _ in range(50)] == drawn  # a seed replays them
    # An action space given (evaluation's env) is drawn from instead, the agent's own is left alone.
    before = bare.action_space.np_random.bit_generator.state
    other = gym.spaces.Discrete(6, seed=1)
    expected = gym.spaces.Discrete(6, seed=1)
    assert [bare.select_action(1.0, state, action_space=other) for _ in range(20)] == \
        [(0, 0, 2, 3, 2, 3)[int(expected.sample())] for _ in range(20)]
    assert bare.action_space.np_random.bit_generator.state == before


def test_training_seeds_the_agents_action_space_at_the_first_reset():
    """The seed of the first reset (seed + episode) seeds the random actions, as before."""
    config, env, agent, buffer = cartpole(epsilon_start="1", epsilon_min="1", learning_starts="1000")
    actions = [e.action for e in agent.train(env, buffer, steps=40) if isinstance(e, StepEvent)]
    reference = gym.spaces.Discrete(2, seed=config.seed)
    assert actions == [int(reference.sample()) for _ in range(40)]
    env.close()


def test_train_q_online_returns_float_and_moves_only_q_online(pong):
    config, env, agent = pong
    buffer = ReplayBuffer(64, (4, 84, 84), 8, map_env2model=map_env2model, seed=0)
    assert agent._train_q_online(buffer) is None  # not enough yet
    agent.fill(env, buffer, percent=25)
    assert len(buffer) == 16
    target_before = [p.clone() for p in agent.q_target.parameters()]
    online_before = [p.clone() for p in agent.q_online.parameters()]
    loss = agent._train_q_online(buffer)
    assert isinstance(loss, float) and loss >= 0
    assert any(not torch.equal(a, b) for a, b in zip(online_before, agent.q_online.parameters(), strict=True))
    assert all(torch.equal(a, b) for a, b in zip(target_before, agent.q_target.parameters(), strict=True))


def test_bellman_target_and_mask():
    config, env, agent, _ = cartpole(gamma="0.9", batch_size="4")
    buffer = ReplayBuffer(4, (4,), 4, state_dtype=torch.float32, seed=0)
    states = torch.randn(4, 4)
    next_states = torch.randn(4, 4)
    actions, rewards, done = [0, 1, 1, 0], [1.0, 0.0, -1.0, 2.0], [False, True, False, True]
    for i in range(4):
        buffer.store(Experience(states[i], actions[i], rewards[i], next_states[i], done[i]))
    order = buffer.rng.bit_generator.state
    with torch.no_grad():
        next_max = agent.q_target(next_states).max(dim=1).values
        y = torch.tensor(rewards) + 0.9 * next_max * (1 - torch.tensor(done).float())
        yhat = agent.q_online(states)[torch.arange(4), torch.tensor(actions)]
        expected = float(((yhat - y) ** 2).mean())
    buffer.rng.bit_generator.state = order
    agent.loss_func = torch.nn.MSELoss()  # the expected value above is the squared error
    assert agent._train_q_online(buffer) == pytest.approx(expected, rel=1e-5)


def test_target_sync_in_episodes():
    config, env, agent, buffer = cartpole(target_update_unit="episodes", target_update_interval="3")
    synced_after = []
    for event in agent.train(env, buffer, episodes=7):
        if isinstance(event, EpisodeEvent):
            synced_after.append(params_equal(agent.q_online, agent.q_target))
    # Trained every step, so the twins differ except right after episodes 3 and 6.
    assert synced_after == [False, False, True, False, False, True, False]
    assert agent.episode == 7


def test_target_sync_in_steps():
    config, env, agent, buffer = cartpole(target_update_interval="25", train_frequency="1")
    synced = [params_equal(agent.q_online, agent.q_target)
              for event in agent.train(env, buffer, steps=60) if isinstance(event, StepEvent)]
    # Equal until the first update (a batch of 16 is in the buffer at step 16), then only at
    # the syncs after steps 25 and 50.
    assert [i + 1 for i, same in enumerate(synced) if same] == list(range(1, 16)) + [25, 50]
    assert agent.step == 60


def test_a_decaying_learning_rate_is_set_before_each_update():
    """learning_rate falls linearly to learning_rate_end over learning_rate_decay_steps agent
    steps and is then held; 0 steps keeps it constant (a small MLP: the fast loop's check; the
    Nature-CNN test in test_dqn_overlap.py shows both loops set the same rates bit for bit)."""
    from dqn.config import ConfigError
    from dqn.schedules import linear_learning_rate

    decay = {"learning_rate": "0.001", "learning_rate_end": "0.0001", "learning_rate_decay_steps": "40",
             "train_frequency": "4"}
    config, env, agent, buffer = cartpole(**decay)
    rates = [(e.step, agent.optimizer.param_groups[0]["lr"]) for e in agent.train(env, buffer, steps=60)
             if isinstance(e, StepEvent) and e.loss is not None]
    env.close()
    assert rates == [(step, linear_learning_rate(step, 1e-3, 1e-4, 40)) for step in range(16, 61, 4)]
    assert rates[-1][1] == pytest.approx(1e-4) and rates[1][1] == pytest.approx(1e-3 - 0.5 * 9e-4)
    config, env, constant, buffer = cartpole(**{**decay, "learning_rate_decay_steps": "0"})
    for _ in constant.train(env, buffer, steps=60):
        pass
    env.close()
    assert constant.optimizer.param_groups[0]["lr"] == 1e-3  # 0 steps: the rate never moves
    with pytest.raises(ConfigError, match="learning_rate_end must be > 0"):
        get_preset("cartpole").with_overrides({"learning_rate_decay_steps": "10"})


def test_train_honours_learning_starts_and_train_frequency():
    config, env, agent, buffer = cartpole(learning_starts="20", train_frequency="4")
    events = [e for e in agent.train(env, buffer, steps=40) if isinstance(e, StepEvent)]
    trained = [e.step for e in events if e.loss is not None]
    assert trained == [24, 28, 32, 36, 40]
    assert [e.step for e in events] == list(range(1, 41))


def test_linear_epsilon_per_step_and_exponential_per_episode():
    config, env, agent, buffer = cartpole(epsilon_decay_steps="100", epsilon_min="0.05")
    epsilons = [e.epsilon for e in agent.train(env, buffer, steps=30) if isinstance(e, StepEvent)]
    assert epsilons[0] == 1.0 and epsilons[10] == pytest.approx(1.0 - 10 * 0.95 / 100)
    assert agent.epsilon == pytest.approx(1.0 - 30 * 0.95 / 100)

    config, env, agent, buffer = cartpole(epsilon_schedule="exponential", epsilon_start="0.9",
                                          epsilon_decay="0.5", epsilon_min="0.2")
    episode_eps = [e.epsilon for e in agent.train(env, buffer, episodes=4) if isinstance(e, EpisodeEvent)]
    assert episode_eps == pytest.approx([0.45, 0.225, 0.2, 0.2])


def test_truncation_is_not_terminal_unless_joined():
    for joined, expected in (("false", False), ("true", True)):
        config = get_preset("cartpole").with_overrides({"joined_done": joined, "learning_starts": "1000"})
        env = gym.make("CartPole-v1", max_episode_steps=5)  # ends by time limit only
        agent = AgentDQN.from_env(config, env, device="cpu")
        buffer = build_replay_buffer(config, (4,), "cpu")
        list(agent.train(env, buffer, episodes=2))
        assert len(buffer) == 10
        assert buffer.done[:10].tolist() == ([False] * 4 + [expected]) * 2


def test_episode_events_sum_rewards_and_count_pong_frames(pong):
    config, env, agent = pong
    buffer = ReplayBuffer(64, (4, 84, 84), 8, map_env2model=map_env2model, seed=0)
    events = list(agent.train(env, buffer, steps=12))
    steps = [e for e in events if isinstance(e, StepEvent)]
    assert len(steps) == 12 and all(e.action in (0, 2, 3) for e in steps)
    assert steps[-1].frames - steps[0].frames == 11 * 20  # 20 emulator frames per agent step
    assert all(e.loss is not None for e in steps[8:])  # trains once a batch is in the buffer


def test_fill_leaves_counters_alone_and_reports_progress():
    config, env, agent, buffer = cartpole()
    seen = []
    stored = agent.fill(env, buffer, percent=20, progress=lambda done, target: seen.append((done, target)))
    assert stored == len(buffer) == 100 and seen[-1] == (100, 100)
    assert (agent.step, agent.episode, agent.epsilon) == (0, 0, 1.0)
    with pytest.raises(ValueError, match="percent"):
        agent.fill(env, buffer, percent=120)


def test_run_returns_one_return_per_episode():
    config, env, agent, _ = cartpole()
    returns = agent.run(env, episodes=3, epsilon=0.0, seed=1)
    assert len(returns) == 3 and all(r >= 1 for r in returns)
    assert agent.step == 0  # evaluation does not train


def test_state_dict_round_trip_is_weights_only_safe():
    config, env, agent, buffer = cartpole()
    list(agent.train(env, buffer, steps=50))
    blob = io.BytesIO()
    torch.save(agent.state_dict(), blob)
    blob.seek(0)
    restored_state = torch.load(blob, weights_only=True)
    twin = AgentDQN.from_env(config, env, device="cpu")
    twin.load_state_dict(restored_state)
    assert (twin.step, twin.episode, twin.epsilon, twin.frames) == (agent.step, agent.episode, agent.epsilon, agent.frames)
    assert params_equal(twin.q_online, agent.q_online) and params_equal(twin.q_target, agent.q_target)
    assert not any(p.requires_grad for p in twin.q_target.parameters())
    assert twin.optimizer.state_dict()["state"].keys() == agent.optimizer.state_dict()["state"].keys()


# Each ~0.8 CPU-s of real Pong training: the fast loop keeps the nature preset's own parts.
@pytest.mark.parametrize("replay,overlap", [pytest.param("uniform", False, marks=pytest.mark.slow),
                                            pytest.param("frames", False, marks=pytest.mark.slow),
                                            ("frames", True)])
def test_nature_pipeline_states_are_numpy_and_train(replay, overlap):
    config = get_preset("nature").with_overrides({"buffer_size": "40", "batch_size": "4",
                                                  "learning_starts": "8", "replay": replay,
                                                  "overlap": str(overlap)})
    env = make_env(config)
    agent = AgentDQN.from_env(config, env, device="cpu")
    assert agent.n_actions == 6 and isinstance(agent.optimizer, torch.optim.Adam)
    state, _ = env.reset(seed=0)
    assert isinstance(state, np.ndarray) and state.shape == (4, 84, 84) and state.dtype == np.uint8
    buffer = build_replay_buffer(config, env.observation_space.shape, "cpu")
    events = [e for e in agent.train(env, buffer, steps=16) if isinstance(e, StepEvent)]
    assert len(buffer) == 16
    # Every 4th step once past learning_starts: steps 12 and 16; 4 emulator frames per step.
    # With overlap a loss is reported at the training step where its update finished: the
    # update of step 12 at step 16; the one of step 16 finishes as train() returns.
    assert [e.step for e in events if e.loss is not None] == ([16] if overlap else [12, 16])
    assert agent.optimizer.state_dict()["state"][0]["step"] == 2  # both updates ran
    assert events[-1].frames - events[0].frames == 15 * 4
    env.close()
