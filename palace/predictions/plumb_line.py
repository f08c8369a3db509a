"""The values behind the Plumb Line's `predict` prompts, computed by running the real code.

Each function takes no argument, runs `dqn` code on small sizes and returns what the learner
must predict. torch and gymnasium are imported inside the functions: importing this module
must stay cheap.
"""

from __future__ import annotations

from typing import Any

POSITIVE_EVERY = 50  # the binary-buffer prompt's stream: one rewarding transition in 50


def _pong_state_buffer(size: int, batch_size: int) -> Any:
    from dqn.actions import map_env2model
    from dqn.replay import ReplayBuffer

    return ReplayBuffer(size, (4, 84, 84), batch_size, map_env2model=map_env2model, seed=0)


def _experience(state: Any, action: int = 0, reward: float = 0.0, done: bool = False) -> Any:
    from dqn.replay import Experience

    return Experience(state, action, reward, state, done)


def env_actions_reduced_to_noop() -> int:
    """How many of Pong's 6 env actions map_env_action turns into NOOP (NOOP and FIRE: 2)."""
    from dqn.actions import ENV_ACTION_NAMES, map_env_action

    return sum(map_env_action(action) == 0 for action in range(len(ENV_ACTION_NAMES)))


def map_leftfire() -> int:
    """map_env_action(5): LEFTFIRE moves the paddle like LEFT (env action 3)."""
    from dqn.actions import map_env_action

    return map_env_action(5)


def greedy_q_shape() -> tuple[int, ...]:
    """Shape of the Q-values for one state, prepared the way select_action prepares it.

    Builds one seed-preset Q-network (q_online's architecture) rather than a whole agent: the
    shape is the same and the prompt does not wait for a second network and an optimizer.
    """
    import torch

    from dqn.network import build_network
    from palace.demos.lab import one_torch_thread, seed_config

    with one_torch_thread(), torch.inference_mode():
        q_online = build_network(seed_config(), (4, 84, 84), 3)
        state = torch.zeros((4, 84, 84), dtype=torch.uint8)
        batch = state.to(torch.float32).div_(255.0).unsqueeze_(0)
        return tuple(q_online(batch).shape)


def model_index_one_to_env() -> int:
    from dqn.actions import map_model_action

    return map_model_action(1)


def env_three_to_model() -> int:
    from dqn.actions import map_env2model

    return map_env2model(3)


def len_after_wrap() -> int:
    """len() of a 5-slot buffer after 7 stores (the circular write wraps around)."""
    import torch

    buffer = _pong_state_buffer(5, 2)
    state = torch.zeros((4, 84, 84), dtype=torch.uint8)
    for _ in range(7):
        buffer.store(_experience(state))
    return len(buffer)


def pong_state_shape() -> tuple[int, ...]:
    """Shape of the state after one real Pong step through the seed preset's pipeline."""
    from palace.demos.lab import real_transition

    return tuple(real_transition(seed=0, model_action=0).state.shape)


def distinct_in_batch() -> int:
    """Distinct slots in one batch of 32 drawn from 40 stored transitions."""
    import torch

    from dqn.replay import ReplayBuffer

    # Each state holds its own slot number, so a batch tells which slots it came from.
    buffer = ReplayBuffer(40, (1,), 32, state_dtype=torch.float32, seed=0)
    for i in range(40):
        buffer.store(_experience(torch.tensor([float(i)])))
    states = buffer.sample_batch()[0]
    return len(set(states[:, 0].tolist()))


def fresh_states_shape() -> tuple[int, ...]:
    return tuple(_pong_state_buffer(10, 2).states.shape)


def bytes_per_transition() -> int:
    """Bytes of one slot of a real Pong ReplayBuffer, over all five field tensors."""
    from palace.demos.lab import slot_bytes

    return sum(slot_bytes(frames=4, side=84, state_dtype="uint8").values())


def stored_max_after_sampling() -> int:
    """Largest stored value after sample_batch divided the batch in place (still 255)."""
    import torch

    buffer = _pong_state_buffer(2, 2)
    white = torch.full((4, 84, 84), 255, dtype=torch.uint8)
    buffer.store(_experience(white))
    buffer.store(_experience(white))
    buffer.sample_batch()
    return int(buffer.states.max())


def binary_wins_in_batch() -> int:
    """Rewarding transitions in one BinaryReplayBuffer batch of 32 (a stream with 1 win in 50)."""
    from palace.demos.lab import rewarding_shares

    shares = rewarding_shares(stream_length=2000, win_rate=1 / POSITIVE_EVERY, loss_rate=0.0,
                              batch_size=32, batches=1, seed=0)
    return round(shares["binary"] * 32)


def fill_twenty_percent() -> int:
    """len() of a 200-slot buffer after AgentDQN.fill(percent=20) on CartPole."""
    from palace.demos.lab import fill_count

    return fill_count(size=200, percent=20)


def frame_buffer_bytes_per_transition() -> int:
    """Bytes of tensor memory per transition in a FrameReplayBuffer of 1,000 Pong frames."""
    from dqn.replay_frames import FrameReplayBuffer

    return round(FrameReplayBuffer(1000, (84, 84), 4, batch_size=32, seed=0).bytes_per_transition)
