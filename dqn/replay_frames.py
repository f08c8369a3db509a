"""A replay buffer that stores each 84×84 frame once and rebuilds the 4-frame stacks when sampling.

Consecutive states of a frame stack share three of their four frames, and a transition's next
state shares three with its state. Storing (state, next_state) as two full stacks, as
`ReplayBuffer` does, keeps every frame eight times. Here each slot of a circular buffer holds
one frame (the newest frame of a state) plus the action, reward and terminal flag of the
transition that starts from that state, so a transition costs about one frame: 7,056 bytes of
pixels and 8 of bookkeeping, instead of 56,448.

How stacks are rebuilt. Every slot records `seg_step`: how many frames of the same stretch of
play precede it, capped at `stack - 1`. A state is the frames of slots `i-3 .. i`, where a frame
older than the start of its stretch is replaced by the stretch's first frame: exactly the
padding that `FrameStackObservation` (and `PreprocessingWrapper`) use at reset. The next state is
the same construction at slot `i+1`.

Correct at the edges:
- An episode boundary never mixes frames: a new stretch starts whenever the stored state is not
  the previous transition's next state (a reset, or a new episode begun mid-stretch by `fill`).
- The write head never leaks into a sample: a slot becomes sampleable only once its next frame
  is written, and overwriting a slot invalidates every transition whose stacks reach it.
- `done` is stored as given: pass `terminated` (the agent does) and a time-limit truncation
  still bootstraps from its real final state, which is kept as the next frame.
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
    _action_table,
    _seed_from_global,
    check_claimed_size,
    load_file,
    save_file,
)

_FIELDS = ("frames", "actions", "rewards", "done", "seg_step", "valid")


class FrameReplayBuffer:
    """A circular buffer of `size` frames (≈ transitions) with ReplayBuffer's sampling interface."""

    def __init__(self, size: int, frame_shape: Sequence[int] = (84, 84), stack: int = 4,
                 batch_size: int = 32, device: torch.device | str = "cpu",
                 map_env2model: Callable[[int], int] = identity_action,
                 seed: int | None = None) -> None:
        if stack < 1:
            raise ValueError(f"FrameReplayBuffer: stack must be >= 1 (got {stack})")
        if size < stack + 2 or batch_size < 1:
            raise ValueError(f"FrameReplayBuffer: size must be >= stack + 2 and batch_size >= 1 "
                             f"(got size {size}, batch_size {batch_size})")
        self.size = int(size)
        self.stack = int(stack)
        self.frame_shape = tuple(int(d) for d in frame_shape)
        self.batch_size = int(batch_size)
        self.device = torch.device(device)
        self.map_env2model = map_env2model
        self._model_action = _action_table(map_env2model)
        self.frames = torch.zeros((self.size, *self.frame_shape), dtype=torch.uint8)
        self.actions = torch.zeros(self.size, dtype=torch.uint8)
        self.rewards = torch.zeros(self.size, dtype=torch.float32)
        self.done = torch.zeros(self.size, dtype=torch.bool)
        self.seg_step = torch.zeros(self.size, dtype=torch.uint8)
        self.valid = torch.zeros(self.size, dtype=torch.bool)
        self.pos = 0  # the next slot to write
        self.written = 0  # slots written in all (≥ size once the buffer has wrapped)
        self.count = 0  # sampleable transitions (slots with valid = True)
        self._last_next: Tensor | None = None  # the previous transition's next state
        # Oldest frame first: offsets back from the newest frame of a stack. The sampling
        # window adds offset -1, the next state's newest frame (one slot ahead).
        self._back = torch.arange(self.stack - 1, -1, -1, dtype=torch.long)
        self._window_back = torch.arange(self.stack - 1, -2, -1, dtype=torch.long)
        self.rng = np.random.default_rng(_seed_from_global() if seed is None else seed)
        self._bind_views()

    def _bind_views(self) -> None:
        # numpy views of the same memory: scalar reads and writes on the per-step path cost
        # ~0.1 µs in numpy against ~2 µs through torch's indexing.
        self._valid = self.valid.numpy()
        self._seg = self.seg_step.numpy()

    # ---- writing ----
    def _write_frame(self, frame: Tensor, seg_step: int) -> int:
        slot = self.pos
        valid, seg = self._valid, self._seg
        if valid[slot]:
            valid[slot] = False
            self.count -= 1
        # Older transitions whose stacks reach back into this slot lose a frame: retire them.
        for k in range(1, self.stack):
            later = (slot + k) % self.size
            if valid[later] and seg[later] >= k:
                valid[later] = False
                self.count -= 1
        self.frames[slot] = frame
        seg[slot] = min(seg_step, self.stack - 1)
        self.pos = (slot + 1) % self.size
        self.written += 1
        return slot

    def _start_stretch(self, state: Tensor) -> None:
        # Frames equal to the first one at the front of the stack are reset padding: the
        # rebuild recreates them from the stretch's first frame, so they are not stored.
        first_distinct = next((j for j in range(1, self.stack) if not torch.equal(state[j], state[0])),
                              self.stack)
        for step, j in enumerate(range(first_distinct - 1, self.stack)):
            self._write_frame(state[j], step)

    def store(self, experience: Experience) -> None:
        """Store one transition; consecutive transitions of a stretch of play share frames."""
        state, action, reward, next_state, done = experience
        action = int(action)
        if not 0 <= action < 256 or self._model_action[action] < 0:
            raise ValueError(f"FrameReplayBuffer.store: action {action} has no model index")
        state = torch.as_tensor(state)
        next_state = torch.as_tensor(next_state)
        expected = (self.stack, *self.frame_shape)
        if tuple(state.shape) != expected or tuple(next_state.shape) != expected:
            raise ValueError(f"FrameReplayBuffer.store: states must have shape {expected}, "
                             f"got {tuple(state.shape)} and {tuple(next_state.shape)}")
        if self._last_next is None or not torch.equal(state, self._last_next):
            self._start_stretch(state)
        current = (self.pos - 1) % self.size  # the slot holding the state's newest frame
        self._write_frame(next_state[-1], int(self._seg[current]) + 1)
        self.actions[current] = action
        self.rewards[current] = float(reward)
        self.done[current] = bool(done)
        self._valid[current] = True
        self.count += 1
        self._last_next = next_state.clone()

    # ---- reading ----
    def _stacks(self, slots: Tensor) -> Tensor:
        back = torch.minimum(self._back.unsqueeze(0), self.seg_step[slots].long().unsqueeze(1))
        return self.frames[(slots.unsqueeze(1) - back) % self.size]

    def _sample_positions(self, batch_size: int) -> Tensor:
        if batch_size > self.count:
            raise ValueError(f"cannot sample {batch_size} distinct transitions from {self.count}")
        filled = min(self.written, self.size)
        if self.count < filled // 2:  # mostly invalid slots (a tiny buffer): pick among valid ones
            candidates = torch.nonzero(self.valid).squeeze(1).numpy()
            return torch.from_numpy(self.rng.choice(candidates, size=batch_size, replace=False))
        # Nearly every slot is valid: draw a few extra distinct slots and keep the valid ones.
        draw = min(filled, batch_size + 8 + batch_size // 4)
        while True:
            picked = self.rng.choice(filled, size=draw, replace=False)
            keep = picked[self._valid[picked]]
            if len(keep) >= batch_size:
                return torch.from_numpy(keep[:batch_size])
            draw = min(filled, draw * 2)

    def _windows(self, slots: Tensor) -> Tensor:
        """uint8 [B, stack + 1, H, W]: each state's frames followed by its next state's newest.

        A state and its next state share `stack - 1` frames, so one window of `stack + 1`
        frames holds both: state = window[:, :-1], next state = window[:, 1:]. The padding
        agrees too: slot i+1 of a valid transition has seg_step = min(seg_step[i] + 1, stack - 1),
        so clamping the window at the stretch's first frame pads both stacks as `_stacks` does.
        """
        back = torch.minimum(self._window_back.unsqueeze(0), self.seg_step[slots].long().unsqueeze(1))
        rows = ((slots.unsqueeze(1) - back) % self.size).reshape(-1)
        # index_select of whole frames: ~10× faster than indexing `frames[rows_2d]` (measured).
        return self.frames.index_select(0, rows).view(len(slots), self.stack + 1, *self.frame_shape)

    def _gather(self, slots: Tensor) -> Batch:
        device = self.device
        # One gather of 5 frames a transition serves states and next states (8 otherwise).
        windows = self._windows(slots).to(device)
        if device.type == "cpu":
            # Straight to channels-last floats, the layout the CPU convolutions compute in:
            # otherwise each forward, and conv1's backward, converts its input first (three
            # 1 ms copies per update, measured), on the learner's critical path. One float
            # [B, H, W, 5] pass, then each stack copied out whole: 2.3 ms for a batch of 32
            # against 3.6 converting each stack's strided uint8 view (measured).
            pixels = windows.permute(0, 2, 3, 1).float().div_(255.0)
            states, next_states = (pixels[..., k:k + self.stack].contiguous().permute(0, 3, 1, 2)
                                   for k in (0, 1))
        else:
            pixels = windows.float().div_(255.0)  # overlapping views: read them, never write
            states, next_states = pixels[:, :-1], pixels[:, 1:]
        actions = self._model_action[self.actions[slots].long()].to(device)
        return Batch(states, actions, self.rewards[slots].to(device), next_states,
                     self.done[slots].to(device))

    def sample_batch(self, batch_size: int | None = None) -> Batch:
        """(states, actions, rewards, next_states, done), as ReplayBuffer.sample_batch."""
        return self._gather(self._sample_positions(batch_size or self.batch_size))

    def transition(self, slot: int) -> Experience:
        """The uint8 transition starting at `slot` (for tests and demos); it must be valid."""
        if not self._valid[slot]:
            raise IndexError(f"slot {slot} holds no complete transition")
        index = torch.tensor([slot])
        return Experience(self._stacks(index)[0], int(self.actions[slot]), float(self.rewards[slot]),
                          self._stacks((index + 1) % self.size)[0], bool(self.done[slot]))

    def enough(self) -> bool:
        return self.count >= self.batch_size

    @property
    def cnt_rewards(self) -> int:
        return int(torch.count_nonzero(self.valid & (self.rewards > 0)))

    def __len__(self) -> int:
        return self.count

    @property
    def nbytes(self) -> int:
        """Bytes held by the buffer's tensors."""
        return sum(getattr(self, name).nbytes for name in _FIELDS)

    @property
    def bytes_per_transition(self) -> float:
        return self.nbytes / self.size

    # ---- files ----
    def save(self, file_path: str | os.PathLike) -> None:
        """Write the buffer to one file, atomically (only the slots written so far)."""
        filled = min(self.written, self.size)
        payload: dict[str, Any] = {
            "format": FORMAT, "version": VERSION, "kind": "frames",
            "size": self.size, "stack": self.stack, "frame_shape": list(self.frame_shape),
            "batch_size": self.batch_size, "pos": self.pos, "written": self.written,
            "count": self.count, "rng_state": self.rng.bit_generator.state,
            "last_next": self._last_next,
            **{name: getattr(self, name)[:filled].clone() for name in _FIELDS},
        }
        save_file(payload, Path(file_path))

    @classmethod
    def from_file(cls, file_path: str | os.PathLike, device: torch.device | str = "cpu",
                  map_env2model: Callable[[int], int] = identity_action) -> FrameReplayBuffer:
        """Load a buffer written by `save`; anything else raises ReplayFileError."""
        data = load_file(Path(file_path), "frames")
        check_claimed_size(str(file_path), data, "frame_shape", "frames", copies=1)
        try:
            buffer = cls(int(data["size"]), data["frame_shape"], int(data["stack"]),
                         int(data["batch_size"]), device, map_env2model, seed=0)
            buffer.pos, buffer.written = int(data["pos"]), int(data["written"])
            if buffer.written < 0 or buffer.pos != buffer.written % buffer.size:
                raise ValueError("write position and count disagree")
            filled = min(buffer.written, buffer.size)
            for name in _FIELDS:
                stored, target = data[name], getattr(buffer, name)[:filled]
                if not isinstance(stored, Tensor) or stored.shape != target.shape \
                        or stored.dtype != target.dtype:
                    raise ValueError(f"field {name!r} has the wrong shape or dtype")
                target.copy_(stored)
            buffer.count = int(buffer.valid.sum())
            if buffer.count != int(data["count"]) or not 0 <= buffer.pos < buffer.size:
                raise ValueError("counters do not match the stored slots")
            last = data["last_next"]
            buffer._last_next = last if isinstance(last, Tensor) else None
            buffer.rng.bit_generator.state = data["rng_state"]
        except (KeyError, TypeError, ValueError) as error:
            raise ReplayFileError(f"{file_path}: not a valid frame replay buffer file ({error})") from None
        return buffer
