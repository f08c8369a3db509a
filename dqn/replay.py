"""Experience replay: preallocated circular buffers of transitions, sampled uniformly.

States are stored as uint8 (one byte per pixel) and turned into float32 in [0, 1] once per
sampled batch, on the training device. Sampling draws distinct slots (no replacement) and only
among the slots written so far. Actions are stored as env actions and mapped back to model
indices (0..n-1) when sampled, through a lookup table (one tensor index, no Python loop).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import Tensor

from dqn.actions import identity_action
from dqn.replay_base import (
    FORMAT,
    VERSION,
    Batch,
    Experience,
    ReplayFileError,
    ReplayMemory,
    _action_table,
    _seed_from_global,
    check_claimed_size,
    load_file,
    save_file,
)
from dqn.replay_frames import FrameReplayBuffer

__all__ = ["Batch", "BinaryReplayBuffer", "Experience", "ReplayBuffer", "ReplayFileError",
           "ReplayMemory", "build_replay_buffer"]

_FIELDS = ("states", "actions", "rewards", "next_states", "done")


class ReplayBuffer:
    """A circular buffer of `size` transitions; `sample_batch` gives `batch_size` of them."""

    def __init__(self, size: int, state_shape: Sequence[int], batch_size: int,
                 device: torch.device | str = "cpu",
                 map_env2model: Callable[[int], int] = identity_action,
                 state_dtype: torch.dtype = torch.uint8, seed: int | None = None) -> None:
        if size < 1 or batch_size < 1:
            raise ValueError(f"ReplayBuffer: size and batch_size must be >= 1 (got {size}, {batch_size})")
        self.size = int(size)
        self.batch_size = int(batch_size)
        self.state_shape = tuple(int(d) for d in state_shape)
        self.state_dtype = state_dtype
        self.device = torch.device(device)
        self.map_env2model = map_env2model
        self._model_action = _action_table(map_env2model)
        self.pos = 0
        self.count = 0
        self.states = torch.zeros((self.size, *self.state_shape), dtype=state_dtype)
        self.actions = torch.zeros(self.size, dtype=torch.uint8)
        self.rewards = torch.zeros(self.size, dtype=torch.float32)
        self.next_states = torch.zeros((self.size, *self.state_shape), dtype=state_dtype)
        self.done = torch.zeros(self.size, dtype=torch.bool)
        self.rng = np.random.default_rng(_seed_from_global() if seed is None else seed)

    def store(self, experience: Experience) -> None:
        """Write one transition at `pos`, overwriting the oldest once the buffer is full."""
        state, action, reward, next_state, done = experience
        action = int(action)
        if not 0 <= action < 256 or self._model_action[action] < 0:
            raise ValueError(f"ReplayBuffer.store: action {action} has no model index")
        pos = self.pos
        self.states[pos] = torch.as_tensor(state)
        self.actions[pos] = action
        self.rewards[pos] = float(reward)
        self.next_states[pos] = torch.as_tensor(next_state)
        self.done[pos] = bool(done)
        self.pos = (pos + 1) % self.size
        if self.count < self.size:
            self.count += 1

    def _sample_positions(self, batch_size: int) -> Tensor:
        if batch_size > self.count:
            raise ValueError(f"cannot sample {batch_size} distinct transitions from {self.count}")
        positions = self.rng.choice(self.count, size=batch_size, replace=False)
        return torch.from_numpy(positions)

    def _gather(self, positions: Tensor) -> Batch:
        device = self.device
        # index_select copies whole rows in one pass: ~13× faster than `states[positions]`
        # for 128 Pong states (0.8 vs 10.5 ms, measured), the same rows.
        states = self.states.index_select(0, positions).to(device, non_blocking=True)
        next_states = self.next_states.index_select(0, positions).to(device, non_blocking=True)
        if self.state_dtype == torch.uint8:
            # The one uint8 → float conversion per batch: pixels 0..255 become 0..1.
            states = states.float().div_(255.0)
            next_states = next_states.float().div_(255.0)
        else:
            states = states.float()
            next_states = next_states.float()
        actions = self._model_action[self.actions[positions].long()].to(device)
        rewards = self.rewards[positions].to(device)
        done = self.done[positions].to(device)
        return Batch(states, actions, rewards, next_states, done)

    def sample_batch(self, batch_size: int | None = None) -> Batch:
        """(states, actions, rewards, next_states, done), float states in [0, 1], long actions."""
        return self._gather(self._sample_positions(batch_size or self.batch_size))

    def enough(self) -> bool:
        """Whether a full batch of distinct transitions can be drawn."""
        return self.count >= self.batch_size

    @property
    def cnt_rewards(self) -> int:
        """How many stored transitions earned a positive reward (a point scored, in Pong)."""
        return int(torch.count_nonzero(self.rewards[: self.count] > 0))

    def __len__(self) -> int:
        return self.count

    @property
    def nbytes(self) -> int:
        """Bytes held by the buffer's tensors (preallocated: the same when empty)."""
        return sum(getattr(self, name).nbytes for name in _FIELDS)

    # ---- files ----
    def _payload(self) -> dict[str, Any]:
        n = self.count  # slots past `count` were never written: leave them out of the file
        return {
            "format": FORMAT, "version": VERSION, "kind": "uniform",
            "size": self.size, "batch_size": self.batch_size, "pos": self.pos, "count": n,
            "state_shape": list(self.state_shape), "state_dtype": str(self.state_dtype),
            "rng_state": self.rng.bit_generator.state,
            **{name: getattr(self, name)[:n].clone() for name in _FIELDS},
        }

    def save(self, file_path: str | os.PathLike) -> None:
        """Write the buffer to one file (atomically: a crash never leaves half a file)."""
        save_file(self._payload(), Path(file_path))

    @classmethod
    def _from_payload(cls, data: dict[str, Any], where: str, device: torch.device | str,
                      map_env2model: Callable[[int], int]) -> ReplayBuffer:
        if not isinstance(data, dict):
            raise ReplayFileError(f"{where}: not a valid replay buffer file (no buffer table)")
        check_claimed_size(where, data, "state_shape", "states", copies=2)
        try:
            dtype = {"torch.uint8": torch.uint8, "torch.float32": torch.float32}[data["state_dtype"]]
            size, count, pos = int(data["size"]), int(data["count"]), int(data["pos"])
            buffer = cls(size, data["state_shape"], int(data["batch_size"]), device,
                         map_env2model, state_dtype=dtype, seed=0)
            if not 0 <= count <= size or not 0 <= pos < size:
                raise ValueError(f"count {count} / pos {pos} do not fit size {size}")
            for name in _FIELDS:
                stored = data[name]
                target = getattr(buffer, name)
                if not isinstance(stored, Tensor) or stored.shape != (count, *target.shape[1:]) \
                        or stored.dtype != target.dtype:
                    raise ValueError(f"field {name!r} has the wrong shape or dtype")
                target[:count] = stored
            buffer.count, buffer.pos = count, pos
            buffer.rng.bit_generator.state = data["rng_state"]
        except (KeyError, TypeError, ValueError) as error:
            raise ReplayFileError(f"{where}: not a valid replay buffer file ({error})") from None
        return buffer

    @classmethod
    def from_file(cls, file_path: str | os.PathLike, device: torch.device | str = "cpu",
                  map_env2model: Callable[[int], int] = identity_action) -> ReplayBuffer:
        """Load a buffer written by `save`; a missing, corrupt or foreign file raises ReplayFileError."""
        data = load_file(Path(file_path), "uniform")
        return cls._from_payload(data, str(file_path), device, map_env2model)


