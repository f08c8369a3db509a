"""A training run from a `Config`: env, replay buffer and agent, checkpoints `last`/`best`, resume.

The agent only yields events; `TrainingSession` wraps `AgentDQN.train` and adds what a run on
disk needs: it writes `last` (and, when small, the replay buffer) every `LAST_EVERY_S` seconds
at an episode end, at the end and on request (Ctrl-C), and `best` whenever the mean return of
the last `BEST_WINDOW` episodes beats the best so far (not before `checkpoint_min_episodes`).

Choices, written down:
- A stop in the middle of an episode (Ctrl-C, or a step budget spent) drops that episode: the
  checkpoint counts finished episodes only, its steps and transitions are kept. The resumed run
  starts a new episode.
- The replay buffer is saved next to `last` as `replay-<step>.pt` when it takes at most
  `replay_save_mb` MiB (default 4 GiB: CartPole's, the `nature` frame buffer's 0.7 GB; not the
  article's 50,000 full Pong stacks, 2.8 GB... unless asked). A big buffer makes `last` slow
  to write, so `last` is then written less often: never more than 1/40 of the run's time goes
  into saving (at least every `LAST_EVERY_S` seconds otherwise).
  When the buffer was not saved (too big, lost or damaged), a resumed run refills it before
  learning again: with `fill` (random play, `fill_percent` of it) when the config fills, and
  in any case updates wait until the buffer holds `learning_starts` transitions, played by
  the current ε-greedy policy.
- With `eval_interval` > 0, every `eval_interval` agent steps the agent plays `eval_episodes`
  episodes on a separate env at ε = `eval_epsilon` (the paper: 0.05, with random no-op
  starts), learning nothing, and `best` is the checkpoint with the best evaluation mean.
  Without it, `best` follows the mean training return of the last `BEST_WINDOW` episodes.
- RNG states (the agent's ε coin and random actions, the env) are saved with `last`, so a
  CartPole run stopped at an episode end and resumed continues exactly as if never stopped.
  ALE's emulator keeps a random state of its own, so a resumed Pong run is close, not equal.

This module writes files but draws nothing; the CLI (`palace train`) shows the progress.
"""

from __future__ import annotations

import math
import os
import random
import time
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np
import torch

from dqn.agent import AgentDQN
from dqn.checkpoint import CheckpointError, agent_from_payload, load_checkpoint, save_checkpoint
from dqn.config import Config, ConfigError, check_combination
from dqn.envs import make_env
from dqn.events import EpisodeEvent, StepEvent
from dqn.replay import ReplayFileError, ReplayMemory, build_replay_buffer
from dqn.seeding import set_config_seed

LAST_EVERY_S = 30.0
SAVE_SHARE = 1 / 40  # at most this share of the run's time goes into writing `last`
BEST_WINDOW = 10
LAST, BEST = "last", "best"


class FillEvent(NamedTuple):
    """Progress of the random-play fill before training: `done` of `target` transitions."""

    done: int
    target: int


class SaveEvent(NamedTuple):
    """A checkpoint was written (`kind` is "last" or "best")."""

    kind: str
    path: Path
    step: int
    episode: int


class EvalEvent(NamedTuple):
    """An evaluation during training: `returns` of its episodes, played at `epsilon`."""

    step: int
    episode: int
    returns: list[float]
    epsilon: float
    seconds: float

    @property
    def mean(self) -> float:
        return float(np.mean(self.returns))

    @property
    def std(self) -> float:
        return float(np.std(self.returns))


Event = StepEvent | EpisodeEvent | FillEvent | SaveEvent | EvalEvent


def _rng_states(agent: AgentDQN, env: gym.Env) -> dict[str, Any]:
    # Plain values only (ints, lists, dicts): weights_only loading accepts them.
    return {
        "agent": agent.rng_state(),
        "env": env.unwrapped.np_random.bit_generator.state,
        # The stream of ε-greedy's random actions: the agent's own copy of the action space.
        "action_space": agent.action_space.np_random.bit_generator.state,
    }


