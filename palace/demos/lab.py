"""The demos' lab: what every room's demos and `palace.predictions` share.

One lock and one torch thread for every experiment, the seed preset on the CPU, one Pong
emulator (created once; the Drawing Table reads it raw, the other rooms through the seed
preset's pipeline around it), and the experiments that a demo and a `predict` prompt both run,
so a prediction imports from here (or from `dqn`), never from a room's demo module. torch and
gymnasium are imported inside the functions: importing this module stays cheap.
"""

from __future__ import annotations

import contextlib
import functools
import os
import random
import threading
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

import numpy as np

from palace.demos.base import DemoParamError

if TYPE_CHECKING:
    import gymnasium

ENV_ID = "PongNoFrameskip-v4"
POOL_SIZE = 48  # transitions in the shared pool (48 agent steps ≈ 1,000 emulator frames)

# One lock for every demo: torch's thread count is process-wide, and the shared objects (the
# emulator, a cached agent) must not be used by two worker threads at once. Re-entrant, so a
# helper that takes it may run inside a demo that already holds it.
DEMO_LOCK = threading.RLock()


@contextlib.contextmanager
def one_torch_thread() -> Iterator[None]:
    """Run the body under DEMO_LOCK with torch on one thread, then restore the thread count.

    Demo tensors are small: on a busy 2-core machine torch's second thread made a 210×160
    channel mean ~50× slower (~45 ms against ~0.6 ms on one thread, measured under load).
    """
    import torch

    with DEMO_LOCK:
        previous = torch.get_num_threads()
        torch.set_num_threads(1)
        try:
            yield
        finally:
            torch.set_num_threads(previous)


@functools.cache
def seed_config() -> Any:
    """The article's preset, on the CPU (a demo never needs a GPU)."""
    from dqn.config import get_preset

    return get_preset("seed").with_overrides({"device": "cpu"})


# ---------------------------------------------------------------- the one Pong emulator


@functools.cache
def pong_env() -> gymnasium.Env:
    """The shared raw Pong emulator (no wrapper), created on first use. Use it under `one_torch_thread()`.

    Every user resets it before playing. Not seeded here: a seeded reset reloads the ROM
    (~0.3 CPU-s), and PongNoFrameskip-v4 has no sticky actions, so the emulator draws no random
    numbers: a plain reset() plays exactly the game a seeded one does, whatever the seed
    (tests/test_pong_session.py and tests/test_demos_lab.py pin it).
    """
    import gymnasium

    from dqn.envs import register_ale

    register_ale()  # also silences ALE's banner, which would scribble over the TUI
    return gymnasium.make(ENV_ID)


def wrapper(skip: int = 4, interpolation_mode: str = "nearest") -> Any:
    """A fresh PreprocessingWrapper (the article's pipeline) around the shared emulator."""
    from dqn.preprocessing import PreprocessingWrapper

    return PreprocessingWrapper(pong_env(), skip=skip, interpolation_mode=interpolation_mode)


@functools.cache
def seed_pong_env() -> Any:
    """The seed preset's pipeline (what `dqn.envs.make_env` builds for it) around the shared emulator."""
    from dqn.preprocessing import PreprocessingWrapper

    c = seed_config()
    return PreprocessingWrapper(pong_env(), skip=c.skip, resize=c.resize,
                                concatenate=c.concatenate, interpolation_mode=c.interpolation_mode)


# ---------------------------------------------------------------- networks and real states


def seeded_network(seed: int, actions: int = 3) -> Any:
    """A fresh Nature CNN with torch seed `seed`, built without touching the global generator."""
    import torch

    from dqn.network import Network

    with torch.random.fork_rng():
        torch.manual_seed(seed)
        return Network(input_size=4, actions=actions)


def old_network(device: str) -> Any:
    """The article's first attempt (128·7×7, 64·5×5, 32·3×3, all stride 1), for comparison."""
    import torch
    from torch import nn

    # Built directly on `device`: on "meta" no weight memory is ever allocated (its dense layer
    # alone would take 340 MB). 84 → 78 → 74 → 72 with stride 1, so the flatten gives 32·72·72.
    with torch.device(device):
        return nn.Sequential(nn.Conv2d(4, 128, 7), nn.ReLU(), nn.Conv2d(128, 64, 5), nn.ReLU(),
                             nn.Conv2d(64, 32, 3), nn.ReLU(), nn.Flatten(),
                             nn.Linear(32 * 72 * 72, 512), nn.ReLU(), nn.Linear(512, 3))


