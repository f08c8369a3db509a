"""Pong's 6 → 3 action reduction and its three maps."""

import numpy as np
import pytest

from dqn.actions import (
    ENV_ACTION_NAMES,
    MODEL_ACTION_NAMES,
    MODEL_ACTIONS,
    map_env2model,
    map_env_action,
    map_model_action,
)


def test_constants_describe_pong():
    assert len(ENV_ACTION_NAMES) == 6
    assert MODEL_ACTIONS == (0, 3, 2)
    assert MODEL_ACTION_NAMES == ("NOOP", "DOWN", "UP")


@pytest.mark.parametrize("env_action, reduced", [(0, 0), (1, 0), (3, 3), (5, 3), (2, 2), (4, 2)])
def test_map_env_action_reduces_fire_variants(env_action, reduced):
    assert map_env_action(env_action) == reduced


def test_model_and_env2model_are_inverse():
    for index in range(3):
        assert map_env2model(map_model_action(index)) == index
    assert [map_model_action(i) for i in range(3)] == [0, 3, 2]
    assert [map_env2model(a) for a in (0, 3, 2)] == [0, 1, 2]


def test_numpy_integers_are_accepted():
    assert map_env_action(np.int64(5)) == 3
    assert map_model_action(np.int64(1)) == 3


@pytest.mark.parametrize("func, bad", [
    (map_env_action, 6), (map_env_action, -1), (map_env_action, 2.5), (map_env_action, "up"),
    (map_model_action, 3), (map_model_action, -1), (map_model_action, None),
    (map_env2model, 1), (map_env2model, 4), (map_env2model, 5), (map_env2model, 7),
])
def test_unknown_actions_raise_value_error(func, bad):
    with pytest.raises(ValueError, match="Invalid"):
        func(bad)
