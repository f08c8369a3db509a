"""Plumb Line demos: ε-greedy choices and the replay buffer, on the real `dqn` modules.

Every demo calls the real code: `AgentDQN.select_action`, `ReplayBuffer`, `BinaryReplayBuffer`,
`AgentDQN.fill` and a real ALE Pong transition through the `seed` preset's pipeline. Expensive
things (the agent's two Nature CNNs, the Pong emulator, a Pong-sized buffer) are built once, on
first use, behind a lock (the TUI runs demos in worker threads). torch and gymnasium are
imported inside the functions, so importing this module stays cheap.
"""

from __future__ import annotations

import functools
import random
import time
from collections import deque
from typing import Annotated, Any

import numpy as np

from palace.demos.base import Choice, DemoParamError, Range, demo
from palace.demos.blocks import Block, Image, Series, Table, Text
from palace.demos.lab import (
    one_torch_thread,
    real_transition,
    rewarding_shares,
    seed_config,
    seed_pong_env,
    slot_bytes,
)

MODEL_ACTION_CHOICES = ("NOOP", "DOWN", "UP")




# ---------------------------------------------------------------- shared, built once


@functools.cache
def shared_agent() -> Any:
    """An untrained AgentDQN of the seed preset, with fixed initial weights (torch seed 0)."""
    import torch

    from dqn.agent import AgentDQN

    with torch.random.fork_rng(), one_torch_thread():
        torch.manual_seed(0)
        return AgentDQN(seed_config(), (4, 84, 84), 3)


@functools.cache
def shared_pong_state() -> Any:
    """A real Pong state (uint8 [4, 84, 84]) a little into a seeded game, ball in play."""
    with one_torch_thread():  # the wrapper's small torch ops crawl on 2 busy threads
        env = seed_pong_env()
        state, _ = env.reset(seed=0)
        for _ in range(20):  # 20 agent steps = 400 emulator frames: the ball has been served
            state, *_ = env.step(0)
        return state.clone()


# ---------------------------------------------------------------- helpers (also used by predictions)


def count_actions(epsilon: float, draws: int, seed: int) -> dict[str, Any]:
    """Call the real select_action `draws` times on one fixed Pong state and count the outcomes.

    A draw counts as random when the agent's own coin flip fell below ε; the flip is replayed
    from the same seeded generator, so the split is exact, not inferred from the actions.
    """
    import gymnasium

    from dqn.actions import ENV_ACTION_NAMES, map_env2model

    agent = shared_agent()
    state = shared_pong_state()
    random_by_action = dict.fromkeys(MODEL_ACTION_CHOICES, 0)
    greedy_by_action = dict.fromkeys(MODEL_ACTION_CHOICES, 0)
    with one_torch_thread():
        # A coin and a draw of Pong's 6 env actions of this call's own, seeded so a seed
        # reproduces the counts; the shared agent's own streams (its fills) are left alone.
        coin, actions = random.Random(seed), gymnasium.spaces.Discrete(len(ENV_ACTION_NAMES), seed=seed)
        replay = random.Random(seed)
        for _ in range(draws):
            explored = replay.random() < epsilon
            env_action = agent.select_action(epsilon, state, coin=coin, action_space=actions)
            name = MODEL_ACTION_CHOICES[map_env2model(env_action)]
            (random_by_action if explored else greedy_by_action)[name] += 1
        q_values = agent.q_values(state).tolist()
    by_action = {name: random_by_action[name] + greedy_by_action[name] for name in MODEL_ACTION_CHOICES}
    return {"random": sum(random_by_action.values()), "greedy": sum(greedy_by_action.values()),
            "random_by_action": random_by_action, "greedy_by_action": greedy_by_action,
            "by_action": by_action, "q_values": q_values}


def _kb(n: float) -> str:
    return f"{n:,.0f} B" if n < 10_000 else f"{n / 1000:,.1f} kB"


def _size(n: float) -> str:
    for unit, scale in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= scale:
            return f"{n / scale:,.2f} {unit}"
    return f"{n:,.0f} B"


