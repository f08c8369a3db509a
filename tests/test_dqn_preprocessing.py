"""The article's preprocessing on the real ALE Pong: shapes, dtypes, frames per step, padding."""

import gymnasium as gym
import numpy as np
import pytest
import torch

from dqn.preprocessing import PreprocessingWrapper


class RawRewards(gym.Wrapper):
    """Records every raw frame reward below the preprocessing wrapper."""

    def __init__(self, env):
        super().__init__(env)
        self.rewards = []

    def step(self, action):
        result = self.env.step(action)
        self.rewards.append(float(result[1]))
        return result


def make_pong(**kwargs):
    import ale_py

    gym.register_envs(ale_py)
    return gym.make("PongNoFrameskip-v4", **kwargs)


@pytest.fixture(scope="module")
def wrapped():
    env = PreprocessingWrapper(make_pong())
    yield env
    env.close()


def test_reset_state_is_four_copies_of_one_frame(wrapped):
    state, info = wrapped.reset(seed=0)
    assert state.shape == (4, 84, 84) and state.dtype == torch.uint8
    for i in range(1, 4):
        assert torch.equal(state[i], state[0])
    assert info["episode_frame_number"] == 0


def test_step_returns_uint8_state_and_spans_20_frames(wrapped):
    wrapped.reset(seed=1)
    frames_before = 0
    for _ in range(5):
        state, reward, terminated, truncated, info = wrapped.step(2)
        assert isinstance(state, torch.Tensor)
        assert state.shape == (4, 84, 84) and state.dtype == torch.uint8
        assert isinstance(reward, float) and not terminated and not truncated
        # 4 blocks × (4 skipped + 1 kept) frames per agent step.
        assert info["episode_frame_number"] - frames_before == 20
        frames_before = info["episode_frame_number"]
    assert int(state.max()) <= 255 and int(state.max()) > int(state.min())


def test_skip_frames_plays_skip_plus_one_frames(wrapped):
    wrapped.reset(seed=2)
    frame, reward, terminated, truncated, info = wrapped._skip_frames(0)
    assert frame.shape == (210, 160, 3) and frame.dtype == np.uint8
    assert info["episode_frame_number"] == 5


def test_grayscale_is_truncated_channel_mean(wrapped):
    frame = np.zeros((210, 160, 3), dtype=np.uint8)
    frame[0, 0] = (30, 60, 91)  # mean 60.33 → 60
    frame[1, 1] = (255, 255, 255)
    gray = wrapped._grayscale_frame(frame)
    assert gray.shape == (1, 210, 160) and gray.dtype == torch.uint8
    assert int(gray[0, 0, 0]) == 60 and int(gray[0, 1, 1]) == 255 and int(gray[0, 2, 2]) == 0


def test_resize_is_nearest_to_84(wrapped):
    gray = torch.arange(210 * 160, dtype=torch.int64).remainder(251).to(torch.uint8).reshape(1, 210, 160)
    resized = wrapped._resize_frame(gray)
    assert resized.shape == (1, 84, 84) and resized.dtype == torch.uint8
    rows = (torch.arange(84) * 210 / 84).floor().long()
    cols = (torch.arange(84) * 160 / 84).floor().long()
    assert torch.equal(resized[0], gray[0][rows][:, cols])  # nearest picks existing pixels


def test_padding_copies_frames_but_adds_no_reward(wrapped):
    a = torch.full((1, 84, 84), 7, dtype=torch.uint8)
    b = torch.full((1, 84, 84), 9, dtype=torch.uint8)
    state, total = wrapped._finish_concatenate_frames([a, b], [0.0, -1.0])
    assert state.shape == (4, 84, 84)
    assert [int(state[i, 0, 0]) for i in range(4)] == [7, 9, 9, 9]
    assert total == -1.0  # the article's code gave -3.0 here
    state[3, 0, 0] = 0
    assert int(b[0, 0, 0]) == 9  # padding is a copy, not a view of the last frame


def test_episode_end_mid_step_pads_the_stack():
    # A time limit of 7 frames ends the step in its second block (frames 1-5, then 6-7).
    env = PreprocessingWrapper(make_pong(max_episode_steps=7))
    env.reset(seed=0)
    state, reward, terminated, truncated, info = env.step(0)
    assert truncated and not terminated
    assert info["episode_frame_number"] == 7
    assert torch.equal(state[2], state[1]) and torch.equal(state[3], state[1])
    env.close()


@pytest.mark.slow  # 1,203 frames of Pong, ~1 CPU-s (the padding tests stay fast)
def test_step_rewards_sum_to_raw_rewards_up_to_an_episode_end():
    # 1,203 frames: a few points are played, and the last step stops after 3 frames (padded).
    raw = RawRewards(make_pong(max_episode_steps=1203))
    env = PreprocessingWrapper(raw)
    env.reset(seed=3)
    total, steps = 0.0, 0
    rng = np.random.default_rng(0)
    while True:
        _, reward, terminated, truncated, _ = env.step(int(rng.integers(6)))
        total += reward
        steps += 1
        if terminated or truncated:
            break
    assert truncated and steps == 61 and len(raw.rewards) == 1203
    assert any(r != 0 for r in raw.rewards)
    assert total == sum(raw.rewards)  # every point counted once, padding or not
    env.close()


@pytest.mark.slow  # Pong to its first point, ~1 CPU-s (the padding tests stay fast)
def test_point_scored_in_a_padded_step_counts_once():
    # Find the emulator frame where the first point is scored when nobody moves (ALE Pong is
    # deterministic for a given seed), then end the episode on exactly that frame, arranged so
    # that it is the first frame of a step: the step then holds 1 real block and 3 padded ones.
    probe = make_pong()
    probe.reset(seed=0)
    point_frame, point = 0, 0.0
    while point == 0.0:
        _, point, *_ = probe.step(0)
        point_frame += 1
    probe.close()
    env = PreprocessingWrapper(make_pong(max_episode_steps=point_frame))
    env.reset(seed=0)
    for _ in range((point_frame - 1) % 20):  # shift the step grid by raw frames
        env.env.step(0)
    rewards = []
    while True:
        state, reward, terminated, truncated, info = env.step(0)
        rewards.append(reward)
        if terminated or truncated:
            break
    assert info["episode_frame_number"] == point_frame
    assert rewards[-1] == point and sum(rewards) == point  # the article's code gave 4 × point
    assert all(torch.equal(state[i], state[0]) for i in (1, 2, 3))
    env.close()
