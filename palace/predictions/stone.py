"""The values behind the Stone's `predict` prompts, computed by running the real code.

Each function takes no argument, runs `dqn` code on small sizes and returns what the learner
must predict. torch is imported inside the functions: importing this module stays cheap. The
Bellman-target prompts use the seed preset with the small MLP network (same γ, same loss, same
`_train_q_online`), so each answer takes milliseconds instead of building two Nature CNNs.
"""

from __future__ import annotations

import functools
from typing import Any

TARGET_VALUES = (0.5, 2.0, -1.0)  # what the target twin says about s′ in the y-tree prompt


@functools.cache
def _network() -> Any:
    import torch

    from dqn.network import Network

    with torch.random.fork_rng():
        torch.manual_seed(0)
        return Network()


def _small_seed_agent() -> Any:
    """A seed-preset agent on 4-number observations (MLP), on the CPU."""
    from dqn.agent import AgentDQN
    from dqn.config import get_preset

    config = get_preset("seed").with_overrides({"network": "mlp", "device": "cpu"})
    return AgentDQN(config, (4,), 3)


def _float_buffer(size: int, batch_size: int) -> Any:
    import torch

    from dqn.replay import ReplayBuffer

    return ReplayBuffer(size, (4,), batch_size, state_dtype=torch.float32, seed=0)


def _bellman_y(done: bool) -> float:
    """y as _train_q_online computes it for one transition (r = 1, Q_target(s′) = TARGET_VALUES).

    The online twin is set to answer 0 for every action, so with the seed preset's MSE on a
    batch of one, the loss the real method returns is (y − 0)²: y = √loss (y is positive here).
    """
    import torch

    from dqn.replay import Experience

    agent = _small_seed_agent()
    with torch.no_grad():
        for net, bias in ((agent.q_online, (0.0, 0.0, 0.0)), (agent.q_target, TARGET_VALUES)):
            last = net.layers[-1]
            last.weight.zero_()
            last.bias.copy_(torch.tensor(bias))
    buffer = _float_buffer(1, 1)
    state = torch.ones(4)
    buffer.store(Experience(state, 2, 1.0, state, done))
    loss = agent._train_q_online(buffer)
    return round(loss ** 0.5, 2)


def one_bellman_target() -> float:
    """r = 1, target values [0.5, 2.0, −1.0], done = False: 1 + 0.99 · 2.0 = 2.98."""
    return _bellman_y(done=False)


def one_bellman_target_done() -> float:
    """The same transition with done = True: the mask leaves y = r = 1.0."""
    return _bellman_y(done=True)


def sampled_states_shape() -> tuple[int, ...]:
    """Shape of sample_batch's states from a batch-8 buffer of 20 Pong-sized states."""
    import torch

    from dqn.actions import map_env2model
    from dqn.replay import Experience, ReplayBuffer

    buffer = ReplayBuffer(20, (4, 84, 84), 8, map_env2model=map_env2model, seed=0)
    state = torch.zeros((4, 84, 84), dtype=torch.uint8)
    for _ in range(20):
        buffer.store(Experience(state, 0, 0.0, state, False))
    return tuple(buffer.sample_batch()[0].shape)


def discount_after_100() -> float:
    """γ¹⁰⁰ for the seed preset's γ, to 3 decimals."""
    from dqn.config import get_preset

    return round(get_preset("seed").gamma ** 100, 3)


def max_next_shape() -> tuple[int, ...]:
    """Shape of Q_target(next_states).max(dim=1).values for 6 next states."""
    import torch

    with torch.no_grad():
        return tuple(_network()(torch.zeros(6, 4, 84, 84)).max(dim=1).values.shape)


def gathered_shape() -> tuple[int, ...]:
    """Shape of q_online(states).gather(dim=1, index=actions.unsqueeze(dim=1)) for 6 states."""
    import torch

    actions = torch.tensor([0, 1, 2, 2, 1, 0])
    with torch.no_grad():
        q_values = _network()(torch.zeros(6, 4, 84, 84))
        return tuple(q_values.gather(dim=1, index=actions.unsqueeze(dim=1)).shape)


def huber_at_three() -> float:
    """The nature preset's loss for a single error of 3 (Huber, δ = 1): 2.5."""
    import torch

    from dqn.agent import build_loss
    from dqn.config import get_preset

    loss = build_loss(get_preset("nature").loss)
    return round(float(loss(torch.tensor([3.0]), torch.tensor([0.0]))), 3)


def _trained_agent(steps: int) -> tuple[Any, Any]:
    """A small seed agent after `steps` real gradient steps on random 4-number transitions."""
    import torch

    from dqn.replay import Experience

    agent = _small_seed_agent()
    buffer = _float_buffer(32, 8)
    generator = torch.Generator().manual_seed(0)
    for i in range(32):
        state = torch.rand(4, generator=generator)
        buffer.store(Experience(state, i % 3, float(i % 5 == 0), torch.rand(4, generator=generator), i % 7 == 0))
    for _ in range(steps):
        agent._train_q_online(buffer)
    return agent, buffer


def target_params_with_grad() -> int:
    """Parameters of q_target holding a gradient after one _train_q_online step: 0."""
    agent, _ = _trained_agent(1)
    return sum(p.grad is not None for p in agent.q_target.parameters())


def twin_gap_after_sync() -> float:
    """Largest |Q_online − Q_target| on a batch right after a sync: 0.0."""
    import torch

    agent, buffer = _trained_agent(3)
    agent._update_q_target(agent.config.target_update_interval)
    states = buffer.sample_batch()[0]
    with torch.no_grad():
        return round(float((agent.q_online(states) - agent.q_target(states)).abs().max()), 6)


def overlap_weight_differences() -> int:
    """Weights that differ between a one-thread and an overlapped run with random play (ε = 1)."""
    from palace.demos.lab import one_torch_thread, overlap_run

    with one_torch_thread():
        serial, overlapped = (overlap_run(48, 4, overlap, epsilon=1.0)["weights"] for overlap in (False, True))
        return int((serial != overlapped).sum())
