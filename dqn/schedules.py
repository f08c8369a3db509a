"""Schedules: how ε (and, when asked, the learning rate) shrinks during training.

The article decays ε once per episode, exponentially; the Nature paper decays it linearly per
step (per frame, in fact) and then holds it at the floor.
"""

from __future__ import annotations

import math


def exponential_epsilon(epsilon: float, epsilon_min: float, epsilon_decay: float) -> float:
    """One episode's decay: ε ← max(ε_min, ε · decay)."""
    return max(epsilon_min, epsilon * epsilon_decay)


def linear_epsilon(step: int, start: float, end: float, duration: int) -> float:
    """ε after `step` steps of a straight line from `start` to `end` over `duration` steps."""
    if duration <= 0:
        return end
    fraction = min(max(step, 0) / duration, 1.0)
    return start + fraction * (end - start)


def linear_learning_rate(step: int, start: float, end: float, duration: int) -> float:
    """The learning rate after `step` steps of the same straight line, from `start` to `end`."""
    return linear_epsilon(step, start, end, duration)


def episodes_to_floor(epsilon0: float, epsilon_min: float, epsilon_decay: float) -> int:
    """Episodes of exponential decay before ε reaches its floor.

    Smallest n with ε0 · decayⁿ ≤ ε_min, i.e. n = ⌈ln(ε_min/ε0) / ln(decay)⌉.
    """
    if epsilon0 <= epsilon_min:
        return 0
    if not 0 < epsilon_decay < 1:
        raise ValueError(f"epsilon_decay must be in (0, 1) to reach the floor, got {epsilon_decay}")
    if epsilon_min <= 0:
        raise ValueError(f"epsilon_min must be > 0 for exponential decay, got {epsilon_min}")
    n = math.ceil(math.log(epsilon_min / epsilon0) / math.log(epsilon_decay))
    if n > 10_000_000:
        return n  # the closed form; too long to replay step by step
    # Replay the decay as training does it: repeated multiplication rounds differently from
    # decayⁿ, and the count must match the episode where training really hits the floor.
    epsilon, episodes = epsilon0, 0
    while epsilon > epsilon_min:
        epsilon = exponential_epsilon(epsilon, epsilon_min, epsilon_decay)
        episodes += 1
    return episodes