# ---------------------------------------------------------------- demos


@demo("ε-greedy: Mr. Krabs' coin over many draws")
def epsilon_greedy_counts(epsilon: Annotated[float, Range(0.0, 1.0)] = 0.9,
                          draws: Annotated[int, Range(10, 2000)] = 1000,
                          seed: Annotated[int, Range(0, 10_000)] = 0) -> list[Block]:
    """Call the real select_action many times on one Pong state: random vs greedy picks."""
    counts = count_actions(epsilon, draws, seed)
    q = counts["q_values"]
    best = MODEL_ACTION_CHOICES[int(np.argmax(q))]
    rows = [[name, counts["random_by_action"][name], counts["greedy_by_action"][name],
             counts["by_action"][name], f"{q[i]:+.4f}"] for i, name in enumerate(MODEL_ACTION_CHOICES)]
    rows.append(["total", counts["random"], counts["greedy"], draws, ""])
    return [
        Text(f"**ε = {epsilon:g}**, {draws:,} calls of `AgentDQN.select_action` on one real Pong "
             f"state: **{counts['random']:,} random** ({counts['random'] / draws:.1%}) and "
             f"**{counts['greedy']:,} greedy** ({counts['greedy'] / draws:.1%}); expected "
             f"{epsilon:.1%} random."),
        Table(["action", "random (casino)", "greedy (counting)", "all", "Q_online(s, a)"], rows,
              title="Actions chosen, by branch"),
        Text(f"The greedy picks all land on **{best}**, the largest Q-value of this untrained "
             "network for this state; the random picks spread over the three actions "
             "(two of Pong's six env actions map to each)."),
    ]


@demo("Replay memory: bytes as uint8 vs float32")
def buffer_memory(buffer_size: Annotated[int, Range(1, 10_000_000)] = 50_000,
                  frames: Annotated[int, Range(1, 16)] = 4,
                  side: Annotated[int, Range(8, 210)] = 84) -> list[Block]:
    """Measure a real ReplayBuffer's bytes per slot and scale them to a whole buffer."""
    import torch

    from dqn.replay import Experience, ReplayBuffer

    small = slot_bytes(frames, side, "uint8")
    wide = slot_bytes(frames, side, "float32")
    rows = [[name, _kb(small[name]), _kb(wide[name])] for name in small]
    per_small, per_wide = sum(small.values()), sum(wide.values())
    rows.append(["one transition", _kb(per_small), _kb(per_wide)])
    rows.append([f"{buffer_size:,} transitions", _size(per_small * buffer_size), _size(per_wide * buffer_size)])
    frame = side * side
    # In-place safety: sample from a buffer of all-255 states and look at the stored data again.
    with one_torch_thread():
        buffer = ReplayBuffer(2, (frames, side, side), 2, seed=0)
        white = torch.full((frames, side, side), 255, dtype=torch.uint8)
        for _ in range(2):
            buffer.store(Experience(white, 0, 0.0, white, False))
        batch = buffer.sample_batch()[0]
    return [
        Text(f"One {side}×{side} frame: **{frame:,} B** as uint8, **{4 * frame:,} B** as float32. "
             f"A state of {frames} frames: {frames * frame:,} B vs {4 * frames * frame:,} B. "
             "State and next state are stored separately, so pixels count twice per transition."),
        Table(["field (per slot)", "uint8 states", "float32 states"], rows,
              title="Measured on dqn.replay.ReplayBuffer"),
        Text(f"uint8 saves **{1 - per_small / per_wide:.1%}** of the memory. Sampling turns a "
             f"batch into float32 in [0, 1]: batch max {float(batch.max()):g} ({batch.dtype}), while "
             f"the stored states keep max {int(buffer.states.max())} ({buffer.states.dtype}): "
             "div_ worked on a copy."),
    ]


@functools.cache
def _index_probe(n: int) -> tuple[Any, deque[int]]:
    import torch

    return torch.arange(n), deque(range(n))


