"""Level-1 cases for AgentDQN's learning methods (rooms 2-5), on a small real agent.

Every case builds its agent afresh from fixed seeds, so the project's function and the
learner's see the same weights and the same batch.
"""

from __future__ import annotations

import random
from collections import Counter
from typing import Any

import torch

from dqn.agent import AgentDQN
from dqn.config import get_preset
from dqn.replay import Experience, build_replay_buffer
from palace.workshop.compare import compare
from palace.workshop.families import Case, family, patch_method

OBS = 4


def small_config(**overrides: Any):
    base = dict(mlp_hidden="16,16", buffer_size="200", batch_size="32", torch_threads="1")
    base.update({k: str(v) for k, v in overrides.items()})
    return get_preset("cartpole").with_overrides(base)


def make_agent(seed: int = 0, actions: int = 2, twins_differ: bool = True, **overrides: Any) -> AgentDQN:
    """A CartPole-sized MLP agent; with `twins_differ`, q_online is moved away from q_target."""
    torch.manual_seed(seed)
    agent = AgentDQN(small_config(seed=seed, **overrides), (OBS,), actions, device="cpu")
    if twins_differ:
        with torch.no_grad():
            for p in agent.q_online.parameters():
                p.add_(torch.randn(p.shape, generator=torch.Generator().manual_seed(seed + 7)) * 0.3)
    return agent


def filled_buffer(agent: AgentDQN, seed: int, done_share: float = 0.3, n: int = 120):
    buffer = build_replay_buffer(agent.config, (OBS,))
    g = torch.Generator().manual_seed(seed)
    for _ in range(n):
        state, next_state = torch.randn(OBS, generator=g), torch.randn(OBS, generator=g)
        action = int(torch.randint(0, agent.n_actions, (1,), generator=g))
        reward = float(torch.randn(1, generator=g))
        done = bool(torch.rand(1, generator=g) < done_share)
        buffer.store(Experience(state.numpy(), action, reward, next_state.numpy(), done))
    return buffer


# ---------------------------------------------------------------- the Bellman target
def _targets_check(expected: Any, got: Any) -> str | None:
    if isinstance(got, tuple | list) and len(got) == 3 and isinstance(got[2], torch.Tensor) \
            and got[2].requires_grad:
        return ("y carries a gradient (requires_grad=True): the target must be a constant, "
                "computed from q_target under torch.no_grad() (or detached)")
    return compare(_named(expected), _named(got), "")


def _named(out: Any) -> Any:
    if isinstance(out, tuple | list) and len(out) == 3:
        return {"states": out[0], "actions": out[1], "y": out[2]}
    return out


@family("dqn.agent:AgentDQN._sample_targets",
        plug=patch_method(AgentDQN, "_sample_targets"), extra_probes=("split",))
def sample_targets_cases() -> list[Case]:
    def on(seed: int, done_share: float = 0.3, **overrides: Any):
        def run(fn):
            agent = make_agent(seed, **overrides)
            return fn(agent, filled_buffer(agent, seed, done_share))
        return run

    return [
        Case("a random batch of 32, some transitions done", on(0), _targets_check),
        Case("every transition done: y = r", on(1, done_share=1.0), _targets_check),
        Case("no transition done", on(2, done_share=0.0), _targets_check),
        Case("γ = 0: y = r", on(3, gamma=0.0), _targets_check),
        Case("γ = 1", on(4, gamma=1.0), _targets_check),
    ]


# ---------------------------------------------------------------- one gradient step
@family("dqn.agent:AgentDQN._gradient_step", plug=patch_method(AgentDQN, "_gradient_step"))
def gradient_step_cases() -> list[Case]:
    def on(seed: int, steps: int = 2, loss=None, **overrides: Any):
        def run(fn):
            agent = make_agent(seed, **overrides)
            if loss is not None:
                agent.loss_func = loss  # the agent's loss, as a demo swaps it
            g = torch.Generator().manual_seed(seed + 1)
            losses = []
            for _ in range(steps):
                states = torch.randn(32, OBS, generator=g)
                actions = torch.randint(0, agent.n_actions, (32,), generator=g)
                y = torch.randn(32, generator=g)
                losses.append(fn(agent, states, actions, y))
            weights = [p.detach().clone() for p in agent.q_online.parameters()]
            target = [p.detach().clone() for p in agent.q_target.parameters()]
            return {"losses": losses, "q_online weights": weights, "q_target weights": target}
        return run

    return [
        Case("one step: the loss and q_online's new weights", on(0, steps=1)),
        Case("two steps in a row (gradients must not pile up)", on(1, steps=2)),
        Case("five steps, the agent's loss set to MSE", on(2, steps=5, loss=torch.nn.MSELoss())),
        Case("three actions, Huber", on(3, steps=3, actions=3)),
        Case("RMSprop, no gradient clipping", on(4, steps=3, optimizer="rmsprop", max_grad_norm=0)),
    ]


