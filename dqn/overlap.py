"""Who runs the gradient step: the paper's one-thread loop, or a second thread (`overlap`).

DQN alternates: play `train_frequency` steps, then one gradient update. `AgentDQN` decides
*when* to update and to sync the target twin; a learner object from this module decides *how*:

- `SameThreadLearner` (the default; the paper's loop): the update runs at once, on the calling
  thread, and `q_online` itself chooses the actions.
- `OverlappedLearner` (`overlap = true`, the `nature` preset): on a CPU with two cores the
  update and the playing can overlap. At each training step the caller's thread samples the
  next batch and computes its Bellman targets, waits for the update in flight, copies q_online
  into the acting copy `q_actor`, and hands the gradient step to the learner thread
  (`BackgroundLearner`); it then goes on playing while that step runs.

What stays exactly DQN's: every update sees the same batch, the same targets and the same
online weights as in the one-thread loop, in the same order. What changes: the steps played
while update k runs are chosen by the weights after update k-1 (one update, `train_frequency`
steps, behind): the agent's `q_actor`. A target sync that falls while an update is in flight
waits for it (`sync_target`), so q_target never copies half-updated weights.

Torch ops release the GIL while they compute, so one thread per role is enough: the learner's
convolutions and the emulator's frames run side by side, each on one core with one intra-op
thread (`torch_threads=1`; more threads per role would make the two roles fight for cores).
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from contextlib import contextmanager
from typing import TYPE_CHECKING

import torch
from torch import nn

if TYPE_CHECKING:  # the agent builds its learner; at run time this module needs no agent import
    from dqn.agent import AgentDQN
    from dqn.replay_base import ReplayMemory

# Python's GIL hand-over while overlapped training runs (restored when it stops): at the default
# 5 ms the learner thread waited behind the acting thread's Python code between two torch ops;
# 0.5 ms gave ~7 % more steps/s (measured, docs/PERFORMANCE.md).
SWITCH_INTERVAL_S = 0.0005


class SameThreadLearner:
    """The paper's loop: each update runs at once on the calling thread; q_online acts."""

    def __init__(self, agent: AgentDQN) -> None:
        self._agent = agent

    @property
    def q_actor(self) -> nn.Module:
        """The network that chooses actions: q_online itself."""
        return self._agent.q_online

    def update(self, replay_buffer: ReplayMemory) -> float | None:
        """One gradient step now; its loss, or None while the buffer is short."""
        self._agent.schedule_learning_rate()
        return self._agent._train_q_online(replay_buffer)

    def sync_target(self) -> None:
        """Sync q_target now (nothing is in flight)."""
        self._agent._sync_target()

    def wait(self) -> None:
        """Nothing runs in the background: nothing to wait for."""

    @contextmanager
    def training(self) -> Iterator[None]:
        """Around a training loop: nothing to set up."""
        yield

    def close(self) -> None:
        """No thread to let go."""


