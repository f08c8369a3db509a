"""What `AgentDQN.train` yields: plain records the CLI and the TUI turn into bars and plots.

The agent draws nothing and writes no files; whoever consumes these events decides that.
"""

from __future__ import annotations

from typing import NamedTuple


class StepEvent(NamedTuple):
    """One agent step (one call of env.step on the agent's env)."""

    step: int  # agent steps taken so far, over the whole run (after this step)
    episode: int  # the episode this step belongs to (1-based)
    reward: float  # reward of this step
    loss: float | None  # training loss of this step, None when no update ran
    epsilon: float  # ε used to pick this step's action
    frames: int  # raw emulator frames seen so far (agent steps × frames per step)
    action: int = -1  # the env action played (added last so positional use stays valid)


class EpisodeEvent(NamedTuple):
    """The end of one episode."""

    episode: int  # the episode that just ended (1-based)
    step: int  # agent steps taken so far, over the whole run
    total_reward: float  # sum of the episode's rewards
    mean_loss: float | None  # mean of this episode's losses, None when no update ran
    epsilon: float  # ε after this episode's decay
    frames: int  # raw emulator frames seen so far
    length: int  # agent steps in this episode
