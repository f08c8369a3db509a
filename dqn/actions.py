"""Pong's action space, reduced from 6 actions to the 3 that matter.

Pong's FIRE variants move the paddle just like their plain counterparts, so the model only has
to choose between NOOP, DOWN and UP. Three maps move between the two numberings:

- `map_env_action`: any of the 6 env actions -> one of the 3 env actions the model can pick;
- `map_model_action`: a model output index (0, 1, 2) -> the env action to play;
- `map_env2model`: one of the 3 reduced env actions -> its model index (for the replay buffer).
"""

from __future__ import annotations

# Names of Pong's 6 env actions, indexed by env action (ALE's minimal action set for Pong).
ENV_ACTION_NAMES: tuple[str, ...] = ("NOOP", "FIRE", "RIGHT", "LEFT", "RIGHTFIRE", "LEFTFIRE")

# Model index -> env action: 0 = NOOP, 1 = DOWN (env LEFT = 3), 2 = UP (env RIGHT = 2).
MODEL_ACTIONS: tuple[int, ...] = (0, 3, 2)
MODEL_ACTION_NAMES: tuple[str, ...] = ("NOOP", "DOWN", "UP")

_ENV_TO_REDUCED = {0: 0, 1: 0, 3: 3, 5: 3, 2: 2, 4: 2}
_REDUCED_TO_MODEL = {env_action: index for index, env_action in enumerate(MODEL_ACTIONS)}


def _as_int(action: object, what: str) -> int:
    # Accept numpy / torch integer scalars too, but never floats or bools in disguise.
    try:
        value = int(action)  # type: ignore[call-overload]
    except (TypeError, ValueError):
        raise ValueError(f"Invalid {what}: {action!r}") from None
    if value != action:
        raise ValueError(f"Invalid {what}: {action!r}")
    return value


def map_env_action(action: int) -> int:
    """Reduce one of Pong's 6 env actions to NOOP (0), DOWN (3) or UP (2)."""
    try:
        return _ENV_TO_REDUCED[_as_int(action, "action")]
    except KeyError:
        raise ValueError(f"Invalid action: {action!r} (Pong's env actions are 0..5)") from None


def map_model_action(model_action: int) -> int:
    """Turn a model output index (0 NOOP, 1 DOWN, 2 UP) into the env action to play."""
    index = _as_int(model_action, "model_action")
    if not 0 <= index < len(MODEL_ACTIONS):
        raise ValueError(f"Invalid model_action: {model_action!r} (model actions are 0, 1, 2)")
    return MODEL_ACTIONS[index]


def map_env2model(action: int) -> int:
    """Turn a reduced env action (0, 3 or 2) back into the model index (0, 1 or 2)."""
    try:
        return _REDUCED_TO_MODEL[_as_int(action, "action")]
    except KeyError:
        raise ValueError(
            f"Invalid action: {action!r} (reduced env actions are 0 NOOP, 3 DOWN, 2 UP)"
        ) from None


def env_action_count(reduce_actions: bool, model_actions: int) -> int:
    """How many env actions a random action is drawn from: Pong's 6 when they are reduced (the
    draw is then mapped with `map_env_action`), else one per model output."""
    return len(ENV_ACTION_NAMES) if reduce_actions else int(model_actions)


def identity_action(action: int) -> int:
    """The map used when no reduction applies (CartPole, the `nature` preset)."""
    return int(action)