@functools.cache
def _transition_pool() -> list[tuple[Any, int, float, Any, bool]]:
    import random as stdlib_random

    from dqn.actions import MODEL_ACTIONS

    picker = stdlib_random.Random(7)  # a fixed little game: the pool is the same in every session
    prep = wrapper()
    state, _ = prep.reset()
    pool = []
    for _ in range(POOL_SIZE):
        action = picker.choice(MODEL_ACTIONS)
        next_state, reward, terminated, truncated, _ = prep.step(action)
        pool.append((state, action, reward, next_state, terminated or truncated))
        state = next_state
    return pool


def transition_pool() -> list[tuple[Any, int, float, Any, bool]]:
    """(state, env action, reward, next_state, done) from real Pong play, made once."""
    with one_torch_thread():
        return _transition_pool()


def state_batch(batch: int, seed: int) -> Any:
    """`batch` distinct pool states, [batch, 4, 84, 84] float in [0, 1], as the network wants them."""
    import torch

    pool = transition_pool()
    picks = torch.randperm(len(pool), generator=torch.Generator().manual_seed(seed))[:batch]
    states = torch.stack([pool[int(i)][0] for i in picks])  # uint8 [B, 4, 84, 84]
    return states.float().div_(255.0)


@functools.lru_cache(maxsize=32)
def real_transition(seed: int, model_action: int) -> Any:
    """One real Pong transition through the seed preset's pipeline, as an Experience.

    Cached per (seed, action): a seeded reset reloads the ROM, the slowest part of the demo.
    """
    from dqn.actions import map_model_action
    from dqn.replay import Experience

    with one_torch_thread():
        env = seed_pong_env()
        state, _ = env.reset(seed=seed)
        for _ in range(5):  # 100 emulator frames: the ball has been served, play is on
            state, *_ = env.step(0)
        action = map_model_action(model_action)
        next_state, reward, terminated, truncated, _ = env.step(action)
        return Experience(state.clone(), action, float(reward), next_state.clone(),
                          bool(terminated or truncated))


# ---------------------------------------------------------------- one gradient step (twins)


def pool_agent(learning_rate: float, batch: int, seed: int) -> tuple[Any, Any]:
    """A real AgentDQN of the seed preset and a ReplayBuffer holding the real transition pool.

    Call under `one_torch_thread()`.
    """
    import torch

    from dqn.actions import map_env2model
    from dqn.agent import AgentDQN
    from dqn.config import get_preset
    from dqn.replay import Experience, ReplayBuffer

    config = get_preset("seed").with_overrides({"learning_rate": str(learning_rate), "seed": str(seed)})
    with torch.random.fork_rng():
        torch.manual_seed(seed)
        agent = AgentDQN(config, (4, 84, 84), 3, device="cpu")
    buffer = ReplayBuffer(POOL_SIZE, (4, 84, 84), batch, "cpu", map_env2model, seed=seed)
    for transition in transition_pool():
        buffer.store(Experience(*transition))
    return agent, buffer


def weight_gap(agent: Any) -> float:
    """The largest absolute difference between any q_online weight and its q_target twin."""
    import torch

    with torch.no_grad():
        return max(float((a - b).abs().max())
                   for a, b in zip(agent.q_online.parameters(), agent.q_target.parameters(), strict=True))


def first_step_gap(learning_rate: float, batch: int = 16, seed: int = 0) -> float:
    """How far one real `_train_q_online` step moves q_online away from q_target."""
    with one_torch_thread():
        agent, buffer = pool_agent(learning_rate, batch, seed)
        agent._train_q_online(buffer)
        return weight_gap(agent)


# ---------------------------------------------------------------- replay buffers