def _restore_rng_states(agent: AgentDQN, env: gym.Env, states: dict[str, Any]) -> None:
    env.unwrapped.np_random.bit_generator.state = states["env"]
    agent.action_space.np_random.bit_generator.state = states["action_space"]
    # The env's random stream is already where the stopped run left it: the agent must not
    # reseed it at its first reset (it seeds every env it has not seen before).
    agent.load_rng_state(states["agent"], env)


@dataclass
class TrainingSession:
    """One run: its config, folder, env, replay buffer and agent, plus best-return tracking."""

    config: Config
    run_dir: Path
    env: gym.Env
    replay_buffer: ReplayMemory
    agent: AgentDQN
    obs_shape: tuple[int, ...]
    n_actions: int
    best_mean_return: float = -float("inf")
    recent_returns: deque[float] = field(default_factory=lambda: deque(maxlen=BEST_WINDOW))
    finished_episodes: int = 0
    needs_fill: bool = True
    saved_buffer: bool = False
    eval_env: gym.Env | None = None
    _last_saved_at: float = field(default_factory=time.monotonic)
    _save_every_s: float = LAST_EVERY_S
    _saved_once: bool = False
    # Seconds of training before this process (from `last`; None for a checkpoint that
    # predates the field), so every log of a resumed run keeps one clock.
    wall_offset: float | None = 0.0
    _started_at: float = field(default_factory=time.monotonic)

    def wall_time(self) -> float:
        """Seconds this run has trained, over all its processes (eval time included)."""
        return (self.wall_offset or 0.0) + time.monotonic() - self._started_at

    # ---- checkpoints ----
    def _extra(self) -> dict[str, Any]:
        return {
            "best_mean_return": self.best_mean_return,
            "recent_returns": list(self.recent_returns),
            "finished_episodes": self.finished_episodes,
            "wall_time": round(self.wall_time(), 3),
        }

    def _save(self, kind: str, extra: dict[str, Any]) -> Path:
        agent = self.agent
        started = agent.episode
        agent.episode = self.finished_episodes  # a half-played episode is not kept (see top)
        try:
            return save_checkpoint(self.run_dir / kind, agent, self.config, self.obs_shape,
                                   self.n_actions, extra)
        finally:
            agent.episode = started

    def save_last(self) -> SaveEvent:
        """Write the replay buffer (when small) and then `last`, which names that buffer file."""
        extra = self._extra()
        extra["rng"] = _rng_states(self.agent, self.env)
        started = time.monotonic()
        old = sorted(self.run_dir.glob("replay-*.pt"))
        if self.replay_buffer.nbytes <= self.config.replay_save_mb * 2**20:
            name = f"replay-{self.agent.step}.pt"
            self.replay_buffer.save(self.run_dir / name)
            extra["replay_file"] = name
            self.saved_buffer = True
        path = self._save(LAST, extra)
        for stale in old:  # only now: until `last` names the new file, the old one is in use
            if stale.name != extra.get("replay_file"):
                stale.unlink(missing_ok=True)
        self._last_saved_at = now = time.monotonic()
        self._save_every_s = max(LAST_EVERY_S, (now - started) / SAVE_SHARE)
        self._saved_once = True
        return SaveEvent(LAST, path, self.agent.step, self.finished_episodes)

    def _maybe_best(self, total_reward: float) -> SaveEvent | None:
        self.recent_returns.append(total_reward)
        if self.config.eval_interval > 0:
            return None  # `best` follows the evaluations
        if self.finished_episodes < max(1, self.config.checkpoint_min_episodes):
            return None
        mean = float(np.mean(self.recent_returns))
        if mean <= self.best_mean_return:
            return None
        self.best_mean_return = mean
        path = self._save(BEST, {**self._extra(), "mean_return": mean, "window": BEST_WINDOW})
        return SaveEvent(BEST, path, self.agent.step, self.finished_episodes)

    # ---- evaluation ----
    def evaluate_now(self) -> EvalEvent:
        """Play `eval_episodes` at `eval_epsilon` on the evaluation env (made once)."""
        c = self.config
        if self.eval_env is None:
            self.eval_env = make_env(c)
        started = time.monotonic()
        # A seed of its own per evaluation (the run's seed and the step): reproducible games,
        # different from one evaluation to the next, and no draw from the training streams.
        seed = 1_000_000 * (c.seed + 1) + self.agent.step
        result = evaluate(self.agent, self.eval_env, c.eval_episodes, c.eval_epsilon, seed=seed)
        return EvalEvent(self.agent.step, self.finished_episodes, result.returns,
                         c.eval_epsilon, time.monotonic() - started)

    def _best_from_eval(self, event: EvalEvent) -> SaveEvent | None:
        if event.mean <= self.best_mean_return:
            return None
        self.best_mean_return = event.mean
        path = self._save(BEST, {**self._extra(), "mean_return": event.mean,
                                 "eval_returns": list(event.returns),
                                 "eval_epsilon": event.epsilon})
        return SaveEvent(BEST, path, self.agent.step, self.finished_episodes)

    def close(self) -> None:
        """Close the envs (training and evaluation) and the agent (its thread, torch settings)."""
        self.agent.close()
        self.env.close()
        if self.eval_env is not None:
            self.eval_env.close()
            self.eval_env = None

    # ---- the loop ----
    def events(self, should_stop: Callable[[], bool] = lambda: False) -> Iterator[Event]:
        """Fill if needed, then train to the config's budget, yielding every event.

        `should_stop()` is asked after each step; when it says True the loop ends after
        saving `last`. `last` is always written at the end.
        """
        if self.needs_fill and self.config.fill_percent > 0:
            target = int(self.replay_buffer.size * self.config.fill_percent / 100)
            yield FillEvent(0, target)
            progress: list[int] = [0]

            def on_fill(done: int, total: int) -> None:
                progress[0] = done
                if should_stop():
                    raise _StopFill

            try:
                self.agent.fill(self.env, self.replay_buffer, self.config.fill_percent, on_fill)
            except _StopFill:
                yield self.save_last()
                return
            yield FillEvent(progress[0], target)
        self.needs_fill = False
        every = self.config.eval_interval
        for event in self.agent.train(self.env, self.replay_buffer):
            yield event
            if isinstance(event, EpisodeEvent):
                self.finished_episodes = event.episode
                best = self._maybe_best(event.total_reward)
                if best is not None:
                    yield best
                # The first episode end writes `last` too: a run is resumable from then on.
                if (not self._saved_once
                        or time.monotonic() - self._last_saved_at >= self._save_every_s):
                    yield self.save_last()
            elif every and isinstance(event, StepEvent) and event.step % every == 0:
                evaluation = self.evaluate_now()
                yield evaluation
                best = self._best_from_eval(evaluation)
                if best is not None:
                    yield best
            if should_stop():
                break
        yield self.save_last()