# ---------------------------------------------------------------- the target sync
def _sync_check(expected: Any, got: Any) -> str | None:
    if isinstance(got, dict) and got.get("q_target trainable"):
        return "q_target's parameters require gradients after the sync: the lazy twin must stay frozen"
    return compare(expected, got, "after the sync:")


@family("dqn.agent:AgentDQN._sync_target", plug=patch_method(AgentDQN, "_sync_target"),
        probe_overrides={"tau": 0.1, "target_update_interval": 1})
def sync_target_cases() -> list[Case]:
    def on(seed: int, tau: float, times: int = 1):
        def run(fn):
            agent = make_agent(seed, tau=tau)
            results = None
            for _ in range(times):
                results = fn(agent)
            return {
                "returned": results,
                "q_target": [p.detach().clone() for p in agent.q_target.parameters()],
                "q_online": [p.detach().clone() for p in agent.q_online.parameters()],
                "q_target trainable": any(p.requires_grad for p in agent.q_target.parameters()),
            }
        return run

    return [
        Case("hard sync (τ = 1): q_target becomes a copy of q_online", on(0, 1.0), _sync_check),
        Case("soft sync τ = 0.5", on(1, 0.5), _sync_check),
        Case("soft sync τ = 0.01, three times", on(2, 0.01, times=3), _sync_check),
        Case("soft sync τ = 0.9", on(3, 0.9), _sync_check),
    ]


# ---------------------------------------------------------------- ε-greedy
def _greedy(agent: AgentDQN, state: Any, network: Any = None) -> int:
    net = agent.q_online if network is None else network
    with torch.no_grad():
        q = net(torch.as_tensor(state, dtype=torch.float32).unsqueeze(0))
    return agent.map_model_action(int(q.argmax(dim=1)))


def _choice_check(epsilon: float, n_actions: int, calls: int):
    """Frequencies, not one exact sequence: any fair coin and any uniform draw are right."""
    def check(expected: Any, got: Any) -> str | None:
        if isinstance(got, str):  # a problem found while playing
            return got
        if isinstance(expected, str):
            return f"the project's own function failed this case: {expected}"
        greedy_share, counts = got
        want = 1 - epsilon + epsilon / n_actions
        spread = 4 * (want * (1 - want) / calls) ** 0.5 + 1e-9
        if abs(greedy_share - want) > spread:
            return (f"at ε = {epsilon} the greedy action was chosen {greedy_share:.0%} of the time, "
                    f"expected about {want:.0%} (1 − ε + ε/{n_actions})")
        if epsilon > 0 and len(counts) < n_actions:
            return f"at ε = {epsilon} only actions {sorted(counts)} were ever played: explore them all"
        return None
    return check