def slot_bytes(frames: int, side: int, state_dtype: str) -> dict[str, int]:
    """Bytes per slot of each field of a real ReplayBuffer (measured on a 2-slot buffer)."""
    import torch

    from dqn.replay import ReplayBuffer

    dtype = {"uint8": torch.uint8, "float32": torch.float32}[state_dtype]
    buffer = ReplayBuffer(2, (frames, side, side), 1, state_dtype=dtype, seed=0)
    fields = ("states", "actions", "rewards", "next_states", "done")
    return {name: getattr(buffer, name)[0].nbytes for name in fields}


def rewarding_shares(stream_length: int, win_rate: float, loss_rate: float, batch_size: int,
                     batches: int, seed: int) -> dict[str, Any]:
    """Store one synthetic Pong-like reward stream in both buffers; share of wins when sampled."""
    import torch

    from dqn.replay import BinaryReplayBuffer, Experience, ReplayBuffer

    rng = np.random.default_rng(seed)
    draws = rng.random(stream_length)
    rewards = np.where(draws < win_rate, 1.0, np.where(draws < win_rate + loss_rate, -1.0, 0.0))
    if not (rewards > 0).any():
        rewards[stream_length // 2] = 1.0  # the binary buffer needs at least one win to sample
    wins = int((rewards > 0).sum())
    # Tiny states (each holds its step number): this demo is about rewards, not pixels.
    plain = ReplayBuffer(stream_length, (1,), batch_size, state_dtype=torch.float32, seed=seed)
    binary = BinaryReplayBuffer(2 * stream_length, (1,), batch_size, state_dtype=torch.float32,
                                seed=seed)
    states = torch.arange(stream_length + 1, dtype=torch.float32).unsqueeze(1)
    for step, reward in enumerate(rewards.tolist()):
        experience = Experience(states[step], 0, reward, states[step + 1], False)
        plain.store(experience)
        binary.store(experience)
    half = binary.win_replay_buffer.batch_size
    if len(binary.win_replay_buffer) < half:
        raise DemoParamError(f"win_rate = {win_rate:g}: only {wins} rewarding transitions in "
                             f"{stream_length:,}, the win side needs {half} for half a batch; "
                             "raise win_rate or stream_length")
    plain_share, binary_share = [], []
    for _ in range(batches):
        plain_share.append(float((plain.sample_batch()[2] > 0).float().mean()))
        binary_share.append(float((binary.sample_batch()[2] > 0).float().mean()))
    return {"natural": wins / stream_length, "wins": wins, "losses": int((rewards < 0).sum()),
            "plain": float(np.mean(plain_share)), "binary": float(np.mean(binary_share)),
            "plain_per_batch": plain_share, "binary_per_batch": binary_share,
            "win_side": len(binary.win_replay_buffer), "other_side": len(binary.other_replay_buffer)}


@functools.cache
def _cartpole_agent() -> tuple[Any, Any]:
    import torch

    from dqn.agent import AgentDQN
    from dqn.config import get_preset
    from dqn.envs import make_env

    config = get_preset("cartpole").with_overrides({"device": "cpu"})
    env = make_env(config)
    with torch.random.fork_rng(), one_torch_thread():
        torch.manual_seed(0)
        agent = AgentDQN.from_env(config, env)
    return agent, env


def fill_count(size: int, percent: float) -> int:
    """len() of a fresh CartPole ReplayBuffer after the real AgentDQN.fill(percent)."""
    import torch

    from dqn.replay import ReplayBuffer

    agent, env = _cartpole_agent()
    buffer = ReplayBuffer(size, env.observation_space.shape, 1, state_dtype=torch.float32, seed=0)
    with DEMO_LOCK:
        agent.fill(env, buffer, percent=percent)
    return len(buffer)


# ---------------------------------------------------------------- two workers (overlap)


def overlap_run(steps: int, train_every: int, overlap: bool, epsilon: float) -> dict[str, Any]:
    """A real CartPole training run (small MLP) with or without overlap, watched step by step.

    Returns, for every training step, how many updates q_online has finished and which of them
    the acting copy holds, plus the final online weights. Call inside `one_torch_thread()`.
    """
    import torch

    from dqn.agent import AgentDQN
    from dqn.config import get_preset
    from dqn.envs import make_env
    from dqn.events import StepEvent
    from dqn.replay import build_replay_buffer
    from dqn.seeding import set_config_seed

    config = get_preset("cartpole").with_overrides({
        "overlap": overlap, "train_frequency": train_every, "learning_starts": 8, "batch_size": 8,
        "buffer_size": 500, "mlp_hidden": "32", "epsilon_start": epsilon, "epsilon_min": epsilon,
        "device": "cpu", "seed": 5})
    set_config_seed(config.seed)
    env = make_env(config)
    try:
        agent = AgentDQN.from_env(config, env)
        buffer = build_replay_buffer(config, env.observation_space.shape, "cpu", agent.map_env2model)

        def flat(network: Any) -> Any:
            return torch.cat([p.detach().reshape(-1) for p in network.parameters()]).clone()

        history = [flat(agent.q_online)]  # history[k]: the weights after update k
        rows = []
        for event in agent.train(env, buffer, steps=steps):
            if not isinstance(event, StepEvent):
                continue
            agent.wait_for_learner()  # joins the update in flight; changes no value
            online = flat(agent.q_online)
            if not torch.equal(online, history[-1]):
                history.append(online)
            if event.step > config.learning_starts and event.step % train_every == 0:
                actor = flat(agent.q_actor)
                held = next(k for k in range(len(history) - 1, -1, -1) if torch.equal(actor, history[k]))
                rows.append((event.step, len(history) - 1, held))
        return {"rows": rows, "weights": history[-1]}
    finally:
        env.close()


# ---------------------------------------------------------------- seeding (CartPole)


@contextlib.contextmanager
def preserved_global_rngs() -> Iterator[None]:
    """set_config_seed reseeds the process-wide generators; give the app its own back after."""
    import torch

    py_state, np_state = random.getstate(), np.random.get_state()
    hash_seed = os.environ.get("PYTHONHASHSEED")
    with torch.random.fork_rng():
        try:
            yield
        finally:
            random.setstate(py_state)
            np.random.set_state(np_state)
            if hash_seed is None:
                os.environ.pop("PYTHONHASHSEED", None)
            else:
                os.environ["PYTHONHASHSEED"] = hash_seed


@functools.cache
def cartpole_env() -> Any:
    import gymnasium as gym

    return gym.make("CartPole-v1")


@functools.cache
def cartpole_states() -> tuple[Any, ...]:
    """Real CartPole observations from one seeded random episode (float32 [4] each)."""
    env = cartpole_env()
    state, _ = env.reset(seed=0)
    env.action_space.seed(0)
    states = [state]
    while len(states) < 100:
        state, _, terminated, truncated, _ = env.step(int(env.action_space.sample()))
        states.append(state)
        if terminated or truncated:
            state, _ = env.reset()
            states.append(state)
    return tuple(states)


def _seeded_run(seed: int, n_actions: int, epsilon: float) -> dict[str, list]:
    """One short run from set_config_seed(seed): ε-greedy actions, a sampled batch, a weight."""
    import torch

    from dqn.agent import AgentDQN
    from dqn.config import get_preset
    from dqn.replay import Experience, ReplayBuffer
    from dqn.seeding import set_config_seed

    set_config_seed(seed)
    config = get_preset("cartpole").with_overrides({"seed": seed, "device": "cpu"})
    agent = AgentDQN(config, (4,), 2)
    states = cartpole_states()
    agent.action_space.seed(seed)  # the random actions' stream (the coin is seeded by config.seed)
    actions = [agent.select_action(epsilon, states[i]) for i in range(n_actions)]
    buffer = ReplayBuffer(64, (4,), 8, state_dtype=torch.float32)  # sampler seeded from numpy
    for slot in range(64):
        marker = torch.tensor([float(slot), 0.0, 0.0, 0.0])  # the state remembers its slot
        buffer.store(Experience(marker, 0, 0.0, marker, False))
    slots = [int(v) for v in buffer.sample_batch()[0][:, 0].tolist()]
    weight = float(next(agent.q_online.parameters()).detach().flatten()[0])
    return {"actions": actions, "slots": slots, "weight": [weight]}


def seeded_runs(seed: int, other_seed: int, n_actions: int, epsilon: float) -> list[dict[str, list]]:
    """Runs for seed, seed again and other_seed, leaving the app's own generators untouched."""
    with one_torch_thread(), preserved_global_rngs():
        return [_seeded_run(s, n_actions, epsilon) for s in (seed, seed, other_seed)]
