"""A short real CartPole training run, for the tests of commands that read what it leaves."""

from __future__ import annotations

from pathlib import Path


def short_cartpole_run(run_dir: Path, steps: int) -> Path:
    """Train CartPole for `steps` agent steps into `run_dir` (last, best, metrics.csv, ...)."""
    from dqn.config import get_preset
    from dqn.training import new_session

    config = get_preset("cartpole").with_overrides(
        {"total_steps": str(steps), "episodes": "0", "learning_starts": "50", "batch_size": "16"})
    session = new_session(config, run_dir)
    try:
        for _ in session.events():
            pass
    finally:
        session.close()
    return run_dir