@family("dqn.agent:AgentDQN.select_action", plug=patch_method(AgentDQN, "select_action"))
def select_action_cases() -> list[Case]:
    def play(epsilon: float, calls: int = 600, seed: int = 0, reduce: bool = False,
             other_network: bool = False):
        def run(fn):
            actions = 3 if reduce else 2
            agent = make_agent(seed, actions=actions, reduce_actions=reduce)
            agent.action_space.seed(seed)  # Pong's 6 env actions when reduced, else 2
            coin = random.Random(seed)
            g = torch.Generator().manual_seed(seed)
            other = None
            if other_network:
                other = make_agent(seed + 100, actions=actions).q_online
            greedy, counts = 0, Counter()
            for _ in range(calls):
                state = torch.randn(OBS, generator=g).numpy()
                action = fn(agent, epsilon, state, other, coin)
                if isinstance(action, torch.Tensor) or not isinstance(action, int):
                    return f"select_action returned {type(action).__name__} {action!r}, expected an int env action"
                valid = (0, 3, 2) if reduce else tuple(range(actions))
                if action not in valid:
                    return f"action {action} is not an env action of this agent (expected one of {valid})"
                counts[action] += 1
                greedy += action == _greedy(agent, state, other)
            return greedy / calls, counts
        return run

    return [
        Case("ε = 0: always the argmax of Q", play(0.0, 200), _choice_check(0.0, 2, 200)),
        Case("ε = 1: always a random action", play(1.0, 300, seed=1), _choice_check(1.0, 2, 300)),
        Case("ε = 0.3: greedy about 85% of the time (2 actions)", play(0.3, 600, 2),
             _choice_check(0.3, 2, 600)),
        Case("Pong's reduced actions: greedy env action 0, 3 or 2", play(0.0, 200, 3, reduce=True),
             _choice_check(0.0, 3, 200)),
        Case("ε = 0 with another network passed in: its argmax",
             play(0.0, 200, 4, other_network=True), _choice_check(0.0, 2, 200)),
    ]


# ---------------------------------------------------------------- ε decay
@family("dqn.agent:AgentDQN._reduce_epsilon", plug=patch_method(AgentDQN, "_reduce_epsilon"),
        extra_probes=("long-game",))
def reduce_epsilon_cases() -> list[Case]:
    def on(epsilon: float, step: int, episode: int, **overrides: Any):
        def run(fn):
            agent = make_agent(0, twins_differ=False, **overrides)
            agent.step, agent.episode = step, episode
            return fn(agent, epsilon)
        return run

    linear = dict(epsilon_schedule="linear", epsilon_start=1.0, epsilon_min=0.02, epsilon_decay_steps=10_000)
    exponential = dict(epsilon_schedule="exponential", epsilon_start=0.995, epsilon_min=0.1,
                       epsilon_decay=0.9995)
    return [
        Case("linear, step 0", on(1.0, 0, 0, **linear)),
        Case("linear, step 2,500 of 10,000 (episode 40)", on(1.0, 2_500, 40, **linear)),
        Case("linear, step 5,000 (episode 120)", on(0.6, 5_000, 120, **linear)),
        Case("linear, past the end: the floor", on(0.02, 25_000, 300, **linear)),
        Case("exponential, one episode from 0.995", on(0.995, 300, 1, **exponential)),
        Case("exponential at the floor stays there", on(0.1, 9_000, 4_000, **exponential)),
    ]


# ---------------------------------------------------------------- the episode's reward sum
@family("dqn.agent:AgentDQN.run", plug=patch_method(AgentDQN, "run"))
def run_cases() -> list[Case]:
    def cartpole(episodes: int, epsilon: float = 0.0, seed: int | None = 3, coin_seed: int | None = None,
                 watch: bool = False):
        def run(fn):
            from dqn.envs import make_env

            agent = make_agent(0)
            env = make_env(agent.config)
            env.reset(seed=11)  # where a run without a seed goes on from
            calls: list[int] = []
            coin = random.Random(coin_seed) if coin_seed is not None else None
            try:
                returns = fn(agent, env, episodes, epsilon, seed, coin,
                             (lambda e: calls.append(1)) if watch else None)
            finally:
                env.close()
            return {"returns": returns, "watch calls": len(calls)} if watch else returns
        return run

    def signed(episodes: int, seed: int):
        def run(fn):
            from palace.workshop.probes import ProbeEnv

            torch.manual_seed(seed)
            agent = AgentDQN(small_config(seed=seed), (1,), 1, device="cpu")
            return fn(agent, ProbeEnv(2, random_sign=True), episodes, 0.0, seed, None, None)
        return run

    return [
        Case("3 greedy CartPole episodes from seed 3 (a reward of 1 per step)", cartpole(3)),
        Case("ε = 0.5 with the coin given", cartpole(2, 0.5, 4, coin_seed=2)),
        Case("rewards of −1 and +1: a probe game, 6 episodes", signed(6, 1)),
        Case("watch_first: after the reset and every step of episode 1 only", cartpole(2, watch=True)),
        Case("no seed: the env goes on from where it was", cartpole(2, seed=None)),
        Case("0 episodes: an empty list", cartpole(0)),
    ]
