"""Level 2: probe environments, tiny MDPs whose right Q-values are known in closed form.

A real `AgentDQN` (a small MLP, the real training loop, the real replay buffer) trains on each
probe for a few hundred steps with the learner's function plugged in; its Q-values must then
come within `TOLERANCE` of the known ones. Each probe isolates one part of the update (after
Andy Jones, "Debugging RL, Without the Agonizing Pain", 2021):

1. constant reward: one state, one action, reward 1, then the end: Q = 1 (the loss and the
   optimizer can fit a constant; a missing done mask gives 1/(1 − γ));
2. observation-dependent reward: state ±1, reward = state, one step: Q(s) = s (the network
   sees its input);
3. one-step delay: two steps, reward 1 at the end only: Q(first) = γ, Q(second) = 1
   (bootstrapping from the target works);
4. discounting: three steps, reward 1 at the end: Q = γ², γ, 1;
5. action-dependent reward: one state, action 1 pays +1, action 0 pays −1: Q = (−1, +1)
   (ŷ reads the action taken, and exploration tries both); and the agent plays what it learned:
   over the second half of the training steps, at ε = 0.2, a right ε-greedy earns
   (1 − ε)·1 + ε·0 = 0.8 a game on average; it must earn at least `PLAY_MIN` (an inverted coin,
   random 80 % of the time, earns 0.2).

Three more probes run only for the functions whose bug the five above cannot see (a family's
`extra_probes`, `palace/workshop/families/`), each measured to pass the project's code and fail
that bug:

6. rewards in streaks (the replay sampler): one state, the reward 1 for 50 games, then 0 for
   50, three times over; Q = 0.5, the mean of what the memory holds, when a batch is drawn from
   all of it; a batch of the newest transitions only learns the last streak (Q → 0);
7. a coin-flip split (the Bellman target): from the start (s = 0) a coin sends the game to
   s = +1 (reward +1 next) or s = −1 (reward −1): Q = 0, +1, −1; a target that carries a
   gradient (the residual gradient) also pulls Q(±1) towards each other, since it minimises
   the squared Bellman error of a random next state (Q(±1) → ±0.55 at γ = 0.9);
8. a long game (the ε schedule): 5 steps a game, each step action 1 pays +1 and action 0 pays
   −1; Q(last, a) = −1, +1, and the agent's own play earns (1 − ε)·1 = 0.8 a step once ε
   reaches its floor at step 150; a schedule counted in games reaches only ε ≈ 0.7 by the end.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch

GAMMA = 0.9
TOLERANCE = 0.15
STEPS = 150  # 110 updates: every verdict as at 300 steps, with margins (bench/workshop.py --margins)
# The play check averages the rewards of the last training steps, those with ε at its floor:
# the second half of the run (epsilon_decay_steps is half of it).
PLAY_MIN = 0.5  # 0.8 expected at ε = 0.2, the inverted coin 0.2: 3.7 standard errors from each


STREAK = 50  # games per streak in the streak probe
# The three extra probes train longer than the five: three cycles of two streaks of 50 games
# (a streak longer than a batch of 32), a split whose Q(±1) settles while its Q(0) target is
# still random, 5-step games. At 150 steps the project's code came too close to the tolerance
# or past it on each (streaks 0.26 off with seed 1, the split 0.24 off with seed 1, the long
# game 0.14 off with seed 0; `python bench/workshop.py --margins --steps 150 --seeds 0,1`).
EXTRA_STEPS = 300


class ProbeEnv(gym.Env):
    """A chain of `length` steps; observation = a float per step, reward at the last one."""

    def __init__(self, length: int = 1, n_actions: int = 1, random_sign: bool = False,
                 action_reward: bool = False) -> None:
        self.length, self.random_sign, self.action_reward = length, random_sign, action_reward
        self.observation_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.action_space = gym.spaces.Discrete(n_actions)
        self.t, self.sign = 0, 1.0

    def _obs(self) -> np.ndarray:
        if self.random_sign:
            return np.array([self.sign], dtype=np.float32)
        return np.array([self.t / max(self.length - 1, 1)], dtype=np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.t = 0
        self.sign = float(self.np_random.choice((-1.0, 1.0)))
        return self._obs(), {}

    def step(self, action: int):
        self.t += 1
        done = self.t >= self.length
        reward = 0.0
        if done:
            reward = self.sign if self.random_sign else 1.0
            if self.action_reward:
                reward = 1.0 if int(action) == 1 else -1.0
        obs = self._obs() if not done else np.zeros(1, dtype=np.float32)
        return obs, reward, done, False, {}


class StreakEnv(ProbeEnv):
    """One step, one state; the reward is 1 for `STREAK` games, then 0 for `STREAK`, and so on."""

    def __init__(self) -> None:
        super().__init__(1)
        self.games = 0

    def step(self, action: int):
        reward = 1.0 if (self.games // STREAK) % 2 == 0 else 0.0
        self.games += 1
        return np.zeros(1, dtype=np.float32), reward, True, False, {}


class SplitEnv(ProbeEnv):
    """s = 0, then a coin: s = +1 or −1, whose reward is its sign, then the end."""

    def __init__(self) -> None:
        super().__init__(2)

    def _obs(self) -> np.ndarray:
        return np.array([0.0 if self.t == 0 else self.sign], dtype=np.float32)

    def step(self, action: int):
        self.t += 1
        if self.t == 1:
            return self._obs(), 0.0, False, False, {}
        return np.zeros(1, dtype=np.float32), self.sign, True, False, {}


class LongGameEnv(ProbeEnv):
    """5 steps a game (s = t/4); every step action 1 pays +1, action 0 pays −1."""

    def __init__(self) -> None:
        super().__init__(5, n_actions=2)

    def step(self, action: int):
        self.t += 1
        done = self.t >= self.length
        obs = self._obs() if not done else np.zeros(1, dtype=np.float32)
        return obs, 1.0 if int(action) == 1 else -1.0, done, False, {}


@dataclass(frozen=True)
class Probe:
    name: str
    make: Any  # () -> ProbeEnv
    n_actions: int
    # (observation, action, known Q)
    expect: tuple[tuple[float, int, float], ...]
    plays: bool = False  # also check the training episodes' rewards (PLAY_MIN)
    steps: int | None = None  # training steps; None: STEPS


PROBES = (
    Probe("constant reward: Q = 1", lambda: ProbeEnv(1), 1, ((0.0, 0, 1.0),)),
    Probe("reward = observation: Q(±1) = ±1", lambda: ProbeEnv(1, random_sign=True), 1,
          ((-1.0, 0, -1.0), (1.0, 0, 1.0))),
    Probe("one-step delay: Q = γ, then 1", lambda: ProbeEnv(2), 1, ((0.0, 0, GAMMA), (1.0, 0, 1.0))),
    Probe("discounting over 3 steps: Q = γ², γ, 1", lambda: ProbeEnv(3), 1,
          ((0.0, 0, GAMMA ** 2), (0.5, 0, GAMMA), (1.0, 0, 1.0))),
    Probe("action-dependent reward: Q = (−1, +1), and played", lambda: ProbeEnv(1, n_actions=2,
          action_reward=True), 2, ((0.0, 0, -1.0), (0.0, 1, 1.0)), plays=True),
)
# Run only for the families that name them (`extra_probes`), after the five above.
EXTRA_PROBES = {
    "streaks": Probe(f"rewards in streaks of {STREAK} games: Q = 0.5, their mean", StreakEnv, 1,
                     ((0.0, 0, 0.5),), steps=EXTRA_STEPS),
    # Q(0) = 0 is not checked: its target is ±γ at random, so after 300 steps it still wanders
    # by about ±0.3 around 0 with the project's code (measured); Q(±1) is what the bug moves.
    "split": Probe("a coin-flip split: Q(±1) = ±1 after a random step", SplitEnv, 1,
                   ((1.0, 0, 1.0), (-1.0, 0, -1.0)), steps=EXTRA_STEPS),
    "long-game": Probe("a 5-step game paying ±1 a step: Q(last) = (−1, +1), and played", LongGameEnv, 2,
                       ((1.0, 0, -1.0), (1.0, 1, 1.0)), plays=True, steps=EXTRA_STEPS),
}


def probe_config(steps: int, **overrides: Any):
    from dqn.config import get_preset

    values = dict(mlp_hidden="32,32", buffer_size="2000", batch_size="32", learning_starts="40",
                  train_frequency="1", gamma=str(GAMMA), learning_rate="0.01", loss="mse",
                  max_grad_norm="10", target_update_interval="20", epsilon_start="1.0",
                  epsilon_min="0.2", epsilon_decay_steps=str(steps // 2), total_steps=str(steps),
                  seed="0", torch_threads="1")
    values.update({k: str(v) for k, v in overrides.items()})
    return get_preset("cartpole").with_overrides(values)


@dataclass(frozen=True)
class ProbeRun:
    """What one probe's training reached: the worst Q-value's error and, for a probe that
    plays, the mean reward a step of the agent's own last games."""
    worst: float  # the largest |Q − known| (inf when a value blew up)
    worst_line: str
    earned: float | None
    played: int
    epsilon_min: float


