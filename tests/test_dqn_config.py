"""Config presets, overrides from text, round trips; ε schedules; seeding."""

import dataclasses
import json
import random

import numpy as np
import pytest
import torch

from dqn.config import PRESETS, Config, ConfigError, get_preset
from dqn.schedules import episodes_to_floor, exponential_epsilon, linear_epsilon
from dqn.seeding import set_config_seed


def test_seed_preset_has_the_articles_numbers():
    c = get_preset("seed")
    assert (c.buffer_size, c.episodes, c.epsilon_start, c.epsilon_min, c.epsilon_decay) == (50_000, 5_000, 0.995, 0.1, 0.9995)
    assert (c.gamma, c.learning_rate, c.optimizer, c.loss) == (0.99, 0.00025, "rmsprop", "mse")
    assert (c.target_update_interval, c.target_update_unit, c.batch_size) == (65, "episodes", 128)
    assert (c.fill_percent, c.joined_done, c.skip, c.resize, c.concatenate) == (20, True, 4, 84, 4)
    assert (c.interpolation_mode, c.checkpoint_min_episodes, c.log_interval) == ("nearest", 500, 500)
    assert c.reduce_actions and c.pipeline == "article" and c.epsilon_schedule == "exponential"


def test_nature_preset_follows_the_paper_pipeline():
    c = get_preset("nature")
    assert c.pipeline == "atari" and c.loss == "huber" and c.epsilon_schedule == "linear"
    assert (c.train_frequency, c.target_update_interval, c.target_update_unit) == (4, 1_000, "steps")
    assert (c.batch_size, c.learning_starts, c.buffer_size, c.optimizer) == (32, 2_000, 100_000, "adam")
    assert (c.epsilon_start, c.epsilon_min, c.epsilon_decay_steps) == (1.0, 0.01, 100_000)
    assert not c.joined_done and c.replay in ("uniform", "binary", "frames")


def test_cartpole_preset_uses_an_mlp_within_100k_steps():
    c = get_preset("cartpole")
    assert c.network == "mlp" and c.env_id == "CartPole-v1" and not c.joined_done
    assert 0 < c.total_steps <= 100_000


def test_unknown_preset_lists_the_presets():
    with pytest.raises(ConfigError, match="seed, nature, pong, cartpole"):
        get_preset("atari")


def test_config_is_frozen_and_every_field_has_help():
    with pytest.raises(dataclasses.FrozenInstanceError):
        get_preset("seed").gamma = 0.5  # type: ignore[misc]
    assert all(help_text for _, help_text in Config.help_lines())


def test_overrides_parse_text_to_the_field_type():
    c = get_preset("seed").with_overrides({
        "gamma": "0.95", "buffer_size": "10_000", "batch_size": "64", "joined_done": "false",
        "mlp_hidden": "64,32", "loss": "huber", "total_steps": "1e5"})
    assert (c.gamma, c.buffer_size, c.batch_size, c.joined_done) == (0.95, 10_000, 64, False)
    assert (c.mlp_hidden, c.loss, c.total_steps) == ((64, 32), "huber", 100_000)
    assert get_preset("seed").gamma == 0.99  # the preset itself is untouched


@pytest.mark.parametrize("key, value", [
    ("gamma", "1.5"), ("gamma", "-0.1"), ("buffer_size", "-3"), ("batch_size", "0"),
    ("batch_size", "2.5"), ("learning_rate", "0"), ("loss", "l1"), ("joined_done", "maybe"),
    ("epsilon_min", "2"), ("gamma", "nan"), ("mlp_hidden", "0,3"), ("device", "tpu"),
])
def test_absurd_values_are_refused_naming_the_key(key, value):
    with pytest.raises(ConfigError, match=key):
        get_preset("seed").with_overrides({key: value})


def test_unknown_key_is_refused():
    with pytest.raises(ConfigError, match="unknown config key 'gama'"):
        get_preset("seed").with_overrides({"gama": "0.9"})


def test_to_dict_from_dict_round_trip_through_json():
    for config in PRESETS.values():
        assert Config.from_dict(json.loads(json.dumps(config.to_dict()))) == config
    with pytest.raises(ConfigError, match="unknown config key"):
        Config.from_dict({"nonsense": 1})


def test_exponential_epsilon_decays_to_the_floor():
    eps, seen = 0.995, []
    for _ in range(5_000):
        seen.append(eps)
        eps = exponential_epsilon(eps, 0.1, 0.9995)
    assert seen[1] == pytest.approx(0.995 * 0.9995)
    assert min(seen) == 0.1
    first_floor = seen.index(0.1)
    assert first_floor == episodes_to_floor(0.995, 0.1, 0.9995) == 4_594


def test_linear_epsilon_is_a_line_then_flat():
    assert linear_epsilon(0, 1.0, 0.01, 100) == 1.0
    assert linear_epsilon(50, 1.0, 0.01, 100) == pytest.approx(0.505)
    assert linear_epsilon(100, 1.0, 0.01, 100) == pytest.approx(0.01)
    assert linear_epsilon(10_000, 1.0, 0.01, 100) == pytest.approx(0.01)


def test_set_config_seed_repeats_every_generator():
    def draw():
        return random.random(), float(np.random.rand()), float(torch.rand(1))

    set_config_seed(5)
    first = draw()
    set_config_seed(5)
    assert draw() == first
    assert torch.backends.cudnn.deterministic and not torch.backends.cudnn.benchmark