class OverlappedLearner:
    """The gradient step on a second thread while the caller plays on with `q_actor`."""

    def __init__(self, agent: AgentDQN, flush_denormal: bool = False) -> None:
        self._agent = agent
        # The acting copy, one update behind q_online; frozen like the target twin.
        self.q_actor: nn.Module = agent._new_network()
        self.q_actor.load_state_dict(agent.q_online.state_dict())
        agent._freeze(self.q_actor)
        # The denormal flag is per thread: the learner thread sets its own once.
        self._thread = BackgroundLearner((lambda: torch.set_flush_denormal(True))
                                         if flush_denormal else None)
        self._sync_pending = 0  # target syncs waiting for the update in flight

    @property
    def thread(self) -> BackgroundLearner:
        """The learner thread (for probes that time its waits)."""
        return self._thread

    def update(self, replay_buffer: ReplayMemory) -> float | None:
        """Hand this training step's update to the learner thread.

        Returns the previous update's loss (the one that just finished), or None.
        """
        agent = self._agent
        if not replay_buffer.enough():
            return None
        if self._sync_pending:  # the targets must come from the synced q_target
            self.wait()
        batch = agent._sample_targets(replay_buffer)  # meanwhile the update in flight runs on
        self.wait()
        agent.schedule_learning_rate()  # nothing in flight: the rate the one-thread loop uses
        with torch.no_grad():  # the steps until the next training step act on these weights
            for actor, online in zip(self.q_actor.parameters(), agent.q_online.parameters(), strict=True):
                actor.copy_(online)
        self._thread.submit(agent._gradient_step, *batch)
        return self._thread.take_loss()

    def sync_target(self) -> None:
        """Sync q_target now, or (q_online is mid-update) once that update is done."""
        if self._thread.busy:
            self._sync_pending += 1
            return
        self._agent._sync_target()

    def wait(self) -> None:
        """Finish the update in flight, and the target syncs that waited for it.

        Changes no value the one-thread loop would not have: the acting copy is only refreshed
        at the next training step.
        """
        if self._thread.wait():
            for _ in range(self._sync_pending):  # several only for soft syncs (τ < 1) every step
                self._agent._sync_target()
            self._sync_pending = 0

    @contextmanager
    def training(self) -> Iterator[None]:
        """Around a training loop: a short GIL switch interval, put back afterwards."""
        before = sys.getswitchinterval()
        sys.setswitchinterval(min(before, SWITCH_INTERVAL_S))
        try:
            yield
        finally:
            sys.setswitchinterval(before)

    def close(self) -> None:
        """Finish the update in flight, then let the thread go."""
        self._thread.close()


Learner = SameThreadLearner | OverlappedLearner


class BackgroundLearner:
    """At most one update in flight; `wait` joins it and keeps its loss until `take_loss`."""

    def __init__(self, initializer: Callable[[], object] | None = None) -> None:
        self._initializer = initializer  # run once on the learner thread (per-thread CPU state)
        self._executor: ThreadPoolExecutor | None = None
        self._in_flight: Future[float] | None = None
        self._loss: float | None = None  # of the last finished update, not yet reported

    @property
    def busy(self) -> bool:
        """Whether an update has been handed over and not yet waited for."""
        return self._in_flight is not None

    @property
    def started(self) -> bool:
        """Whether the thread is there (from the first `submit` until `close`)."""
        return self._executor is not None

    def submit(self, update: Callable[..., float], *args: object) -> None:
        """Start `update(*args)` on the learner thread; the previous one must be waited for."""
        if self._in_flight is not None:
            raise RuntimeError("BackgroundLearner.submit: an update is still in flight; wait first")
        if self._executor is None:
            self._executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="dqn-learner",
                                                initializer=self._initializer)
        self._in_flight = self._executor.submit(update, *args)

    def wait(self) -> bool:
        """Join the update in flight (re-raising its error); True if there was one."""
        future = self._in_flight
        if future is None:
            return False
        try:
            loss = future.result()
        except BaseException:
            # Interrupted while waiting (a KeyboardInterrupt raised in this thread by a
            # signal): the update still runs, so it stays in flight and the next wait joins it.
            # Otherwise the update itself failed: it is over, and its error goes up.
            if future.done():
                self._in_flight = None
            raise
        self._in_flight = None
        self._loss = loss
        return True

    def take_loss(self) -> float | None:
        """The loss of the last finished update, once (None if already taken or none ran)."""
        loss, self._loss = self._loss, None
        return loss

    def close(self) -> None:
        """Wait for the update in flight, then let the thread go."""
        try:
            self.wait()
        finally:
            if self._executor is not None:
                self._executor.shutdown(wait=True)
                self._executor = None


def build_learner(agent: AgentDQN, overlap: bool, flush_denormal: bool = False) -> Learner:
    """The agent's learner: overlapped on a second thread, or in the calling thread."""
    if overlap:
        return OverlappedLearner(agent, flush_denormal)
    return SameThreadLearner(agent)
