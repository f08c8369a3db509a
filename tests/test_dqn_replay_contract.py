"""The replay contract: every buffer is a ReplayMemory, samples a named Batch, counts its bytes."""

from __future__ import annotations

import pytest
import torch

from dqn.replay import BinaryReplayBuffer, Experience, ReplayBuffer, ReplayMemory
from dqn.replay_base import Batch
from dqn.replay_frames import FrameReplayBuffer

SHAPE = (4, 8, 8)


def _buffers():
    return [ReplayBuffer(40, SHAPE, 4, seed=1), BinaryReplayBuffer(40, SHAPE, 4, seed=1),
            FrameReplayBuffer(40, SHAPE[1:], SHAPE[0], 4, seed=1)]


def _fill(buffer, n=30):
    frames = torch.randint(0, 256, (n + 4, *SHAPE[1:]), dtype=torch.uint8)
    for t in range(n):  # one stretch of play: each state shares three frames with the next
        state, next_state = frames[t:t + 4], frames[t + 1:t + 5]
        buffer.store(Experience(state, t % 3, float(t % 2), next_state, t == n - 1))


@pytest.mark.parametrize("buffer", _buffers(), ids=lambda b: type(b).__name__)
def test_each_buffer_keeps_the_contract(buffer):
    assert isinstance(buffer, ReplayMemory)
    _fill(buffer)
    assert buffer.enough() and len(buffer) > 0
    batch = buffer.sample_batch()
    assert isinstance(batch, Batch) and batch._fields == (
        "states", "actions", "rewards", "next_states", "done")
    assert batch.states.shape == (4, *SHAPE) and batch.states.dtype == torch.float32
    assert batch.actions.dtype == torch.long and batch.done.dtype == torch.bool
    assert 0.0 <= float(batch.states.min()) and float(batch.states.max()) <= 1.0


def test_nbytes_counts_every_tensor():
    plain, binary, frames = _buffers()
    per_slot = 2 * 4 * 8 * 8 + 1 + 4 + 1  # two uint8 stacks, action, reward, done
    assert plain.nbytes == 40 * per_slot
    assert binary.nbytes == 40 * per_slot  # the two halves together
    assert frames.nbytes == 40 * (8 * 8 + 1 + 4 + 1 + 1 + 1)  # frame, action, reward, done, seg, valid


def test_the_modules_import_one_way_only():
    import ast
    from pathlib import Path

    import dqn.replay_frames as frames_module

    tree = ast.parse(Path(frames_module.__file__).read_text(encoding="utf-8"))
    imported = {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)}
    assert "dqn.replay" not in imported  # the frame buffer needs only the shared base
