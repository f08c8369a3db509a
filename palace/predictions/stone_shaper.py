"""The values behind the Stone Shaper's `predict` prompts, computed by running the real code.

Each function takes no argument, runs `dqn` code on small sizes and returns what the learner
must predict. torch is imported inside the functions: importing this module stays cheap.
"""

from __future__ import annotations


def epsilon_after_1000() -> float:
    """ε of the seed preset after 1,000 episodes of exponential_epsilon, to 3 decimals."""
    from dqn.config import get_preset
    from dqn.schedules import exponential_epsilon

    c = get_preset("seed")
    epsilon = c.epsilon_start
    for _ in range(1000):
        epsilon = exponential_epsilon(epsilon, c.epsilon_min, c.epsilon_decay)
    return round(epsilon, 3)


def episodes_to_floor_seed() -> int:
    """Episodes until the seed preset's ε reaches ε_min (4,594)."""
    from dqn.config import get_preset
    from dqn.schedules import episodes_to_floor

    c = get_preset("seed")
    return episodes_to_floor(c.epsilon_start, c.epsilon_min, c.epsilon_decay)


def episodes_to_floor_099() -> int:
    """The same with the decay of the article's formula card, 0.99 (229)."""
    from dqn.config import get_preset
    from dqn.schedules import episodes_to_floor

    c = get_preset("seed")
    return episodes_to_floor(c.epsilon_start, c.epsilon_min, 0.99)


def actions_differing_same_seed() -> int:
    """Actions that differ between two runs started with set_config_seed(7): 0."""
    from palace.demos.lab import seeded_runs

    first, again, _ = seeded_runs(7, 8, 20, 0.5)
    return sum(a != b for a, b in zip(first["actions"], again["actions"], strict=True))


def discount_after_50() -> float:
    """γ⁵⁰ for the seed preset's γ, to 3 decimals."""
    from dqn.config import get_preset

    return round(get_preset("seed").gamma ** 50, 3)


def fill_transitions_seed() -> int:
    """Transitions the seed preset's fill stores before training: fill_percent of buffer_size."""
    from dqn.config import get_preset

    c = get_preset("seed")
    return int(c.buffer_size * c.fill_percent / 100)


def network_output_shape() -> tuple[int, ...]:
    """Output shape of the Nature CNN on a batch of 2 preprocessed Pong states."""
    import torch

    from palace.predictions.stone import _network

    with torch.no_grad():
        return tuple(_network()(torch.zeros(2, 4, 84, 84)).shape)
