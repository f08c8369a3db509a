"""What an agent sees of a live Pong game, built frame by frame as its training pipeline built it.

The Pong screen emulates every frame (it draws them all), while an agent was trained on a
pipeline that kept only some of them. Each view here is fed the game one emulator frame at a
time and hands out a new 4-frame state exactly when that pipeline would have made one:

- `ArticleView`: the article's `PreprocessingWrapper` (every (skip+1)-th frame, gray, 84×84,
  stack of 4, reset padding). One agent decision spans (skip+1) × 4 frames.
- `AtariView`: Gymnasium's `AtariPreprocessing` + `FrameStackObservation` (the Nature pipeline):
  ALE's own grayscale of the last two frames of each 4-frame skip, their pixel-wise max, an area
  resize to 84×84, a stack of 4. One decision per skip (4 frames). A test checks it against the
  wrappers themselves, state by state.
"""

from __future__ import annotations

from typing import Any

import numpy as np


class ArticleView:
    """The article's preprocessing on live frames: every (skip+1)-th frame, gray, 84×84, stack 4."""

    def __init__(self, wrapper: Any) -> None:
        self._wrapper = wrapper  # a PreprocessingWrapper: its own methods do the work
        self.period = wrapper._skip + 1
        self.depth = wrapper._concatenate
        self.decision_period = self.period * self.depth
        self.frames: list[Any] = []

    def reset(self, frame: np.ndarray) -> np.ndarray:
        first = self._kept(frame)
        self.frames = [first] * self.depth  # reset padding, as PreprocessingWrapper.reset does
        return self.state()

    def after_frame(self, frame: np.ndarray, frame_number: int, ended: bool) -> np.ndarray | None:
        """The new state when this frame is one the wrapper keeps (or the episode's last)."""
        if frame_number % self.period == 0 or ended:
            self.frames = self.frames[1:] + [self._kept(frame)]
            return self.state()
        return None

    def state(self) -> np.ndarray:
        import torch

        return torch.cat(self.frames, dim=0).numpy()

    def _kept(self, frame: np.ndarray) -> Any:
        return self._wrapper._resize_frame(self._wrapper._grayscale_frame(frame))


class AtariView:
    """Gymnasium's Atari preprocessing on live frames, read from the emulator as it does.

    `AtariPreprocessing` plays each action for `frame_skip` frames, grabs ALE's grayscale
    screen after the last two of them, and keeps their max (Atari sprites flicker: a ball drawn
    on odd frames only would vanish from a single frame). The max is area-resized to 84×84;
    `FrameStackObservation` stacks the last 4, padding a new game with copies of its first.
    """

    def __init__(self, ale: Any, frame_skip: int = 4, size: int = 84, depth: int = 4) -> None:
        if frame_skip < 1 or depth < 1 or size < 1:
            raise ValueError("frame_skip, size and depth must be positive")
        self._ale = ale
        self.period = frame_skip
        self.decision_period = frame_skip
        self.depth = depth
        self._size = size
        height, width = ale.getScreenDims()
        self._screens = np.zeros((2, height, width), dtype=np.uint8)
        self._in_skip = 0  # emulator frames played of the current skip
        self.frames: list[np.ndarray] = []

    def reset(self, frame: np.ndarray | None = None) -> np.ndarray:
        """The first state of a game (after any no-op start): its screen, stacked `depth` times."""
        self._ale.getScreenGrayscale(self._screens[0])
        self._screens[1].fill(0)
        first = self._pooled()
        self.frames = [first] * self.depth
        self._in_skip = 0
        return self.state()

    def after_frame(self, frame: np.ndarray | None, frame_number: int,
                    ended: bool) -> np.ndarray | None:
        """Call after every emulator frame; the new state when a skip is complete."""
        if ended:
            # AtariPreprocessing stops the skip at the end and returns the state it has.
            self._in_skip = 0
            return None
        self._in_skip += 1
        if self._in_skip == self.period - 1:
            self._ale.getScreenGrayscale(self._screens[1])
        if self._in_skip < self.period:
            return None
        self._ale.getScreenGrayscale(self._screens[0])
        self._in_skip = 0
        self.frames = self.frames[1:] + [self._pooled()]
        return self.state()

    def state(self) -> np.ndarray:
        return np.stack(self.frames)

    def _pooled(self) -> np.ndarray:
        import cv2

        if self.period > 1:
            np.maximum(self._screens[0], self._screens[1], out=self._screens[0])
        return np.asarray(cv2.resize(self._screens[0], (self._size, self._size),
                                     interpolation=cv2.INTER_AREA), dtype=np.uint8)


def view_for(env: Any, config: Any | None) -> ArticleView | AtariView:
    """The view of the pipeline an agent was trained on (the article's when there is no agent)."""
    from dqn.preprocessing import PreprocessingWrapper

    if config is not None and config.pipeline == "atari":
        return AtariView(env.unwrapped.ale, frame_skip=config.frame_skip, size=config.resize,
                         depth=config.concatenate)
    if config is None:
        return ArticleView(PreprocessingWrapper(env))
    return ArticleView(PreprocessingWrapper(env, skip=config.skip, resize=config.resize,
                                            concatenate=config.concatenate,
                                            interpolation_mode=config.interpolation_mode))
