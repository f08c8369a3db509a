"""ReplayBuffer and BinaryReplayBuffer: circular storage, sampling, mapped actions, files."""

import pytest
import torch

from dqn.actions import map_env2model
from dqn.replay import (
    BinaryReplayBuffer,
    Experience,
    ReplayBuffer,
    ReplayFileError,
    build_replay_buffer,
)

SHAPE = (4, 84, 84)


def frame(value: int) -> torch.Tensor:
    return torch.full(SHAPE, value, dtype=torch.uint8)


def fill(buffer, n, start=0, reward=lambda i: 0.0):
    env_actions = (0, 3, 2)
    for i in range(start, start + n):
        buffer.store(Experience(frame(i % 256), env_actions[i % 3], reward(i), frame((i + 1) % 256), i % 7 == 0))


def test_storage_is_preallocated_uint8():
    buffer = ReplayBuffer(10, SHAPE, 4, map_env2model=map_env2model, seed=0)
    assert buffer.states.shape == (10, *SHAPE) and buffer.states.dtype == torch.uint8
    assert buffer.next_states.dtype == torch.uint8 and buffer.actions.dtype == torch.uint8
    assert len(buffer) == 0 and not buffer.enough()


def test_wrap_around_overwrites_the_oldest():
    buffer = ReplayBuffer(10, SHAPE, 4, map_env2model=map_env2model, seed=0)
    fill(buffer, 13)
    assert len(buffer) == 10 and buffer.pos == 3
    assert [int(buffer.states[i, 0, 0, 0]) for i in range(10)] == [10, 11, 12, 3, 4, 5, 6, 7, 8, 9]


def test_sampling_only_over_filled_slots_and_without_replacement():
    buffer = ReplayBuffer(100, SHAPE, 5, map_env2model=map_env2model, seed=0)
    fill(buffer, 5, start=1)  # values 1..5; empty slots hold 0
    for _ in range(20):
        states, *_ = buffer.sample_batch()
        values = sorted(int(v) for v in (states[:, 0, 0, 0] * 255).round())
        assert values == [1, 2, 3, 4, 5]  # all five, each once, never an empty slot


def test_sample_batch_types_ranges_and_mapped_actions():
    buffer = ReplayBuffer(50, SHAPE, 16, map_env2model=map_env2model, seed=1)
    fill(buffer, 50, reward=lambda i: float(i % 2))
    states, actions, rewards, next_states, done = buffer.sample_batch()
    assert states.shape == (16, *SHAPE) and states.dtype == torch.float32
    assert 0.0 <= float(states.min()) and float(next_states.max()) <= 1.0
    assert actions.dtype == torch.long and set(actions.tolist()) <= {0, 1, 2}
    # Each sampled transition's model action matches the env action stored with its state.
    values = (states[:, 0, 0, 0] * 255).round().long()
    assert torch.equal(actions, values % 3)  # env (0, 3, 2)[i % 3] → model i % 3
    assert rewards.dtype == torch.float32 and done.dtype == torch.bool
    assert torch.equal(done, values % 7 == 0)
    assert torch.equal((next_states[:, 0, 0, 0] * 255).round().long(), values + 1)


def test_vector_states_are_not_scaled():
    buffer = ReplayBuffer(8, (4,), 4, state_dtype=torch.float32, seed=0)
    for i in range(8):
        buffer.store(Experience(torch.full((4,), 100.0 + i), 1, 1.0, torch.full((4,), -3.0), False))
    states, actions, _, next_states, _ = buffer.sample_batch()
    assert float(states.min()) >= 100.0 and float(next_states.max()) == -3.0
    assert actions.tolist() == [1, 1, 1, 1]


def test_store_rejects_an_action_with_no_model_index():
    buffer = ReplayBuffer(4, SHAPE, 2, map_env2model=map_env2model, seed=0)
    with pytest.raises(ValueError, match="action 5"):
        buffer.store(Experience(frame(0), 5, 0.0, frame(0), False))
    assert len(buffer) == 0


def test_cnt_rewards_counts_positive_rewards():
    buffer = ReplayBuffer(20, SHAPE, 4, map_env2model=map_env2model, seed=0)
    fill(buffer, 9, reward=lambda i: (1.0, -1.0, 0.0)[i % 3])
    assert buffer.cnt_rewards == 3


def test_same_seed_same_samples():
    a = ReplayBuffer(30, SHAPE, 8, map_env2model=map_env2model, seed=7)
    b = ReplayBuffer(30, SHAPE, 8, map_env2model=map_env2model, seed=7)
    fill(a, 30)
    fill(b, 30)
    for _ in range(3):
        assert torch.equal(a.sample_batch()[0], b.sample_batch()[0])


