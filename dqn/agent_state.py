"""What an agent carries from one episode, and from one process, to the next.

`AgentDQN` inherits `AgentState`, which holds the glue around the paper's loop: the seeding of
each env at its first reset (and the random actions with it), the emulator-frame clock, and the
resume state that `dqn.training` writes into a checkpoint and reads back (`state_dict`,
`load_state_dict`, `rng_state`, `load_rng_state`). Moved out of `dqn.agent` so that module
reads like the paper; nothing here changed: the same keys, the same random streams. The
attributes below are set by `AgentDQN.__init__`.
"""

from __future__ import annotations

import random
import weakref
from typing import TYPE_CHECKING, Any

import gymnasium as gym

if TYPE_CHECKING:
    from torch import nn, optim

    from dqn.config import Config


class AgentState:
    """Env seeding, the frame clock and the resume state of an `AgentDQN` (a mixin)."""

    config: Config
    step: int
    episode: int
    frames: int
    epsilon: float
    action_space: gym.spaces.Discrete
    q_online: nn.Module
    q_target: nn.Module
    optimizer: optim.Optimizer
    _rng: random.Random
    _seeded_envs: weakref.WeakSet[gym.Env]
    _last_frame_number: int | None

    if TYPE_CHECKING:  # defined by AgentDQN
        @property
        def q_actor(self) -> nn.Module: ...

        def wait_for_learner(self) -> None: ...

        @staticmethod
        def _freeze(model: nn.Module) -> None: ...

    # ---- episodes ----
    def _reset(self, env: gym.Env) -> tuple[Any, dict[str, Any]]:
        # The first reset of each env is seeded (seed + episodes so far, so a resumed run does
        # not replay the same games), and the random actions with it; later resets continue
        # the env's own random stream.
        if env in self._seeded_envs:
            state, info = env.reset()
        else:
            seed = self.config.seed + self.episode
            state, info = env.reset(seed=seed)
            self.action_space.seed(seed)
            self._seeded_envs.add(env)
        self._last_frame_number = info.get("frame_number")
        return state, info

    def _count_frames(self, info: dict[str, Any]) -> int:
        """Emulator frames this step consumed (1 for envs that do not report frames)."""
        number = info.get("frame_number")
        if number is None or self._last_frame_number is None:
            return 1
        used = int(number) - self._last_frame_number
        self._last_frame_number = int(number)
        return used


    # ---- resume ----
    def rng_state(self) -> list[Any]:
        """The ε coin's generator state as plain values (lists, ints: weights_only-safe)."""
        version, internal, gauss = self._rng.getstate()
        return [version, list(internal), gauss]

    def load_rng_state(self, state: list[Any], env: gym.Env | None = None) -> None:
        """Restore `rng_state()`. `env`, whose own streams the caller restores, is marked as
        already seeded: the agent must not reseed it at its next reset."""
        version, internal, gauss = state
        self._rng.setstate((int(version), tuple(int(x) for x in internal), gauss))
        if env is not None:
            self._seeded_envs.add(env)

    def state_dict(self) -> dict[str, Any]:
        """Networks, optimizer, counters and ε: all a trainer needs to resume (tensors + plain values).

        With overlap, also the acting copy (one update behind), so a resumed run plays the
        same actions until its next training step as the run that was never stopped.
        """
        self.wait_for_learner()
        extra = {"q_actor": self.q_actor.state_dict()} if self.q_actor is not self.q_online else {}
        return {
            **extra,
            "q_online": self.q_online.state_dict(),
            "q_target": self.q_target.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "step": self.step, "episode": self.episode, "frames": self.frames,
            "epsilon": self.epsilon,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore what `state_dict` returned (raises KeyError/RuntimeError on a mismatch)."""
        self.wait_for_learner()
        self.q_online.load_state_dict(state["q_online"])  # float16 weights are cast on copy
        # A weights-only file (checkpoint.save_weights) has no twin and no optimizer state:
        # the twin becomes a copy of q_online and the optimizer starts fresh.
        self.q_target.load_state_dict(state.get("q_target", self.q_online.state_dict()))
        self._freeze(self.q_target)
        if self.q_actor is not self.q_online:
            self.q_actor.load_state_dict(state.get("q_actor", self.q_online.state_dict()))
        if "optimizer" in state:
            self.optimizer.load_state_dict(state["optimizer"])
        self.step = int(state["step"])
        self.episode = int(state["episode"])
        self.frames = int(state.get("frames", 0))
        self.epsilon = float(state["epsilon"])
