"""Level-1 cases for the article's PreprocessingWrapper (room 1, the Drawing Table)."""

from __future__ import annotations

import torch

from dqn.preprocessing import PreprocessingWrapper
from palace.workshop.families import Case, family


def wrapper(resize: int = 84, concatenate: int = 4, mode: str = "nearest") -> PreprocessingWrapper:
    """A wrapper with the settings the methods read, over no env (the methods do not touch it)."""
    w = PreprocessingWrapper.__new__(PreprocessingWrapper)
    vars(w).update(_resize=resize, _concatenate=concatenate, _interpolation_mode=mode, _skip=4)
    return w


def _frame(seed: int, h: int = 210, w: int = 160, low: int = 0, high: int = 256):
    g = torch.Generator().manual_seed(seed)
    return torch.randint(low, high, (h, w, 3), generator=g, dtype=torch.uint8).numpy()


@family("dqn.preprocessing:PreprocessingWrapper._grayscale_frame")
def grayscale_cases() -> list[Case]:
    def on(frame):
        return lambda fn: fn(wrapper(), frame)

    bright = _frame(0, low=200)
    uneven = torch.tensor([[[100, 100, 102], [0, 0, 2], [255, 255, 254]]], dtype=torch.uint8).numpy()
    return [
        Case("a random 210x160 Pong-sized frame", on(_frame(1))),
        Case("a bright frame (channels sum past 255)", on(bright)),
        Case("a white frame (255, 255, 255)", on(_frame(2, low=255))),
        Case("means that are not whole (100.67 truncates to 100)", on(uneven)),
        Case("a small 5x3 frame", on(_frame(3, 5, 3))),
    ]


@family("dqn.preprocessing:PreprocessingWrapper._resize_frame")
def resize_cases() -> list[Case]:
    def on(frame, **settings):
        return lambda fn: fn(wrapper(**settings), frame)

    def gray(seed: int, h: int = 210, w: int = 160):
        g = torch.Generator().manual_seed(seed)
        return torch.randint(0, 256, (1, h, w), generator=g, dtype=torch.uint8)

    return [
        Case("210x160 to 84x84, nearest", on(gray(0))),
        Case("210x160 to 42x42, nearest", on(gray(1), resize=42)),
        Case("an 84x84 frame stays as it is", on(gray(2, 84, 84))),
        Case("bilinear interpolation gives uint8 too", on(gray(3), mode="bilinear")),
        Case("area interpolation", on(gray(4), mode="area")),
    ]


@family("dqn.preprocessing:PreprocessingWrapper._finish_concatenate_frames")
def stack_cases() -> list[Case]:
    def frames(n: int, seed: int = 0, size: int = 84):
        g = torch.Generator().manual_seed(seed)
        return [torch.randint(0, 256, (1, size, size), generator=g, dtype=torch.uint8) for _ in range(n)]

    def on(frame_list, rewards, **settings):
        return lambda fn: fn(wrapper(**settings), list(frame_list), list(rewards))

    return [
        Case("four played frames, no reward", on(frames(4), [0.0] * 4)),
        Case("four frames, a point in the third", on(frames(4, 1), [0.0, 0.0, 1.0, 0.0])),
        Case("the episode ended after one frame that scored (+1, padded with 3 copies)",
             on(frames(1, 2), [1.0])),
        Case("ended after two frames, the last lost a point (-1)", on(frames(2, 3), [0.0, -1.0])),
        Case("the reset state: one frame, reward 0", on(frames(1, 4), [0.0])),
        Case("a stack of 2 from one frame", on(frames(1, 5, 10), [1.0], concatenate=2)),
    ]
