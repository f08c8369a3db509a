"""Level-1 cases for AgentDQN.__init__: what the constructor builds, and what trains what.

The project's constructor and the learner's each build an agent from the same seed (an
uninitialised `AgentDQN.__new__` handed to the function, as Python does). The cases compare
what a right constructor leaves: which tensors the optimizer trains (by name, so a list, a
generator or `itertools.chain` of the right ones are all right), the twins equal and the target
frozen, ε and the counters, and that a checkpoint written by the project's own agent resumes
into the new one (its optimizer state must fit tensor for tensor).
"""

from __future__ import annotations

import contextlib
from typing import Any

import torch

from dqn.agent import AgentDQN
from palace.workshop.families import Case, family, patch_method
from palace.workshop.families.agent import OBS, small_config


def _build(fn: Any, seed: int, actions: int = 2, **overrides: Any) -> AgentDQN:
    torch.manual_seed(seed)
    agent = AgentDQN.__new__(AgentDQN)
    fn(agent, small_config(seed=seed, **overrides), (OBS,), actions, "cpu")
    return agent


def _close(agent: AgentDQN) -> None:
    with contextlib.suppress(Exception):  # a half-built agent may lack what close() puts back
        agent.close()


def _names(agent: AgentDQN) -> dict[int, str]:
    names = {id(p): f"q_online.{n}" for n, p in agent.q_online.named_parameters()}
    names.update({id(p): f"q_target.{n}" for n, p in agent.q_target.named_parameters()})
    return names


def _steps(agent: AgentDQN, seed: int, steps: int) -> None:
    """Real gradient steps (the project's own _gradient_step) on random batches."""
    g = torch.Generator().manual_seed(seed + 1)
    for _ in range(steps):
        states = torch.randn(32, OBS, generator=g)
        actions = torch.randint(0, agent.n_actions, (32,), generator=g)
        agent._gradient_step(states, actions, torch.randn(32, generator=g))


@family("dqn.agent:AgentDQN.__init__", plug=patch_method(AgentDQN, "__init__"))
def init_cases() -> list[Case]:
    def trains(seed: int, **overrides: Any):
        def run(fn):
            agent = _build(fn, seed, **overrides)
            try:
                names = _names(agent)
                return {
                    "optimizer": type(agent.optimizer).__name__,
                    "learning rate": [g["lr"] for g in agent.optimizer.param_groups],
                    "the tensors it trains": [names.get(id(p), "a tensor of neither twin")
                                              for g in agent.optimizer.param_groups
                                              for p in g["params"]],
                }
            finally:
                _close(agent)
        return run

    def starts(seed: int, **overrides: Any):
        def run(fn):
            agent = _build(fn, seed, **overrides)
            try:
                return {
                    "q_online": [p.detach().clone() for p in agent.q_online.parameters()],
                    "q_target": [p.detach().clone() for p in agent.q_target.parameters()],
                    "q_target trainable": any(p.requires_grad for p in agent.q_target.parameters()),
                    "epsilon": agent.epsilon, "step": agent.step, "episode": agent.episode,
                    "frames": agent.frames, "actions": agent.n_actions,
                }
            finally:
                _close(agent)
        return run

    def two_steps(seed: int, **overrides: Any):
        def run(fn):
            agent = _build(fn, seed, **overrides)
            try:
                _steps(agent, seed, 2)
                return {"q_online after 2 steps": [p.detach().clone() for p in agent.q_online.parameters()],
                        "q_target after 2 steps": [p.detach().clone() for p in agent.q_target.parameters()]}
            finally:
                _close(agent)
        return run

    def resumes(seed: int, **overrides: Any):
        def run(fn):
            torch.manual_seed(seed)
            healthy = AgentDQN(small_config(seed=seed, **overrides), (OBS,), 2, device="cpu")
            _steps(healthy, seed, 2)
            saved = healthy.state_dict()
            healthy.close()
            agent = _build(fn, seed + 50, **overrides)
            try:
                agent.load_state_dict(saved)  # what `palace train --resume` does
                _steps(agent, seed + 9, 1)
                return {"q_online after resuming and 1 step":
                        [p.detach().clone() for p in agent.q_online.parameters()]}
            finally:
                _close(agent)
        return run

    return [
        Case("Adam (the cartpole preset): the tensors the optimizer trains", trains(0)),
        Case("RMSprop (the article's optimizer): the tensors it trains", trains(1, optimizer="rmsprop",
                                                                                learning_rate=0.00025)),
        Case("a fresh agent: equal twins, a frozen target, ε and the counters at their start",
             starts(2, epsilon_start=0.7)),
        Case("two gradient steps: q_online moves, q_target stays", two_steps(3)),
        Case("a checkpoint of the project's own agent resumes into it (its optimizer state fits)",
             resumes(4)),
    ]