class _StopFill(Exception):
    """Raised from the fill callback to end `fill` early on a stop request."""


def check_device(name: str) -> None:
    """Refuse a device this machine does not have, in one line (ConfigError), before any work."""
    if name.startswith("cuda") and not torch.cuda.is_available():
        raise ConfigError(f"device {name!r}: this torch ({torch.__version__}) sees no CUDA GPU; "
                          "use cpu or auto")
    if name == "mps" and not torch.backends.mps.is_available():
        raise ConfigError("device 'mps': not available on this machine; use cpu or auto")


def prefer_one_cpu_thread(agent: AgentDQN) -> None:
    """One torch intra-op thread for an agent on the CPU, unless told otherwise.

    On a busy 2-core CPU, torch's worker threads spin and made training far slower (measured
    under load: CartPole 108 s vs 5.6 s for 3,000 steps; Nature-CNN batch-32 updates 48 s vs
    7 s). `torch_threads` in the config (`--set torch_threads=N`) or OMP_NUM_THREADS wins.
    The agent's `close()` puts the thread count back.
    """
    if (agent.device.type == "cpu" and getattr(agent.config, "torch_threads", 0) == 0
            and "OMP_NUM_THREADS" not in os.environ):
        torch.set_num_threads(1)


def _build(config: Config, run_dir: Path, device: str | torch.device | None) -> TrainingSession:
    check_device(str(device) if device is not None else config.device)
    check_combination(config)
    set_config_seed(config.seed)
    env = make_env(config)
    agent = AgentDQN.from_env(config, env, device)
    prefer_one_cpu_thread(agent)
    try:
        replay_buffer = build_replay_buffer(config, agent.obs_shape, agent.device,
                                            agent.map_env2model)
    except ValueError as exc:
        env.close()
        raise ConfigError(f"replay: {exc}") from None
    return TrainingSession(config, Path(run_dir), env, replay_buffer, agent, agent.obs_shape,
                           agent.n_actions)


