"""Values behind the Drawing Compass's `predict` prompts, computed with the real Network and agent."""

from __future__ import annotations

from palace.demos.lab import one_torch_thread, seeded_network, state_batch, wrapper


def network_output_shape() -> tuple[int, ...]:
    """Output shape of Network(input_size=4, actions=3) on a batch of 6 real states: (6, 3)."""
    with one_torch_thread():
        q = seeded_network(0)(state_batch(6, 0))
    return tuple(q.shape)


def flatten_size() -> int:
    """Numbers the flatten hands to the first dense layer for one 4×84×84 state: 3136."""
    import torch

    with one_torch_thread():
        net = seeded_network(0)
        with torch.no_grad():
            x = net.relu3(net.conv3(net.relu2(net.conv2(net.relu1(net.conv1(state_batch(1, 0)))))))
            return int(net.flatten(x).shape[1])


def conv1_output_shape() -> tuple[int, ...]:
    """Shape after conv1 (32 filters, 8×8, stride 4) for one state: (1, 32, 20, 20)."""
    import torch

    with one_torch_thread():
        net = seeded_network(0)
        with torch.no_grad():
            return tuple(net.conv1(state_batch(1, 0)).shape)


def total_parameters() -> int:
    """Trainable numbers in the Nature Network with 3 actions: 1,685,667."""
    with one_torch_thread():
        return sum(p.numel() for p in seeded_network(0).parameters())


def unsqueeze0_shape() -> tuple[int, ...]:
    """A reset state [4, 84, 84] after unsqueeze(0): (1, 4, 84, 84)."""
    with one_torch_thread():
        state, _ = wrapper().reset()
    return tuple(state.unsqueeze(0).shape)


def unsqueeze1_shape() -> tuple[int, ...]:
    """A reset state [4, 84, 84] after unsqueeze(1): (4, 1, 84, 84)."""
    with one_torch_thread():
        state, _ = wrapper().reset()
    return tuple(state.unsqueeze(1).shape)


def argmax_dim1_shape() -> tuple[int, ...]:
    """Shape of Network(states).argmax(dim=1) for a batch of 6: (6,)."""
    with one_torch_thread():
        return tuple(seeded_network(0)(state_batch(6, 0)).argmax(dim=1).shape)


def max_dim0_shape() -> tuple[int, ...]:
    """Shape of Network(states).max(dim=0).values for a batch of 6 states, 3 actions: (3,)."""
    with one_torch_thread():
        return tuple(seeded_network(0)(state_batch(6, 0)).max(dim=0).values.shape)


def gather_shape() -> tuple[int, ...]:
    """Shape of q.gather(dim=1, index=actions.unsqueeze(1)) for a batch of 6: (6, 1)."""
    import torch

    with one_torch_thread():
        q = seeded_network(0)(state_batch(6, 0))
        actions = torch.tensor([0, 1, 2, 2, 1, 0])
        return tuple(q.gather(dim=1, index=actions.unsqueeze(1)).shape)


def target_trainable_tensors() -> int:
    """Parameter tensors of a fresh AgentDQN's q_target that require a gradient: 0."""
    from dqn.agent import AgentDQN
    from dqn.config import get_preset

    with one_torch_thread():
        agent = AgentDQN(get_preset("seed"), (4, 84, 84), 3, device="cpu")
    return sum(p.requires_grad for p in agent.q_target.parameters())


def rmsprop_first_step() -> float:
    """Largest weight change of q_online after one real RMSprop step (lr 0.00025): ≈ 0.0025."""
    from palace.demos.lab import first_step_gap

    return round(first_step_gap(0.00025), 6)


def old_network_parameters() -> int:
    """Parameters of the article's first design (128·7, 64·5, 32·3, stride 1): 85,185,251."""
    from palace.demos.lab import old_network

    return sum(p.numel() for p in old_network("meta").parameters())
