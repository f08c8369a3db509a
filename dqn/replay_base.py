"""What every replay buffer shares: the transition, the sampled batch, the contract, the files.

`ReplayMemory` is the contract between a buffer and the learner (as SB3's `BaseBuffer` with its
named `ReplayBufferSamples`): the agent stores `Experience`s and samples `Batch`es, the trainer
asks `nbytes` before saving and `save`/`from_file` to keep a buffer across a stop. The three
buffers (`dqn.replay.ReplayBuffer`, `BinaryReplayBuffer`, `dqn.replay_frames.FrameReplayBuffer`)
follow it; a new buffer is one class that does too.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np
import torch
from torch import Tensor

FORMAT = "dqn-palace/replay-buffer"
VERSION = 1


class ReplayFileError(ValueError):
    """A replay buffer file that is missing, corrupt or not a replay buffer."""


class Experience(NamedTuple):
    """One transition: s, a, r, s′ and whether s′ ended the episode (for the Bellman mask)."""

    state: Any  # uint8 [4, 84, 84] (torch or numpy), or float32 [obs] for vector envs
    action: int  # the env action that was played
    reward: float
    next_state: Any
    done: bool


class Batch(NamedTuple):
    """A sampled mini-batch, on the training device: float states in [0, 1], model actions."""

    states: Tensor  # float32 [B, *state_shape]
    actions: Tensor  # long [B], model indices 0..n-1
    rewards: Tensor  # float32 [B]
    next_states: Tensor  # float32 [B, *state_shape]
    done: Tensor  # bool [B]: s′ was terminal (no bootstrapping from it)


@runtime_checkable
class ReplayMemory(Protocol):
    """The contract of a replay buffer, as the agent and the trainer use it."""

    size: int  # capacity, in transitions
    batch_size: int  # transitions per `sample_batch()`

    def store(self, experience: Experience) -> None: ...
    def sample_batch(self, batch_size: int | None = None) -> Batch: ...
    def enough(self) -> bool: ...  # can a full batch of distinct transitions be drawn?
    def __len__(self) -> int: ...  # transitions that can be sampled now
    @property
    def nbytes(self) -> int: ...  # bytes its tensors hold (what a save writes, at most)
    @property
    def cnt_rewards(self) -> int: ...  # stored transitions with a positive reward
    def save(self, file_path: str | os.PathLike) -> None: ...


def _action_table(map_env2model: Callable[[int], int]) -> Tensor:
    # Actions are stored as uint8, so 256 entries cover every storable action; -1 = invalid.
    table = torch.full((256,), -1, dtype=torch.long)
    for env_action in range(256):
        try:
            table[env_action] = int(map_env2model(env_action))
        except (ValueError, KeyError, IndexError):
            pass
    return table


def _seed_from_global() -> int:
    # Drawn from numpy's global RNG, so set_config_seed(seed) fixes the buffer's sampling too.
    return int(np.random.randint(0, 2**31 - 1))


def save_file(payload: dict[str, Any], path: Path) -> None:
    # The checkpoint's writer: an unpredictable temp name in the same folder, fsync, rename.
    from dqn.checkpoint import write_atomic

    write_atomic(path, payload)


def check_claimed_size(where: str, data: dict[str, Any], shape_key: str, tensor_key: str,
                       copies: int) -> None:
    """Refuse a file whose `size` and shape would allocate more than the machine's memory, or
    whose shape is not that of the tensors it holds, before a buffer is built (a crafted file
    claiming 1e10 entries is a ReplayFileError, not an allocation failure)."""
    try:
        size = int(data["size"])
        shape = tuple(int(d) for d in data[shape_key])
        stored = data[tensor_key]
    except (KeyError, TypeError, ValueError, OverflowError) as error:
        raise ReplayFileError(f"{where}: not a valid replay buffer file ({error})") from None
    if not isinstance(stored, Tensor) or tuple(stored.shape[1:]) != shape \
            or not 1 <= len(shape) <= 3 or not all(1 <= d <= 4096 for d in shape):
        raise ReplayFileError(f"{where}: not a valid replay buffer file (its shape {shape} is not "
                              "that of the tensors it holds)")
    per_item = copies * max(1, stored.element_size()) * int(np.prod(shape)) + 8
    need = size * per_item
    try:
        memory = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        memory = 2**40
    if not 1 <= size or need > memory or stored.shape[0] > size:
        raise ReplayFileError(f"{where}: claims {size:,} entries ({need / 2**30:,.1f} GiB, "
                              f"{stored.shape[0]:,} stored), more than this machine's "
                              f"{memory / 2**30:,.1f} GiB of memory or its own contents")


def load_file(path: Path, kind: str) -> dict[str, Any]:
    if not path.is_file():
        raise ReplayFileError(f"{path}: no such replay buffer file")
    try:
        # weights_only: a buffer file can hold tensors and plain values, never code.
        data = torch.load(path, map_location="cpu", weights_only=True)
    except Exception:  # torch raises many types for a corrupt, truncated or foreign file
        raise ReplayFileError(f"{path}: not a readable replay buffer file "
                              "(corrupt, truncated, or not written by ReplayBuffer.save)") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ReplayFileError(f"{path}: not a DQN Palace replay buffer file")
    if data.get("version") != VERSION:
        raise ReplayFileError(f"{path}: replay buffer format version {data.get('version')!r}, "
                              f"this code reads version {VERSION}")
    if data.get("kind") != kind:
        raise ReplayFileError(f"{path}: holds a {data.get('kind')!r} buffer, expected {kind!r}")
    return data
