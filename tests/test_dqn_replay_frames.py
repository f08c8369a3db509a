"""The frame-level replay buffer against a naive one that stores every full stack.

A synthetic trajectory plays the part of a frame-stacking env: every frame is distinct (its
pixels encode a frame counter), episodes end by termination, by truncation, or are abandoned
mid-way (as when `fill` stops and `train` resets), and some episodes start from a stack that is
not reset padding. Each transition's reward encodes its global index, so any stored slot can be
checked against the naive record of the same transition.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch

from dqn.actions import map_env2model
from dqn.replay import Experience, ReplayBuffer, ReplayFileError
from dqn.replay_frames import FrameReplayBuffer

STACK = 4
SHAPE = (3, 5)


def make_frame(counter: int) -> torch.Tensor:
    rng = np.random.default_rng(counter)
    frame = rng.integers(0, 256, size=SHAPE, dtype=np.uint8)
    frame[0, 0], frame[0, 1] = counter % 256, (counter // 256) % 256  # distinct frames
    return torch.from_numpy(frame)


def trajectory(n_transitions: int, seed: int = 0):
    """Yield (Experience, terminated, truncated); reward = global transition index."""
    rng = np.random.default_rng(seed)
    counter = 0
    produced = 0
    while produced < n_transitions:
        counter += 1
        if rng.random() < 0.2:  # a stack that is not reset padding (e.g. a resumed stretch)
            frames = [make_frame(counter + 10_000_000 + j) for j in range(STACK)]
        else:
            frames = [make_frame(counter)] * STACK
        length = int(rng.integers(1, 25))
        ending = rng.choice(["terminated", "truncated", "abandoned"])
        for t in range(length):
            counter += 1
            state = torch.stack(frames)
            frames = frames[1:] + [make_frame(counter)]
            next_state = torch.stack(frames)
            last = t == length - 1
            terminated = bool(last and ending == "terminated")
            truncated = bool(last and ending == "truncated")
            action = int(rng.choice([0, 2, 3]))
            yield Experience(state, action, float(produced), next_state, terminated), terminated, truncated
            produced += 1
            if produced >= n_transitions:
                return


def fill_both(size: int, n: int, seed: int = 0):
    frames = FrameReplayBuffer(size, SHAPE, STACK, batch_size=16, map_env2model=map_env2model, seed=1)
    naive = []
    for experience, _, _ in trajectory(n, seed):
        frames.store(experience)
        naive.append(experience)
    return frames, naive


def assert_matches(buffer: FrameReplayBuffer, naive: list[Experience], slot: int) -> int:
    got = buffer.transition(slot)
    index = int(got.reward)
    want = naive[index]
    assert torch.equal(got.state, want.state), f"state of transition {index} differs"
    assert torch.equal(got.next_state, want.next_state), f"next state of transition {index} differs"
    assert got.action == want.action and got.done == want.done
    return index


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_every_stored_transition_equals_the_naive_one_after_several_wraps(seed):
    size = 97
    buffer, naive = fill_both(size, 700, seed)  # ~7 wrap-arounds, dozens of episode ends
    assert buffer.written > 5 * size
    seen = {assert_matches(buffer, naive, slot) for slot in range(size) if buffer.valid[slot]}
    assert len(seen) == len(buffer)
    # Nothing recent is lost: the newest transitions are all still there.
    assert set(range(len(naive) - 40, len(naive))) <= seen
    # Only episode starts cost extra slots, so most of the capacity holds transitions.
    assert len(buffer) >= size * 0.6


def test_sampled_batches_are_exact_distinct_and_scaled():
    buffer, naive = fill_both(61, 400)
    for _ in range(50):
        states, actions, rewards, next_states, done = buffer.sample_batch()
        indices = rewards.long().tolist()
        assert len(set(indices)) == len(indices) == 16  # without replacement
        for row, index in enumerate(indices):
            want = naive[index]
            assert torch.allclose(states[row], want.state.float() / 255)
            assert torch.allclose(next_states[row], want.next_state.float() / 255)
            assert int(actions[row]) == map_env2model(want.action)
            assert bool(done[row]) == want.done
        assert states.dtype == torch.float32 and actions.dtype == torch.long


def test_a_stack_never_mixes_two_episodes_and_reset_is_padded():
    buffer = FrameReplayBuffer(50, SHAPE, STACK, batch_size=1, seed=0)
    a, b = make_frame(1), make_frame(2)
    pad = torch.stack([a] * STACK)
    nxt = torch.stack([a, a, a, b])
    buffer.store(Experience(pad, 0, 1.0, nxt, True))
    c, d = make_frame(3), make_frame(4)  # new episode right after a terminal step
    buffer.store(Experience(torch.stack([c] * STACK), 2, 2.0, torch.stack([c, c, c, d]), False))
    first = buffer.transition(0)
    assert torch.equal(first.state, pad) and torch.equal(first.next_state, nxt)
    second = next(buffer.transition(s) for s in range(50) if buffer.valid[s] and s != 0)
    assert torch.equal(second.state, torch.stack([c] * STACK))
    assert torch.equal(second.next_state, torch.stack([c, c, c, d]))
    assert len(buffer) == 2 and buffer.written == 4  # one frame per transition + one per reset


def test_truncated_end_keeps_its_real_next_state_and_does_not_mark_done():
    buffer = FrameReplayBuffer(20, SHAPE, STACK, batch_size=1, seed=0)
    for experience, _terminated, truncated in trajectory(30, seed=5):
        buffer.store(experience)
        if truncated:
            slot = next(s for s in range(20) if buffer.valid[s]
                        and int(buffer.rewards[s]) == int(experience.reward))
            got = buffer.transition(slot)
            assert got.done is False
            assert torch.equal(got.next_state, experience.next_state)
            return
    pytest.fail("the trajectory had no truncation")


def test_no_sample_straddles_the_write_head_at_any_moment():
    buffer = FrameReplayBuffer(12, SHAPE, STACK, batch_size=4, seed=0)
    naive = []
    for experience, _, _ in trajectory(200, seed=3):
        buffer.store(experience)
        naive.append(experience)
        # The newest slot holds a next frame whose own next frame does not exist yet.
        assert not buffer.valid[(buffer.pos - 1) % 12]
        # After every single write, every sampleable slot is still an exact transition.
        for slot in range(12):
            if buffer.valid[slot]:
                assert_matches(buffer, naive, slot)


def test_one_transition_costs_about_one_frame():
    frames = FrameReplayBuffer(1000, (84, 84), 4, batch_size=32)
    naive = ReplayBuffer(1000, (4, 84, 84), 32)
    naive_bytes = sum(t.nbytes for t in (naive.states, naive.actions, naive.rewards,
                                         naive.next_states, naive.done)) / 1000
    assert 7056 <= frames.bytes_per_transition <= 7100
    assert naive_bytes >= 56_448
    assert naive_bytes / frames.bytes_per_transition > 7.9


def test_save_and_load_round_trip(tmp_path):
    buffer, _ = fill_both(53, 300)
    path = tmp_path / "frames.pth"
    buffer.save(path)
    loaded = FrameReplayBuffer.from_file(path, map_env2model=map_env2model)
    assert len(loaded) == len(buffer) and loaded.pos == buffer.pos
    for name in ("frames", "actions", "rewards", "done", "seg_step", "valid"):
        assert torch.equal(getattr(loaded, name), getattr(buffer, name))
    a = buffer.sample_batch()
    b = loaded.sample_batch()
    assert all(torch.equal(x, y) for x, y in zip(a, b, strict=True))  # same RNG state too


def test_a_foreign_or_corrupt_file_is_refused(tmp_path):
    junk = tmp_path / "junk.pth"
    junk.write_bytes(b"not a buffer at all")
    with pytest.raises(ReplayFileError, match="junk.pth"):
        FrameReplayBuffer.from_file(junk)
    uniform = ReplayBuffer(10, (4, 3, 5), 2)
    uniform.save(tmp_path / "uniform.pth")
    with pytest.raises(ReplayFileError, match="expected 'frames'"):
        FrameReplayBuffer.from_file(tmp_path / "uniform.pth")


def test_bad_input_is_refused_with_a_message():
    buffer = FrameReplayBuffer(20, SHAPE, STACK, batch_size=2, map_env2model=map_env2model)
    state = torch.zeros((STACK, *SHAPE), dtype=torch.uint8)
    with pytest.raises(ValueError, match="action 1 has no model index"):
        buffer.store(Experience(state, 1, 0.0, state, False))
    with pytest.raises(ValueError, match="shape"):
        buffer.store(Experience(torch.zeros((2, 3, 5), dtype=torch.uint8), 0, 0.0, state, False))
    with pytest.raises(ValueError, match="cannot sample"):
        buffer.sample_batch()
