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


def noop_share_at_epsilon_one() -> float:
    """Share of NOOP among 3,000 fully random select_action calls, to one decimal.

    At ε = 1 the network is never asked, so a small MLP agent with Pong's action maps stands in
    for the CNN one (building two Nature CNNs would be the slowest part, for nothing).
    """
    import gymnasium

    from dqn.actions import ENV_ACTION_NAMES, map_env2model
    from dqn.agent import AgentDQN
    from palace.demos.plumb_line import seed_config

    agent = AgentDQN(seed_config().with_overrides({"network": "mlp"}), (4,), 3)

    class _Env:  # select_action only reads env.action_space
        action_space = gymnasium.spaces.Discrete(len(ENV_ACTION_NAMES), seed=0)

    picks = [map_env2model(agent.select_action(_Env, 1.0, None)) for _ in range(3000)]
    return round(picks.count(0) / 3000, 1)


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
    from palace.demos.plumb_line import one_torch_thread, seed_config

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
    from palace.demos.plumb_line import real_transition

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
    from palace.demos.plumb_line import slot_bytes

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
    from palace.demos.plumb_line import rewarding_shares

    shares = rewarding_shares(stream_length=2000, win_rate=1 / POSITIVE_EVERY, loss_rate=0.0,
                              batch_size=32, batches=1, seed=0)
    return round(shares["binary"] * 32)


def fill_twenty_percent() -> int:
    """len() of a 200-slot buffer after AgentDQN.fill(percent=20) on CartPole."""
    from palace.demos.plumb_line import fill_count

    return fill_count(size=200, percent=20)
