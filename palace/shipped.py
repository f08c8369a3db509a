"""The Pong run that ships with the palace: its agent and its record, read from their files.

`palace/agents/` holds the agent (`pong.pt`, weights only, half precision) and the run's own
files as `palace train` wrote them (`pong-run/config.json`, `metrics.csv`, `eval.csv`,
`metrics.png`). Everything the palace says about that run (the Stone Shaper's card, its
`{pong_run.*}` placeholders, docs/RESULTS.md's figures via `bench/pong_results.py`) is computed
here from those files, so no number about it is ever typed by hand.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

AGENTS = Path(__file__).parent / "agents"
RUN_DIR = AGENTS / "pong-run"
NATURE_SCORE = 18.9  # the Nature paper's DQN on Pong (Mnih et al. 2015, Extended Data Table 2)
HUMAN_SCORE = 9.3  # the paper's professional human tester
RANDOM_SCORE = -20.7  # the paper's random policy


@dataclass(frozen=True)
class RunSummary:
    """What a reader asks of a Pong run, from its metrics.csv and eval.csv."""

    steps: int  # agent steps trained
    episodes: int
    hours: float  # training hours on the run's clock (evaluations included)
    evaluations: int
    eval_step: int  # the step of the best evaluation
    eval_mean: float  # its mean return (ε = eval_epsilon, eval_games games)
    eval_std: float
    eval_wins: int
    eval_games: int
    eval_epsilon: float
    last_eval_mean: float
    first_win_step: int | None  # the first evaluation with a positive mean
    steps_to_zero: int | None  # the first step where the training return's moving average ≥ 0
    steps_to_18: int | None  # ... ≥ 18
    hours_to_18: float | None
    eval_steps_to_18: int | None  # the first evaluation with mean ≥ 18
    window: int  # the moving average's episodes
    steps_per_second: float

    def values(self) -> dict[str, Any]:
        """The placeholder values ({pong_run.NAME}); a step never reached reads "not yet"."""
        out: dict[str, Any] = {}
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            out[name] = "not yet" if value is None else value
        out["nature_score"] = NATURE_SCORE
        return out


def summarise(run_dir: str | Path, window: int = 20) -> RunSummary:
    """Read a run folder's metrics.csv and eval.csv (ValueError naming the file when broken)."""
    from palace.runlog import moving_average, read_eval, read_metrics

    run_dir = Path(run_dir)
    metrics = read_metrics(run_dir / "metrics.csv")
    evals = read_eval(run_dir / "eval.csv")
    if len(metrics["step"]) == 0 or len(evals["step"]) == 0:
        raise ValueError(f"{run_dir}: no episodes or no evaluations recorded")
    steps, wall = metrics["step"], metrics["wall_time"]
    smooth = moving_average(metrics["total_reward"], window)
    smooth_steps = steps[len(steps) - len(smooth):]

    def first(mask: np.ndarray, at: np.ndarray) -> int | None:
        hits = np.flatnonzero(mask)
        return int(at[hits[0]]) if len(hits) else None

    best = int(np.argmax(evals["mean_return"]))
    to_18 = first(smooth >= 18, smooth_steps)
    hours_to_18 = None
    if to_18 is not None:
        hours_to_18 = float(wall[np.flatnonzero(steps == to_18)[0]]) / 3600
    games = int(evals["wins"][best] + evals["losses"][best])
    total_wall = max(float(wall[-1]), float(evals["wall_time"][-1]))
    return RunSummary(
        steps=int(max(steps[-1], evals["step"][-1])), episodes=int(metrics["episode"][-1]),
        hours=total_wall / 3600, evaluations=len(evals["step"]),
        eval_step=int(evals["step"][best]), eval_mean=float(evals["mean_return"][best]),
        eval_std=float(evals["std_return"][best]), eval_wins=int(evals["wins"][best]),
        eval_games=games, eval_epsilon=float(evals["epsilon"][best]),
        last_eval_mean=float(evals["mean_return"][-1]),
        first_win_step=first(evals["mean_return"] > 0, evals["step"]),
        steps_to_zero=first(smooth >= 0, smooth_steps), steps_to_18=to_18,
        hours_to_18=hours_to_18, eval_steps_to_18=first(evals["mean_return"] >= 18, evals["step"]),
        window=window, steps_per_second=float(steps[-1]) / total_wall if total_wall > 0 else math.nan,
    )


def shipped_summary() -> RunSummary | None:
    """The shipped run's summary, or None in a checkout without it."""
    if not ((RUN_DIR / "metrics.csv").is_file() and (RUN_DIR / "eval.csv").is_file()):
        return None
    return summarise(RUN_DIR)
