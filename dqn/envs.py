"""Build the environment a Config asks for, with its observation pipeline."""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from dqn.preprocessing import PreprocessingWrapper

_ale_registered = False


def register_ale() -> None:
    """Register the Atari envs with Gymnasium (once), with ALE's start-up banner silenced.

    ALE prints its banner straight to the process's stdout at every ROM load; under a
    full-screen terminal app that would scribble over the screen.
    """
    global _ale_registered
    if not _ale_registered:
        import ale_py

        ale_py.ALEInterface.setLoggerMode(ale_py.LoggerMode.Error)
        gym.register_envs(ale_py)
        _ale_registered = True


def make_env(config: Any, render_mode: str | None = None) -> gym.Env:
    """The env of `config.pipeline`:

    - `article`: the raw NoFrameskip env + PreprocessingWrapper (torch uint8 [4, 84, 84]);
    - `atari`: Gymnasium's AtariPreprocessing (frame skip, max over the last two frames,
      84×84 grayscale, random no-ops at reset) + FrameStackObservation (numpy uint8 [4, 84, 84]);
    - `vector`: the env as it is (CartPole: float32 [4]).
    """
    pipeline = config.pipeline
    if pipeline == "vector":
        return gym.make(config.env_id, render_mode=render_mode)
    register_ale()
    if pipeline == "article":
        env = gym.make(config.env_id, render_mode=render_mode)
        return PreprocessingWrapper(env, skip=config.skip, resize=config.resize,
                                    concatenate=config.concatenate,
                                    interpolation_mode=config.interpolation_mode)
    if pipeline == "atari":
        # frameskip=1 in the base env: AtariPreprocessing does the skipping (and the max-pool).
        env = gym.make(config.env_id, render_mode=render_mode, frameskip=1)
        env = gym.wrappers.AtariPreprocessing(env, noop_max=config.noop_max,
                                              frame_skip=config.frame_skip,
                                              screen_size=config.resize, grayscale_obs=True,
                                              terminal_on_life_loss=False, scale_obs=False)
        return gym.wrappers.FrameStackObservation(env, stack_size=config.concatenate)
    raise ValueError(f"unknown pipeline {pipeline!r}")


def n_actions(config: Any, env: gym.Env) -> int:
    """Outputs of the Q-network: 3 when Pong's actions are reduced, else the env's count."""
    if config.reduce_actions:
        from dqn.actions import MODEL_ACTIONS

        return len(MODEL_ACTIONS)
    return int(env.action_space.n)