def train_probe(probe: Probe, steps: int | None = None, seed: int = 0, **overrides: Any) -> ProbeRun:
    """Train the real agent (with whatever is plugged into dqn) on one probe, seeded."""
    from dqn.agent import AgentDQN
    from dqn.events import EpisodeEvent
    from dqn.replay import build_replay_buffer

    steps = (probe.steps or STEPS) if steps is None else steps
    torch.manual_seed(seed)
    np.random.seed(seed)
    config = probe_config(steps, seed=seed, **overrides)
    env = probe.make()
    agent = AgentDQN(config, (1,), probe.n_actions, device="cpu")
    buffer = build_replay_buffer(config, (1,))
    games = [(event.total_reward, event.length) for event in agent.train(env, buffer, steps=steps)
             if isinstance(event, EpisodeEvent)]
    worst, worst_line = 0.0, ""
    for obs, action, want in probe.expect:
        q = agent.q_values(np.array([obs], dtype=np.float32))
        got = float(q[action])
        if not np.isfinite(got):
            return ProbeRun(float("inf"), f"Q(s={obs:g}, a={action}) is {got}: the values blew up",
                            None, 0, config.epsilon_min)
        error = abs(got - want)
        if error >= worst:
            worst, worst_line = error, f"Q(s={obs:g}, a={action}) = {got:.3f}, known {want:.3f}"
    earned, played = _earned(games, steps - config.epsilon_decay_steps) if probe.plays else (None, 0)
    return ProbeRun(worst, worst_line, earned, played, config.epsilon_min)