def new_session(config: Config, run_dir: str | os.PathLike[str],
                device: str | torch.device | None = None) -> TrainingSession:
    """A fresh run of `config` in `run_dir` (the folder must exist)."""
    return _build(config, Path(run_dir), device)


def resume_session(run_dir: str | os.PathLike[str], config: Config | None = None,
                   device: str | torch.device | None = None) -> TrainingSession:
    """The run in `run_dir`, continued from its `last` checkpoint.

    `config` (e.g. with a new budget) replaces the checkpoint's; every field that shapes the
    network must match, or loading the weights fails with a CheckpointError.
    """
    run_dir = Path(run_dir)
    path = run_dir / LAST
    payload = load_checkpoint(path)
    if payload.get("contents") == "weights":
        raise CheckpointError(f"{path}: a weights-only file (no optimizer, no target twin): "
                              "it plays, but cannot resume training")
    if config is None:
        _, config = agent_from_payload(payload, path, "cpu")
    session = _build(config, run_dir, device)
    try:
        session.agent.load_state_dict(payload["agent"])
    except (RuntimeError, KeyError, TypeError, ValueError) as exc:
        session.env.close()
        raise CheckpointError(f"{path}: weights do not fit the network ({exc})") from None
    extra = payload.get("extra") or {}
    session.finished_episodes = int(extra.get("finished_episodes", payload["episode"]))
    session.best_mean_return = float(extra.get("best_mean_return", -float("inf")))
    session.recent_returns.extend(float(r) for r in extra.get("recent_returns", []))
    wall = extra.get("wall_time")
    session.wall_offset = float(wall) if isinstance(wall, int | float) and math.isfinite(wall) \
        and wall >= 0 else None
    if extra.get("rng"):
        try:
            _restore_rng_states(session.agent, session.env, extra["rng"])
        except (TypeError, ValueError, KeyError, IndexError, OverflowError):
            session.close()
            raise CheckpointError(f"{path}: its saved random states are damaged") from None
    replay_file = extra.get("replay_file")
    if replay_file:
        kind = type(session.replay_buffer)
        try:
            session.replay_buffer = kind.from_file(run_dir / replay_file, session.agent.device,
                                                   session.agent.map_env2model)
            session.needs_fill = False
        except ReplayFileError:
            session.needs_fill = True  # lost or damaged: refill with random play instead
    return session


class EvalResult(NamedTuple):
    returns: list[float]
    frames: list[np.ndarray]  # rgb frames of the first episode when recorded, else empty

    @property
    def mean(self) -> float:
        return float(np.mean(self.returns))

    @property
    def std(self) -> float:
        return float(np.std(self.returns))


def evaluate(agent: AgentDQN, env: gym.Env, episodes: int = 10, epsilon: float = 0.0,
             seed: int | None = None, record: bool = False,
             render: Callable[[gym.Env], np.ndarray] | None = None) -> EvalResult:
    """Play `episodes` episodes at ε (no learning); `record` keeps the first one's rgb frames.

    Frames come from `render(env)` if given, else from `env.render()` (then `env` must be
    made with render_mode="rgb_array"). ε's coin has its own generator seeded from `seed`,
    so evaluating never shifts the agent's training random stream.
    """
    render = render or (lambda e: e.render())
    frames: list[np.ndarray] = []

    def keep(e: gym.Env) -> None:
        frames.append(np.asarray(render(e)))

    returns = agent.run(env, episodes, epsilon, seed=seed, coin=random.Random(seed),
                        watch_first=keep if record else None)
    return EvalResult(returns, frames)
