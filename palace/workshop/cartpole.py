"""Level 3: CartPole trained with the learner's function in place must learn.

The `cartpole` preset (dqn/config.py) trains for up to `MAX_STEPS` agent steps; every
`EVAL_EVERY` steps `EVAL_EPISODES` greedy episodes are played on a separate env. The level
passes as soon as their mean return reaches `TARGET`. The healthy code (nothing replaced)
reached 196 after 10,000 steps (bench/learn_cartpole.py --max-steps 40000 --eval-every 2500
--eval-episodes 10 --target 195, seed 42, 39 s wall on the busy 2-core machine).

The learning curve (training returns and greedy evaluations, by step) is emitted as a
`curve` event so the screen can draw it beside the healthy one.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from typing import Any

MAX_STEPS = 20_000
EVAL_EVERY = 2_500
EVAL_EPISODES = 5
TARGET = 150.0


def train_cartpole(emit: Callable[[dict[str, Any]], None], label: str,
                   max_steps: int = MAX_STEPS, seed: int = 42) -> dict[str, Any]:
    """Train the preset (with whatever is plugged into dqn); returns the curve as a dict."""
    import numpy as np
    import torch

    from dqn.agent import AgentDQN
    from dqn.config import get_preset
    from dqn.envs import make_env
    from dqn.events import EpisodeEvent
    from dqn.replay import build_replay_buffer
    from dqn.seeding import set_config_seed

    config = get_preset("cartpole").with_overrides({"total_steps": str(max_steps), "seed": str(seed)})
    set_config_seed(config.seed)
    env, eval_env = make_env(config), make_env(config)
    agent = AgentDQN.from_env(config, env, device="cpu")
    buffer = build_replay_buffer(config, tuple(env.observation_space.shape))
    episodes: list[tuple[int, float]] = []
    evals: list[tuple[int, float]] = []
    reached = None
    started = time.perf_counter()
    try:
        for event in agent.train(env, buffer, steps=max_steps):
            if isinstance(event, EpisodeEvent):
                episodes.append((event.step, event.total_reward))
                continue
            if event.step % EVAL_EVERY:
                continue
            returns = agent.run(eval_env, EVAL_EPISODES, epsilon=0.0, seed=config.seed + 10_000 + event.step)
            mean = float(np.mean(returns))
            if not np.isfinite(mean):
                mean = 0.0
            evals.append((event.step, mean))
            emit({"type": "progress", "label": label, "step": event.step, "of": max_steps,
                  "return": mean, "seconds": round(time.perf_counter() - started, 1)})
            if mean >= TARGET:
                reached = event.step
                break
    finally:
        env.close()
        eval_env.close()
    del torch
    return {"label": label, "episodes": episodes, "evals": evals, "reached": reached,
            "target": TARGET, "max_steps": max_steps,
            "seconds": round(time.perf_counter() - started, 1)}


def run_level3(emit: Callable[[dict[str, Any]], None], learner_file: str | None) -> Iterator[Any]:
    from palace.workshop.level1 import CaseResult, where_raised

    name = f"CartPole: greedy return ≥ {TARGET:g} within {MAX_STEPS:,} steps"
    try:
        curve = train_cartpole(emit, "yours" if learner_file else "healthy")
    except Exception as exc:  # noqa: BLE001 - the learner's code runs inside the agent
        message = (str(exc).splitlines() or [""])[0][:160]
        yield CaseResult(3, name, False, f"training raised {type(exc).__name__}: {message}"
                         f"{where_raised(exc, learner_file)}")
        return
    emit({"type": "curve", **curve})
    best = max((r for _, r in curve["evals"]), default=0.0)
    if curve["reached"] is not None:
        yield CaseResult(3, f"{name}: reached at step {curve['reached']:,} ({curve['seconds']:.0f} s)", True)
    else:
        yield CaseResult(3, name, False, f"the best greedy return was {best:.1f} after {MAX_STEPS:,} "
                         f"steps ({curve['seconds']:.0f} s): it did not learn")