def test_save_and_from_file_round_trip(tmp_path):
    buffer = ReplayBuffer(12, SHAPE, 4, map_env2model=map_env2model, seed=3)
    fill(buffer, 15, reward=lambda i: float(i))
    path = tmp_path / "buffer.pt"
    buffer.save(path)
    loaded = ReplayBuffer.from_file(path, map_env2model=map_env2model)
    assert (loaded.size, loaded.batch_size, loaded.pos, len(loaded)) == (12, 4, 3, 12)
    for name in ("states", "actions", "rewards", "next_states", "done"):
        assert torch.equal(getattr(loaded, name), getattr(buffer, name))
    # The sampler's state travels too: the next batches are the same.
    assert all(torch.equal(x, y) for x, y in zip(loaded.sample_batch(), buffer.sample_batch(), strict=True))


def test_partially_filled_buffer_round_trip(tmp_path):
    buffer = ReplayBuffer(1000, SHAPE, 2, map_env2model=map_env2model, seed=3)
    fill(buffer, 3)
    path = tmp_path / "small.pt"
    buffer.save(path)
    assert path.stat().st_size < 10 * 56_448 * 3  # empty slots are not written
    loaded = ReplayBuffer.from_file(path, map_env2model=map_env2model)
    assert len(loaded) == 3 and loaded.size == 1000 and torch.equal(loaded.states[:3], buffer.states[:3])


def test_corrupt_foreign_and_missing_files_raise_a_clear_error(tmp_path):
    corrupt = tmp_path / "corrupt.pt"
    corrupt.write_bytes(b"not a torch file at all")
    with pytest.raises(ReplayFileError, match="corrupt.pt"):
        ReplayBuffer.from_file(corrupt)
    foreign = tmp_path / "foreign.pt"
    torch.save({"weights": torch.zeros(3)}, foreign)
    with pytest.raises(ReplayFileError, match="not a DQN Palace replay buffer"):
        ReplayBuffer.from_file(foreign)
    truncated = tmp_path / "truncated.pt"
    buffer = ReplayBuffer(4, SHAPE, 2, seed=0)
    fill(buffer, 4)
    buffer.save(truncated)
    truncated.write_bytes(truncated.read_bytes()[:200])
    with pytest.raises(ReplayFileError, match="truncated.pt"):
        ReplayBuffer.from_file(truncated)
    with pytest.raises(ReplayFileError, match="no such"):
        ReplayBuffer.from_file(tmp_path / "missing.pt")


def test_binary_buffer_splits_wins_and_samples_half_from_each():
    buffer = BinaryReplayBuffer(40, SHAPE, 8, map_env2model=map_env2model, seed=0)
    fill(buffer, 10, reward=lambda i: 0.0)
    assert not buffer.enough()  # no wins yet
    fill(buffer, 3, start=100, reward=lambda i: 1.0)
    assert not buffer.enough()  # 3 wins < half batch of 4
    fill(buffer, 1, start=103, reward=lambda i: 1.0)
    assert buffer.enough() and len(buffer) == 14
    assert len(buffer.win_replay_buffer) == 4 and len(buffer.other_replay_buffer) == 10
    states, actions, rewards, next_states, done = buffer.sample_batch()
    assert states.shape == (8, *SHAPE)
    assert rewards[:4].tolist() == [1.0] * 4 and rewards[4:].tolist() == [0.0] * 4
    assert buffer.cnt_rewards == 4


def test_binary_buffer_round_trip_and_wrong_kind(tmp_path):
    buffer = BinaryReplayBuffer(20, SHAPE, 4, map_env2model=map_env2model, seed=0)
    fill(buffer, 12, reward=lambda i: float(i % 3 == 0))
    path = tmp_path / "binary.pt"
    buffer.save(path)
    loaded = BinaryReplayBuffer.from_file(path, map_env2model=map_env2model)
    assert len(loaded) == len(buffer) and loaded.batch_size == 4 and loaded.size == 20
    assert torch.equal(loaded.win_replay_buffer.states, buffer.win_replay_buffer.states)
    assert all(torch.equal(x, y) for x, y in zip(loaded.sample_batch(), buffer.sample_batch(), strict=True))
    with pytest.raises(ReplayFileError, match="binary"):
        ReplayBuffer.from_file(path)


def test_build_replay_buffer_follows_the_config():
    from dqn.config import get_preset

    seed = get_preset("seed")
    uniform = build_replay_buffer(seed.with_overrides({"buffer_size": "10"}), SHAPE)
    assert isinstance(uniform, ReplayBuffer) and uniform.states.dtype == torch.uint8
    binary = build_replay_buffer(seed.with_overrides({"buffer_size": "10", "replay": "binary"}), SHAPE)
    assert isinstance(binary, BinaryReplayBuffer) and binary.batch_size == 128
    vector = build_replay_buffer(get_preset("cartpole").with_overrides({"buffer_size": "500"}), (4,))
    assert vector.states.dtype == torch.float32 and vector.size == 500
    frames = build_replay_buffer(get_preset("nature").with_overrides({"buffer_size": "10", "replay": "frames"}), SHAPE)
    assert type(frames).__name__ == "FrameReplayBuffer" and frames.batch_size == 32
    with pytest.raises(ValueError, match="frames"):
        build_replay_buffer(get_preset("cartpole").with_overrides({"replay": "frames"}), (4,))