@functools.cache
def _pong_buffer(size: int) -> tuple[Any, deque[Any]]:
    """A full Pong-sized ReplayBuffer, and a deque of the same transitions (views, no copies)."""
    import torch

    from dqn.replay import Experience, ReplayBuffer

    _pong_buffer.cache_clear()  # keep only one of these (each is size × 56 kB) alive
    buffer = ReplayBuffer(size, (4, 84, 84), 32, seed=0)
    generator = torch.Generator().manual_seed(0)
    noise = torch.randint(0, 256, (8, 4, 84, 84), dtype=torch.uint8, generator=generator)
    memory: deque[Any] = deque(maxlen=size)
    for i in range(size):
        buffer.store(Experience(noise[i % 8], 0, 0.0, noise[(i + 1) % 8], False))
        memory.append(Experience(buffer.states[i], 0, 0.0, buffer.next_states[i], False))
    return buffer, memory


def _median_seconds(fn: Any, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


@demo("Sampling speed: preallocated tensor vs collections.deque")
def sampling_speed(buffer_size: Annotated[int, Range(100, 2000)] = 1000,
                   batch_size: Annotated[int, Range(1, 256)] = 32,
                   repeats: Annotated[int, Range(1, 50)] = 10) -> list[Block]:
    """Time one random batch from the real ReplayBuffer against a deque of the same transitions."""
    import torch

    batch_size = min(batch_size, buffer_size)
    rng = random.Random(0)
    with one_torch_thread():
        buffer, memory = _pong_buffer(buffer_size)

        def from_deque() -> Any:
            # The same batch the buffer returns, built element by element from the deque.
            picks = [memory[i] for i in rng.sample(range(len(memory)), batch_size)]
            states = torch.stack([p.state for p in picks]).float().div_(255.0)
            next_states = torch.stack([p.next_state for p in picks]).float().div_(255.0)
            actions = torch.tensor([p.action for p in picks], dtype=torch.long)
            rewards = torch.tensor([p.reward for p in picks], dtype=torch.float32)
            done = torch.tensor([p.done for p in picks], dtype=torch.bool)
            return states, actions, rewards, next_states, done

        def with_fancy_indexing() -> Any:
            # The same preallocated tensors, gathered with tensor[index] instead of index_select.
            index = torch.tensor(rng.sample(range(len(buffer)), batch_size))
            states = buffer.states[index].float().div_(255.0)
            next_states = buffer.next_states[index].float().div_(255.0)
            actions = buffer.actions[index].long()
            return states, actions, buffer.rewards[index], next_states, buffer.done[index]

        tensor_s = _median_seconds(lambda: buffer.sample_batch(batch_size), repeats)
        fancy_s = _median_seconds(with_fancy_indexing, repeats)
        deque_s = _median_seconds(from_deque, repeats)
        # Pure indexing: fetch batch_size random elements from containers of growing length.
        sizes = [1_000, 10_000, 100_000, 1_000_000]
        tensor_us, deque_us = [], []
        for n in sizes:
            values, linked = _index_probe(n)
            picks = [rng.randrange(n) for _ in range(batch_size)]
            index = torch.tensor(picks)
            tensor_us.append(1e6 * _median_seconds(lambda v=values, i=index: v[i], repeats))
            deque_us.append(1e6 * _median_seconds(lambda d=linked, p=picks: [d[j] for j in p], repeats))
    timings = {"ReplayBuffer.sample_batch": tensor_s, "tensor[index]": fancy_s, "the deque": deque_s}
    return [
        Table(["buffer", "one batch (median)", "note"], [
            ["ReplayBuffer.sample_batch", f"{tensor_s * 1000:.2f} ms", "index_select, all five fields"],
            ["same tensors, tensor[index]", f"{fancy_s * 1000:.2f} ms", "fancy indexing, same fields"],
            ["deque + torch.stack", f"{deque_s * 1000:.2f} ms", "the same five fields, one by one"],
        ], title=f"A batch of {batch_size} from {buffer_size:,} Pong transitions"),
        Series([float(n) for n in sizes], {"tensor": tensor_us, "deque": deque_us},
               title=f"Fetch {batch_size} random elements (µs, median of {repeats})",
               x_label="elements stored", y_label="µs"),
        Text(f"Fastest here: **{min(timings, key=timings.get)}**. For a small buffer every way "
             "pays mostly for copying and converting pixels, and how the tensor is indexed "
             "matters (tensor[index] goes through PyTorch's general advanced-indexing path, "
             "index_select is a plain row copy). The deque's weakness is reaching the slots. "
             "At 1,000,000 elements "
             f"the deque needs **{deque_us[-1]:.0f} µs** for {batch_size} random elements, the "
             f"tensor **{tensor_us[-1]:.0f} µs**: a deque walks its blocks towards the middle "
             "(O(n)), a tensor jumps straight to the slot (O(1)). Timings are noisy on a busy "
             "machine."),
    ]


@demo("BinaryReplayBuffer: how often a batch holds a win")
def binary_buffer(win_rate: Annotated[float, Range(0.001, 0.5)] = 0.02,
                  loss_rate: Annotated[float, Range(0.0, 0.5)] = 0.02,
                  stream_length: Annotated[int, Range(200, 20_000)] = 2000,
                  batch_size: Annotated[int, Range(2, 256)] = 32,
                  batches: Annotated[int, Range(1, 200)] = 50) -> list[Block]:
    """Store one Pong-like reward stream in both buffers and count wins in sampled batches."""
    with one_torch_thread():
        shares = rewarding_shares(stream_length, win_rate, loss_rate, batch_size, batches, seed=0)
    return [
        Text(f"A stream of {stream_length:,} transitions: **{shares['wins']:,} wins** (+1), "
             f"{shares['losses']:,} lost points (−1), the rest 0. Natural share of wins: "
             f"**{shares['natural']:.1%}**."),
        Table(["buffer", "wins per batch (mean)", "share"], [
            ["ReplayBuffer (uniform)", f"{shares['plain'] * batch_size:.2f}", f"{shares['plain']:.1%}"],
            ["BinaryReplayBuffer (50/50)", f"{shares['binary'] * batch_size:.2f}", f"{shares['binary']:.1%}"],
        ], title=f"{batches} batches of {batch_size}"),
        Series(list(range(1, batches + 1)),
               {"uniform": shares["plain_per_batch"], "binary": shares["binary_per_batch"]},
               title="Share of wins in each sampled batch", x_label="batch", y_label="share"),
        Text(f"The win side holds {shares['win_side']:,} transitions, the other side "
             f"{shares['other_side']:,} (losses and zeros together). The binary buffer always "
             "gives half a batch of wins, however rare they are; the uniform buffer mirrors "
             "the game. The article found the uniform one learned Pong anyway."),
    ]


@demo("One real experience (s, a, r, s′, done) from Pong")
def experience_tuple(action: Annotated[str, Choice(*MODEL_ACTION_CHOICES)] = "UP",
                     seed: Annotated[int, Range(0, 10_000)] = 0) -> list[Block]:
    """Play one real Pong step, store it in a ReplayBuffer and sample it back."""
    from dqn.actions import ENV_ACTION_NAMES, map_env2model
    from dqn.replay import ReplayBuffer

    model_action = MODEL_ACTION_CHOICES.index(action)
    with one_torch_thread():
        experience = real_transition(seed, model_action)
        buffer = ReplayBuffer(1, tuple(experience.state.shape), 1, map_env2model=map_env2model, seed=0)
        buffer.store(experience)
        states, actions, rewards, next_states, done = buffer.sample_batch()
    env_action = experience.action
    rows = [
        ["s (state)", f"{tuple(experience.state.shape)} {experience.state.dtype}",
         f"{tuple(states.shape)} {states.dtype}, in [{float(states.min()):g}, {float(states.max()):g}]"],
        ["a (action)", f"env {env_action} = {ENV_ACTION_NAMES[env_action]}",
         f"model index {int(actions[0])} ({actions.dtype}); map_env2model({env_action}) = {map_env2model(env_action)}"],
        ["r (reward)", f"{experience.reward:g}", f"{float(rewards[0]):g} ({rewards.dtype})"],
        ["s′ (next state)", f"{tuple(experience.next_state.shape)} {experience.next_state.dtype}",
         f"{tuple(next_states.shape)} {next_states.dtype}"],
        ["done", str(experience.done), f"{bool(done[0])} ({done.dtype})"],
    ]
    # Top row: the four frames of s; bottom row: the four frames of s′.
    rows_of_frames = [np.concatenate(list(stack.numpy()), axis=1)
                      for stack in (experience.state, experience.next_state)]
    picture = np.concatenate(rows_of_frames, axis=0).astype(np.uint8)
    return [
        Text(f"Model index {model_action} ({action}) → `map_model_action` → env action "
             f"**{env_action} ({ENV_ACTION_NAMES[env_action]})**, played for one agent step "
             "(4 blocks of 5 emulator frames)."),
        Table(["field", "as stored (Experience)", "as sampled (batch of 1)"], rows,
              title="The five things Kaa swallows"),
        Image(picture, title="s (top) and s′ (bottom), four frames each",
              caption="each frame 84×84, oldest on the left"),
    ]


@demo("Filling the buffer with random play")
def fill_buffer(percent: Annotated[float, Range(0.0, 100.0)] = 20.0,
                buffer_size: Annotated[int, Range(10, 500)] = 200) -> list[Block]:
    """Run the real AgentDQN.fill on Pong into a fresh ReplayBuffer and look at what it stored."""
    from dqn.actions import map_env2model
    from dqn.replay import ReplayBuffer

    agent = shared_agent()
    with one_torch_thread():
        env = seed_pong_env()
        buffer = ReplayBuffer(buffer_size, (4, 84, 84), 32, map_env2model=map_env2model, seed=0)
        enough_before = buffer.enough()
        started = time.perf_counter()
        stored = agent.fill(env, buffer, percent=percent)
        seconds = time.perf_counter() - started
        n = len(buffer)
        model_actions = [map_env2model(a) for a in buffer.actions[:n].tolist()]
        rewards = buffer.rewards[:n]
        episode_ends = int(buffer.done[:n].sum())
    per_action = [model_actions.count(i) for i in range(len(MODEL_ACTION_CHOICES))]
    rows = [[name, count, f"{count / n:.1%}" if n else "-"]
            for name, count in zip(MODEL_ACTION_CHOICES, per_action, strict=True)]
    return [
        Text(f"`fill(percent={percent:g})` on a {buffer_size:,}-slot buffer stored **{stored:,} "
             f"transitions** (int({buffer_size:,} × {percent:g} / 100)) in {seconds:.2f} s of real "
             f"Pong, {episode_ends} episode end(s) among them. `enough()` for a batch of 32: "
             f"{enough_before} before, **{buffer.enough()}** after."),
        Table(["model action", "stored", "share"], rows, title="Random actions in the buffer"),
        Text(f"Rewards in the pre-fill: **{int((rewards > 0).sum())}** points won (cnt_rewards = "
             f"{buffer.cnt_rewards}), {int((rewards < 0).sum())} points lost, the rest 0. Random "
             "play rarely scores, which is why the first batches are mostly zeros."),
    ]


STREAM_STEPS = 200  # random-play Pong transitions behind the correlation demo (built once)


@functools.cache
def _pong_stream() -> tuple[Any, list[float]]:
    """One stretch of random Pong play (built once): unit state rows and correlation by lag 1..30."""
    from dqn.actions import map_env2model
    from dqn.replay import ReplayBuffer

    agent = shared_agent()
    with one_torch_thread():
        buffer = ReplayBuffer(STREAM_STEPS, (4, 84, 84), 1, map_env2model=map_env2model, seed=0)
        agent.fill(seed_pong_env(), buffer, percent=100)
        rows = _unit_rows(buffer.states[: len(buffer)].reshape(len(buffer), -1).float())
        by_lag = [float((rows[:-lag] * rows[lag:]).sum(dim=1).mean()) for lag in range(1, 31)]
        return rows, by_lag


def _unit_rows(states: Any) -> Any:
    # Centre every pixel on its mean over the stream, then scale each state to length 1: the dot
    # product of two rows is then their correlation (1 = same picture, 0 = unrelated).
    centred = states - states.mean(dim=0)
    return centred / centred.norm(dim=1, keepdim=True).clamp_min(1e-6)


def _mean_pairwise(rows: Any) -> float:
    n = rows.shape[0]
    gram = rows @ rows.T
    return float((gram.sum() - gram.diagonal().sum()) / (n * (n - 1)))


@demo("Why Kaa samples at random: consecutive states are alike")
def correlation(batch_size: Annotated[int, Range(2, 64)] = 32,
                seed: Annotated[int, Range(0, 1000)] = 0) -> list[Block]:
    """Compare a batch of consecutive Pong states with a batch drawn at random, as the buffer does."""
    with one_torch_thread():
        rows, by_lag = _pong_stream()
        n = rows.shape[0]
        rng = np.random.default_rng(seed)
        start = int(rng.integers(0, n - batch_size + 1))
        consecutive = _mean_pairwise(rows[start:start + batch_size])
        picks = np.sort(rng.choice(n, size=batch_size, replace=False))
        random_batch = _mean_pairwise(rows[picks])
        lags = list(range(1, len(by_lag) + 1))
    return [
        Text(f"{n} transitions of real Pong, random play (the article's pipeline). Each state is "
             "compared with the others by correlation: 1 means the same picture, 0 unrelated."),
        Table(["batch of " + str(batch_size), "mean correlation between its states", "steps it spans"], [
            ["consecutive (learning in order)", f"{consecutive:+.3f}", f"{batch_size}"],
            ["random, no replacement (U(D))", f"{random_batch:+.3f}", f"{int(picks[-1] - picks[0]) + 1}"],
        ], title="Two batches from the same memory"),
        Series([float(lag) for lag in lags], {"s_t vs s_t+lag": by_lag, "random pair": [random_batch] * len(lags)},
               title="Correlation of a state with the one lag steps later", x_label="lag (agent steps)",
               y_label="correlation"),
        Text("Neighbouring states are alike and the likeness fades within a few dozen steps. A "
             "batch of consecutive transitions tells the network almost the same thing "
             f"{batch_size} times; a random batch from the buffer spreads over the whole memory."),
    ]


# ---------------------------------------------------------------- the frame-level buffer


@functools.cache
def _nature_stream(steps: int) -> list[Any]:
    """`steps` transitions of random play through the nature preset's pipeline (built once)."""
    from dqn.config import get_preset
    from dqn.envs import make_env
    from dqn.replay import Experience

    env = make_env(get_preset("nature").with_overrides({"device": "cpu"}))
    rng = np.random.default_rng(0)
    state, _ = env.reset(seed=0)
    stream = []
    for _ in range(steps):
        action = int(rng.integers(env.action_space.n))
        next_state, reward, terminated, truncated, _ = env.step(action)
        stream.append(Experience(state, action, float(reward), next_state, bool(terminated)))
        state = next_state if not (terminated or truncated) else env.reset()[0]
    env.close()
    return stream


@demo("The frame-level buffer: every frame stored once")
def frame_buffer(buffer_size: Annotated[int, Range(1_000, 10_000_000)] = 1_000_000,
                 steps: Annotated[int, Range(8, 120)] = 60) -> list[Block]:
    """Store real nature-pipeline Pong play in both buffers; compare bytes, rebuild one state."""
    import torch

    from dqn.replay import ReplayBuffer
    from dqn.replay_frames import FrameReplayBuffer

    with one_torch_thread():
        stream = _nature_stream(steps)
        frames = FrameReplayBuffer(steps + 8, (84, 84), 4, batch_size=1, seed=0)
        full = ReplayBuffer(steps, (4, 84, 84), 1, seed=0)
        for experience in stream:
            frames.store(experience)
            full.store(experience)
        slot = int(frames.valid.nonzero().max())  # the newest slot whose stacks can be rebuilt
        rebuilt = frames.transition(slot)
        same = torch.equal(rebuilt.state, torch.as_tensor(stream[-1].state)) and \
            torch.equal(rebuilt.next_state, torch.as_tensor(stream[-1].next_state))
    per_full = sum(t.nbytes for t in (full.states, full.actions, full.rewards,
                                      full.next_states, full.done)) / full.size
    per_frame = frames.bytes_per_transition
    picture = np.concatenate(list(rebuilt.state.numpy()), axis=1)
    return [
        Text(f"{steps} real transitions of Pong through the nature pipeline, stored twice. "
             f"The full-stack ReplayBuffer keeps state and next state: 2 × 4 frames. "
             f"The FrameReplayBuffer keeps the newest frame of each state and rebuilds the stacks "
             f"when it samples."),
        Table(["buffer", "bytes per transition", f"{buffer_size:,} transitions"], [
            ["ReplayBuffer (s and s′ as stacks)", f"{per_full:,.0f}", _size(per_full * buffer_size)],
            ["FrameReplayBuffer (one frame)", f"{per_frame:,.0f}", _size(per_frame * buffer_size)],
            ["saving", f"{per_full / per_frame:.1f}×", ""],
        ], title="Measured on the real tensors"),
        Image(picture, title="The last state, rebuilt from single frames (oldest → newest)",
              caption=f"identical to the state the env returned: {same}"),
    ]


@demo("Your own Pong games as experience")
def your_buffer(batch_size: Annotated[int, Range(1, 32)] = 8,
                seed: Annotated[int, Range(0, 10_000)] = 0) -> list[Block]:
    """The transitions of your games (palace play), stored in a ReplayBuffer: size, rewards, a batch."""
    from dqn.actions import MODEL_ACTION_NAMES, map_env2model
    from dqn.replay import ReplayBuffer, ReplayFileError
    from palace.paths import data_dir
    from palace.pong import BUFFER_FILE

    path = data_dir() / BUFFER_FILE
    if not path.exists():
        return [Text("You have not played yet: press **p** on the map (or run `palace play`), "
                     "play a rally with w/s, and leave with q. Your transitions land here.")]
    try:
        buffer = ReplayBuffer.from_file(path, map_env2model=map_env2model)
    except ReplayFileError as exc:
        raise DemoParamError(f"your buffer cannot be read: {exc}") from None
    if len(buffer) < batch_size:
        raise DemoParamError(f"batch_size = {batch_size}: your buffer holds only {len(buffer)} transitions")
    buffer.rng = np.random.default_rng(seed)
    with one_torch_thread():
        states, actions, rewards, _, done = buffer.sample_batch(batch_size)
    points = int((buffer.rewards[: len(buffer)] > 0).sum())
    lost = int((buffer.rewards[: len(buffer)] < 0).sum())
    rows = [[i, MODEL_ACTION_NAMES[int(a)], f"{float(r):+g}", bool(d)]
            for i, (a, r, d) in enumerate(zip(actions, rewards, done, strict=True))]
    newest = (states[0, -1] * 255).round().byte().numpy()
    return [
        Text(f"**{len(buffer):,}** of your transitions (capacity {buffer.size:,}): you scored "
             f"{points} points and lost {lost}. Each transition spans one kept frame of the "
             f"article's pipeline (5 emulator frames)."),
        Table(["#", "action (model)", "reward", "done"], rows, title=f"A sampled batch of {batch_size}"),
        Image(newest, title="The newest frame of the first sampled state"),
    ]
