"""One gradient update at a time on a second thread, while the caller plays the next steps.

DQN alternates: play `train_frequency` steps, then one gradient update. On a CPU with two cores
the two can overlap. The caller (the training loop) samples the next batch and computes its
Bellman targets, hands the gradient step to this learner's thread, and goes on playing while
it runs; at the next training step it waits for that update before handing over the next.

What stays exactly DQN's: every update sees the same batch, the same targets and the same
online weights as in the one-thread loop, in the same order. What changes: the steps played
while update k runs are chosen by the weights after update k-1 (one update, `train_frequency`
steps, behind). The agent keeps that acting copy (`AgentDQN.q_actor`).

Torch ops release the GIL while they compute, so one thread per role is enough: the learner's
convolutions and the emulator's frames run side by side, each on one core with one intra-op
thread (`torch_threads=1`; more threads per role would make the two roles fight for cores).
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor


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