def run_probe(probe: Probe, steps: int | None = None, seed: int = 0,
              **overrides: Any) -> tuple[bool, str]:
    """Train on one probe; (passed, one line with the worst Q-value)."""
    steps = (probe.steps or STEPS) if steps is None else steps
    run = train_probe(probe, steps, seed, **overrides)
    if not np.isfinite(run.worst):
        return False, run.worst_line
    if run.worst > TOLERANCE:
        return False, f"{run.worst_line} after {steps} steps (tolerance {TOLERANCE})"
    if run.earned is not None:
        if run.earned < PLAY_MIN:
            return False, (f"the Q-values are right, but the agent's own games earned {run.earned:.2f} a "
                           f"step on average over its last {run.played} steps (at ε = {run.epsilon_min:g} "
                           f"a right ε-greedy earns {1 - run.epsilon_min:.1f}; at least {PLAY_MIN})")
        return True, (f"{run.worst_line}; its last {run.played} steps earned {run.earned:.2f} on "
                      f"average (within {TOLERANCE})")
    return True, f"{run.worst_line} (within {TOLERANCE})"


def _earned(games: list[tuple[float, int]], window: int) -> tuple[float, int]:
    """The mean reward a step over the last games covering `window` steps (and how many)."""
    total, steps = 0.0, 0
    for reward, length in reversed(games):
        if steps >= window:
            break
        total, steps = total + reward, steps + length
    return (total / steps if steps else 0.0), steps


def probes_for(extra: tuple[str, ...] = ()) -> tuple[Probe, ...]:
    return PROBES + tuple(EXTRA_PROBES[name] for name in extra)


def _one(probe: Probe, overrides: dict[str, Any]) -> tuple[bool, str, float]:
    started = time.perf_counter()
    try:
        ok, line = run_probe(probe, **overrides)
    except Exception as exc:  # noqa: BLE001 - the learner's code runs inside the agent
        from palace.workshop.level1 import where_raised

        message = (str(exc).splitlines() or [""])[0][:160]
        ok, line = False, f"training raised {type(exc).__name__}: {message}{where_raised(exc, _LEARNER[0])}"
    return ok, line, time.perf_counter() - started


_JOB: list[Any] = []  # (probes, overrides) for the forked workers of run_level2


def _forked(index: int) -> tuple[bool, str, float]:
    import torch

    torch.set_num_threads(1)
    probes, overrides = _JOB[0]
    return _one(probes[index], overrides)


def run_level2(overrides: dict[str, Any] | None = None, extra: tuple[str, ...] = (),
               workers: int = 1) -> Iterator[Any]:
    """One CaseResult per probe, with whatever function the child has plugged into dqn.

    With `workers` > 1 (the check's child process, on a machine with that many cores) the
    probes run in forked copies of this process, the plugged function included, each seeded
    as alone: the same verdicts, in the same order, in about 1/workers of the time."""
    from palace.workshop.level1 import CaseResult

    probes, overrides = probes_for(extra), dict(overrides or {})
    if workers > 1 and len(probes) > 1 and hasattr(os, "fork"):
        import multiprocessing

        import torch._dynamo  # noqa: F401 - the first optimizer imports it: once here, not per worker

        _JOB[:] = [(probes, overrides)]
        with multiprocessing.get_context("fork").Pool(min(workers, len(probes))) as pool:
            for probe, (ok, line, seconds) in zip(probes, pool.imap(_forked, range(len(probes))),
                                                  strict=True):
                yield CaseResult(2, f"{probe.name} ({seconds:.1f} s)", ok, "" if ok else line)
        return
    for probe in probes:
        ok, line, seconds = _one(probe, overrides)
        yield CaseResult(2, f"{probe.name} ({seconds:.1f} s)", ok, "" if ok else line)


_LEARNER: list[str | None] = [None]  # the learner's file, for line numbers in tracebacks
