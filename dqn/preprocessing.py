"""The article's preprocessing pipeline as a Gymnasium wrapper.

One agent step runs four blocks; each block repeats the action skip+1 times and keeps the last
frame, turns it gray, shrinks it to 84×84; the four kept frames are stacked into the state.
So one agent step spans (skip+1)·concatenate = 20 emulator frames, and consecutive states do
not overlap (the Nature paper's stacks overlap: each step adds one new frame of four).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import Tensor
from torch.nn import functional


class PreprocessingWrapper(gym.Wrapper):
    """Skip, grayscale, resize and stack Atari frames; states are uint8 tensors [4, 84, 84]."""

    def __init__(self, env: gym.Env, skip: int = 4, resize: int = 84, concatenate: int = 4,
                 interpolation_mode: str = "nearest") -> None:
        super().__init__(env)
        if skip < 0 or resize < 1 or concatenate < 1:
            raise ValueError(f"PreprocessingWrapper: need skip >= 0, resize >= 1, concatenate >= 1"
                             f" (got skip={skip}, resize={resize}, concatenate={concatenate})")
        self._skip = skip
        self._resize = resize
        self._concatenate = concatenate
        self._interpolation_mode = interpolation_mode
        self.observation_space = gym.spaces.Box(0, 255, (concatenate, resize, resize), np.uint8)

    def step(self, action: int) -> tuple[Tensor, float, bool, bool, dict[str, Any]]:
        """Play `action` for up to `concatenate` blocks; stop early at an episode end."""
        frames: list[Tensor] = []
        rewards: list[float] = []
        terminated = truncated = False
        info: dict[str, Any] = {}
        for _ in range(self._concatenate):
            frame, reward, terminated, truncated, info = self._skip_frames(action)
            frames.append(self._resize_frame(self._grayscale_frame(frame)))
            rewards.append(reward)
            if terminated or truncated:
                break
        state, total_reward = self._finish_concatenate_frames(frames, rewards)
        return state, total_reward, terminated, truncated, info

    def _skip_frames(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Repeat the action skip+1 times, sum the rewards, keep only the last frame."""
        total_reward = 0.0
        for _ in range(self._skip + 1):
            frame, reward, terminated, truncated, info = self.env.step(action)
            total_reward += float(reward)
            if terminated or truncated:
                break
        return frame, total_reward, terminated, truncated, info

    def _grayscale_frame(self, frame: np.ndarray) -> Tensor:
        """[H, W, 3] uint8 RGB → [1, H, W] uint8: the mean of the three colour channels."""
        rgb = torch.from_numpy(np.ascontiguousarray(frame))
        # The cast back to uint8 truncates the mean (e.g. 100.67 → 100), as in the article.
        return rgb.float().mean(dim=2).to(torch.uint8).unsqueeze(0)

    def _resize_frame(self, frame: Tensor) -> Tensor:
        """[1, H, W] → [1, resize, resize], same dtype (interpolate wants a batch axis)."""
        size = (self._resize, self._resize)
        if self._interpolation_mode in ("nearest", "nearest-exact"):
            # Nearest picks existing pixels, so it can stay in uint8.
            resized = functional.interpolate(frame.unsqueeze(0), size=size, mode=self._interpolation_mode)
        else:
            resized = functional.interpolate(frame.unsqueeze(0).float(), size=size,
                                             mode=self._interpolation_mode)
            resized = resized.round_().clamp_(0, 255).to(torch.uint8)
        return resized.squeeze(0)

    def _finish_concatenate_frames(self, frames: list[Tensor], rewards: list[float]) -> tuple[Tensor, float]:
        """Stack the kept frames into [concatenate, H, W], padding with copies of the last one.

        A short stack happens when the episode ended mid-step (or at reset). The padding
        copies only the picture: the padded frames were never played, so they add no reward
        (the article also repeated the last reward, counting a point up to four times).
        """
        total_reward = float(sum(rewards))
        frames = list(frames)
        while len(frames) < self._concatenate:
            frames.append(frames[-1].clone())
        return torch.cat(frames, dim=0), total_reward

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Tensor, dict[str, Any]]:
        """Start an episode; the first state is `concatenate` copies of the first frame."""
        frame, info = self.env.reset(seed=seed, options=options)
        first = self._resize_frame(self._grayscale_frame(frame))
        state, _ = self._finish_concatenate_frames([first], [0.0])
        return state, info