class BinaryReplayBuffer:
    """Two buffers, one for winning transitions (reward > 0) and one for the rest.

    Each batch takes half its transitions from each side, so rare scoring moments are not
    drowned by the many reward-0 frames (the article's 50/50 split).
    """

    def __init__(self, size: int, state_shape: Sequence[int], batch_size: int,
                 device: torch.device | str = "cpu",
                 map_env2model: Callable[[int], int] = identity_action,
                 state_dtype: torch.dtype = torch.uint8, seed: int | None = None,
                 delta: float = 0.0001) -> None:
        if size < 2 or batch_size < 2:
            raise ValueError(f"BinaryReplayBuffer: size and batch_size must be >= 2 (got {size}, {batch_size})")
        seed = _seed_from_global() if seed is None else seed
        self.size = int(size)
        self.batch_size = int(batch_size)
        self.delta = delta
        self.device = torch.device(device)
        # An odd batch gives the extra transition to the "other" side, so a batch is always full.
        self.win_batch_size = self.batch_size // 2
        self.other_batch_size = self.batch_size - self.win_batch_size
        self.win_replay_buffer = ReplayBuffer(size // 2, state_shape, self.win_batch_size, device,
                                              map_env2model, state_dtype, seed=seed)
        self.other_replay_buffer = ReplayBuffer(size - size // 2, state_shape, self.other_batch_size,
                                                device, map_env2model, state_dtype, seed=seed + 1)

    @property
    def state_shape(self) -> tuple[int, ...]:
        return self.win_replay_buffer.state_shape

    def store(self, experience: Experience) -> None:
        """A reward above `delta` (floats: not exactly 0) goes to the win side."""
        if float(experience.reward) > self.delta:
            self.win_replay_buffer.store(experience)
        else:
            self.other_replay_buffer.store(experience)

    def sample_batch(self, batch_size: int | None = None) -> Batch:
        """Half a batch from each side, wins first."""
        if batch_size is None:
            win_n, other_n = self.win_batch_size, self.other_batch_size
        else:
            win_n = batch_size // 2
            other_n = batch_size - win_n
        win = self.win_replay_buffer.sample_batch(win_n)
        other = self.other_replay_buffer.sample_batch(other_n)
        return Batch(*(torch.cat([w, o]) for w, o in zip(win, other, strict=True)))

    def enough(self) -> bool:
        """True only when both sides can give their half of a batch."""
        return self.win_replay_buffer.enough() and self.other_replay_buffer.enough()

    @property
    def cnt_rewards(self) -> int:
        return self.win_replay_buffer.cnt_rewards + self.other_replay_buffer.cnt_rewards

    def __len__(self) -> int:
        return len(self.win_replay_buffer) + len(self.other_replay_buffer)

    @property
    def nbytes(self) -> int:
        return self.win_replay_buffer.nbytes + self.other_replay_buffer.nbytes

    def save(self, file_path: str | os.PathLike) -> None:
        """Both sides in one file (atomically)."""
        payload = {"format": FORMAT, "version": VERSION, "kind": "binary", "delta": self.delta,
                   "win": self.win_replay_buffer._payload(),
                   "other": self.other_replay_buffer._payload()}
        save_file(payload, Path(file_path))

    @classmethod
    def from_file(cls, file_path: str | os.PathLike, device: torch.device | str = "cpu",
                  map_env2model: Callable[[int], int] = identity_action) -> BinaryReplayBuffer:
        data = load_file(Path(file_path), "binary")
        where = str(file_path)
        win = ReplayBuffer._from_payload(data.get("win"), where, device, map_env2model)
        other = ReplayBuffer._from_payload(data.get("other"), where, device, map_env2model)
        buffer = cls.__new__(cls)
        buffer.win_replay_buffer, buffer.other_replay_buffer = win, other
        buffer.size = win.size + other.size
        buffer.win_batch_size, buffer.other_batch_size = win.batch_size, other.batch_size
        buffer.batch_size = win.batch_size + other.batch_size
        buffer.delta = float(data.get("delta", 0.0001))
        buffer.device = torch.device(device)
        return buffer


