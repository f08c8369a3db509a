"""The speed paths change how the work is laid out, never what is learned.

- channels-last networks on the CPU: the same Bellman updates as the plain [B, C, H, W] layout;
- the frame buffer's one-window sampling: the same states and next states as two stacks.
"""

from __future__ import annotations

import numpy as np
import torch

from dqn.agent import AgentDQN
from dqn.config import get_preset
from dqn.replay import Experience, ReplayBuffer
from dqn.replay_frames import FrameReplayBuffer

SHAPE = (4, 84, 84)


def _config():
    return get_preset("nature").with_overrides({"device": "cpu", "buffer_size": 200,
                                                "batch_size": 8})


def _agent(seed: int = 3) -> AgentDQN:
    torch.manual_seed(seed)
    return AgentDQN(_config(), SHAPE, 6, "cpu")


def _filled_buffer(seed: int = 0) -> ReplayBuffer:
    rng = np.random.default_rng(seed)
    buffer = ReplayBuffer(64, SHAPE, 8, seed=seed)
    for i in range(64):
        state = rng.integers(0, 256, SHAPE, dtype=np.uint8)
        next_state = rng.integers(0, 256, SHAPE, dtype=np.uint8)
        buffer.store(Experience(state, int(rng.integers(6)), float(i % 7 == 0), next_state, i % 13 == 0))
    return buffer


def test_cpu_agent_uses_channels_last_convolutions():
    agent = _agent()
    for net in (agent.q_online, agent.q_target):
        assert net.conv1.weight.is_contiguous(memory_format=torch.channels_last)
        assert not net.conv1.weight.is_contiguous()  # really NHWC, not a 1×1 corner case
    # The state_dict still loads into a plain-layout network and gives the same Q-values.
    plain = _agent()
    plain.q_online.to(memory_format=torch.contiguous_format)
    plain.q_online.load_state_dict(agent.q_online.state_dict())
    state = torch.randint(0, 256, SHAPE, dtype=torch.uint8)
    assert torch.allclose(plain.q_values(state), agent.q_values(state), atol=1e-6)


def test_channels_last_updates_match_the_plain_layout():
    fast, plain = _agent(), _agent()
    for net in (plain.q_online, plain.q_target):
        net.to(memory_format=torch.contiguous_format)
    assert all(torch.equal(a, b) for a, b in zip(fast.q_online.parameters(), plain.q_online.parameters(),
                                                 strict=True))
    fast_buffer, plain_buffer = _filled_buffer(), _filled_buffer()
    for _ in range(4):
        fast_loss = fast._train_q_online(fast_buffer)
        plain_loss = plain._train_q_online(plain_buffer)
        assert fast_loss is not None and abs(fast_loss - plain_loss) <= 1e-5 * max(1.0, abs(plain_loss))
    for a, b in zip(fast.q_online.parameters(), plain.q_online.parameters(), strict=True):
        assert torch.allclose(a, b, atol=1e-6, rtol=1e-4)
    # The updates really moved the weights (the comparison is not between two idle nets).
    assert not torch.equal(fast.q_online.linear2.weight, fast.q_target.linear2.weight)


def test_frame_buffer_window_gives_state_and_next_state_of_every_slot():
    rng = np.random.default_rng(1)
    buffer = FrameReplayBuffer(40, (84, 84), 4, batch_size=8, seed=0)
    frames = [torch.from_numpy(rng.integers(0, 256, (84, 84), dtype=np.uint8))] * 4
    for i in range(90):  # wraps twice, with episode starts (padded stacks) along the way
        state = torch.stack(frames)
        frames = frames[1:] + [torch.from_numpy(rng.integers(0, 256, (84, 84), dtype=np.uint8))]
        buffer.store(Experience(state, 2, 0.0, torch.stack(frames), i % 11 == 10))
        if i % 11 == 10:
            frames = [frames[-1]] * 4
    slots = torch.nonzero(buffer.valid).squeeze(1)
    states, _, _, next_states, _ = buffer._gather(slots)
    for row, slot in enumerate(slots.tolist()):
        want = buffer.transition(slot)
        assert torch.equal(states[row], want.state.float() / 255)
        assert torch.equal(next_states[row], want.next_state.float() / 255)
