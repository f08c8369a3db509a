"""Replay memory per transition, and sampling time per batch, for the three buffers.

    python bench/replay_memory.py [--size 20000] [--batch 32] [--repeats 300]

Prints one `N bytes/transition` line per buffer (tensor bytes divided by capacity), what a
1,000,000-transition buffer would take, and the median time to sample one batch from a full
buffer of Pong-shaped (4×84×84 uint8) states.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch

from dqn.actions import map_env2model
from dqn.replay import BinaryReplayBuffer, Experience, ReplayBuffer
from dqn.replay_frames import FrameReplayBuffer


def tensor_bytes(buffer: object) -> int:
    if isinstance(buffer, BinaryReplayBuffer):
        return tensor_bytes(buffer.win_replay_buffer) + tensor_bytes(buffer.other_replay_buffer)
    if isinstance(buffer, FrameReplayBuffer):
        return buffer.nbytes
    return sum(t.nbytes for t in (buffer.states, buffer.actions, buffer.rewards,
                                  buffer.next_states, buffer.done))


def fill(buffer: object, size: int, rng: np.random.Generator) -> None:
    # Frame-stacked play: each state shares three frames with the next one.
    frames = [torch.from_numpy(rng.integers(0, 256, (84, 84), dtype=np.uint8))] * 4
    for i in range(size + size // 10):
        state = torch.stack(frames)
        frames = frames[1:] + [torch.from_numpy(rng.integers(0, 256, (84, 84), dtype=np.uint8))]
        ends = i % 900 == 899
        buffer.store(Experience(state, int(rng.choice([0, 2, 3])), float(i % 50 == 0),
                                torch.stack(frames), ends))
        if ends:
            frames = [frames[-1]] * 4


def sample_ms(buffer: object, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        buffer.sample_batch()
        times.append(time.perf_counter() - start)
    return statistics.median(times) * 1000


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--size", type=int, default=20_000, help="capacity in transitions")
    parser.add_argument("--batch", type=int, default=32)
    parser.add_argument("--repeats", type=int, default=300)
    args = parser.parse_args()
    torch.set_num_threads(1)
    rng = np.random.default_rng(0)
    buffers = {
        "ReplayBuffer": ReplayBuffer(args.size, (4, 84, 84), args.batch, map_env2model=map_env2model, seed=0),
        "BinaryReplayBuffer": BinaryReplayBuffer(args.size, (4, 84, 84), args.batch,
                                                 map_env2model=map_env2model, seed=0),
        "FrameReplayBuffer": FrameReplayBuffer(args.size, (84, 84), 4, args.batch,
                                               map_env2model=map_env2model, seed=0),
    }
    print(f"capacity {args.size:,} transitions, batch {args.batch}, states 4×84×84 uint8")
    for name, buffer in buffers.items():
        per = tensor_bytes(buffer) / args.size
        fill(buffer, args.size, rng)
        ms = sample_ms(buffer, args.repeats) if buffer.enough() else float("nan")
        print(f"{name}: {per:,.0f} bytes/transition; 1,000,000 transitions = "
              f"{per * 1e6 / 2**30:.1f} GiB; sample batch of {args.batch}: {ms:.2f} ms (median)")


if __name__ == "__main__":
    main()