def build_replay_buffer(config: Any, state_shape: Sequence[int], device: torch.device | str = "cpu",
                        map_env2model: Callable[[int], int] = identity_action) -> Any:
    """The buffer a Config asks for: `replay` = uniform | binary | frames.

    Image states are stored as uint8, vector states (CartPole) as float32. `frames` (one stored
    frame per transition, dqn.replay_frames) needs stacked image states [stack, H, W].
    """
    state_dtype = torch.uint8 if len(tuple(state_shape)) == 3 else torch.float32
    if config.replay == "uniform":
        return ReplayBuffer(config.buffer_size, state_shape, config.batch_size, device,
                            map_env2model, state_dtype, seed=config.seed)
    if config.replay == "binary":
        return BinaryReplayBuffer(config.buffer_size, state_shape, config.batch_size, device,
                                  map_env2model, state_dtype, seed=config.seed)
    if config.replay == "frames":
        if len(tuple(state_shape)) != 3:
            raise ValueError(f"replay 'frames' needs stacked image states, got shape {tuple(state_shape)}")
        stack, *frame_shape = (int(d) for d in state_shape)
        return FrameReplayBuffer(config.buffer_size, frame_shape, stack, config.batch_size,
                                 device, map_env2model, seed=config.seed)
    raise ValueError(f"unknown replay {config.replay!r}")
