"""A training run's record on disk: `metrics.csv` (one row per episode) and its PNG plot.

The agent only yields events; this module turns the per-episode ones into a CSV that survives a
crash (one flushed row per episode) and draws reward and loss curves smoothed with a moving
average, the way the article smooths its reward curve with `np.convolve`, and ε raw (a schedule,
not a noisy measurement: smoothing would only shift it).

matplotlib is imported only inside `plot_metrics`, and never through pyplot: the figure is drawn
on an Agg canvas of its own, so no global backend is switched and no window can open.
"""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

FIELDS: tuple[str, ...] = (
    "episode",
    "step",
    "frames",
    "total_reward",
    "mean_loss",
    "epsilon",
    "length",
    "wall_time",
)


EVAL_FIELDS: tuple[str, ...] = (
    "step",
    "episode",
    "mean_return",
    "std_return",
    "min_return",
    "max_return",
    "wins",
    "losses",
    "epsilon",
    "returns",
    "seconds",
    "wall_time",
)


class _CsvLog:
    """Appends one flushed CSV row at a time, so a crash loses nothing already written.

    `keep_upto` is for resume: rows whose `key` column is past the checkpoint being resumed
    (written before a crash that the checkpoint never saw) are dropped, so the CSV and the
    agent agree.
    """

    fields: tuple[str, ...] = ()
    key = ""

    def __init__(self, path: str | os.PathLike[str], keep_upto: int | None = None) -> None:
        self.path = Path(path)
        kept: list[dict[str, str]] = []
        if keep_upto is not None and self.path.exists():
            kept = [row for row in _read_rows(self.path, self.fields)
                    if int(row[self.key]) <= keep_upto]
        self.wall_offset = float(kept[-1]["wall_time"]) if kept else 0.0
        # The kept rows go to a temp file that replaces the CSV whole: a crash right here
        # leaves the old CSV, never a half-written one.
        # (palace.paths.write_file: an O_EXCL temp name, never a link planted beside the CSV.)
        from palace.paths import write_file

        def fill(fh: Any) -> None:
            text = io.TextIOWrapper(fh, encoding="utf-8", newline="")
            writer = csv.DictWriter(text, fieldnames=self.fields)
            writer.writeheader()
            writer.writerows(kept)
            text.flush()
            text.detach()

        write_file(self.path, fill, what="the metrics log")
        self._file = open(self.path, "a", newline="", encoding="utf-8")  # noqa: SIM115
        self._writer = csv.DictWriter(self._file, fieldnames=self.fields)

    def _write_row(self, row: dict[str, Any]) -> None:
        self._writer.writerow(row)
        self._file.flush()

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> _CsvLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class MetricsLog(_CsvLog):
    """`metrics.csv`: one row per finished episode (FIELDS); `keep_episodes` for resume."""

    fields = FIELDS
    key = "episode"

    def __init__(self, path: str | os.PathLike[str], keep_episodes: int | None = None) -> None:
        super().__init__(path, keep_episodes)

    def write(self, event: Any, wall_time: float) -> None:
        """Write one `EpisodeEvent`; `wall_time` is seconds since this process started training."""
        self._write_row(
            {
                "episode": event.episode,
                "step": event.step,
                "frames": event.frames,
                "total_reward": f"{event.total_reward:.6g}",
                "mean_loss": "" if event.mean_loss is None else f"{event.mean_loss:.6g}",
                "epsilon": f"{event.epsilon:.6g}",
                "length": event.length,
                "wall_time": f"{self.wall_offset + wall_time:.3f}",
            }
        )


class EvalLog(_CsvLog):
    """`eval.csv`: one row per evaluation during training (EVAL_FIELDS); `keep_steps` for resume.

    A win is an episode with a positive return (in Pong: the agent reached 21 first).
    """

    fields = EVAL_FIELDS
    key = "step"

    def __init__(self, path: str | os.PathLike[str], keep_steps: int | None = None) -> None:
        super().__init__(path, keep_steps)

    def write(self, event: Any, wall_time: float) -> None:
        """Write one `EvalEvent`; `wall_time` as for MetricsLog."""
        returns = [float(r) for r in event.returns]
        self._write_row(
            {
                "step": event.step,
                "episode": event.episode,
                "mean_return": f"{np.mean(returns):.6g}",
                "std_return": f"{np.std(returns):.6g}",
                "min_return": f"{min(returns):g}",
                "max_return": f"{max(returns):g}",
                "wins": sum(r > 0 for r in returns),
                "losses": sum(r < 0 for r in returns),
                "epsilon": f"{event.epsilon:g}",
                "returns": " ".join(f"{r:g}" for r in returns),
                "seconds": f"{event.seconds:.1f}",
                "wall_time": f"{self.wall_offset + wall_time:.3f}",
            }
        )


def _read_rows(path: Path, fields: tuple[str, ...] = FIELDS) -> list[dict[str, str]]:
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.DictReader(f)
        if reader.fieldnames is None or tuple(reader.fieldnames) != fields:
            what = "metrics.csv" if fields == FIELDS else "eval.csv"
            raise ValueError(f"{path}: not a {what} (header {reader.fieldnames})")
        return list(reader)


def read_eval(path: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    """eval.csv as one float array per numeric column (`returns` left out)."""
    rows = _read_rows(Path(path), EVAL_FIELDS)
    return {name: np.array([float(row[name]) for row in rows])
            for name in EVAL_FIELDS if name != "returns"}


def read_metrics(path: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    """The CSV as one float array per column (an empty mean_loss becomes NaN)."""
    rows = _read_rows(Path(path))
    return {
        name: np.array([float(row[name]) if row[name] != "" else math.nan for row in rows])
        for name in FIELDS
    }


def moving_average(values: Sequence[float] | np.ndarray, window: int) -> np.ndarray:
    """Mean over a sliding window of `window` values (NaNs ignored); len − window + 1 points.

    `np.convolve` with a box of ones, as the article does; NaNs (episodes with no update) are
    counted out of both the sum and the divisor instead of poisoning the whole window.
    """
    data = np.asarray(values, dtype=float)
    window = max(1, min(int(window), len(data)))
    if len(data) == 0:
        return data
    valid = ~np.isnan(data)
    box = np.ones(window)
    sums = np.convolve(np.where(valid, data, 0.0), box, mode="valid")
    counts = np.convolve(valid.astype(float), box, mode="valid")
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)


def smoothing_window(n_episodes: int) -> int:
    """A window that smooths without flattening: about 5 % of the episodes, 1..100."""
    return max(1, min(100, n_episodes // 20))


def plot_metrics(
    csv_path: str | os.PathLike[str],
    png_path: str | os.PathLike[str],
    window: int | None = None,
    title: str = "",
) -> Path:
    """Draw reward and loss per episode (raw, faint, plus the moving average) and ε raw.

    When `eval.csv` lies beside the CSV, a fourth panel shows the evaluation mean ± std per
    agent step. The PNG is written to a temporary file and renamed, so a reader never sees
    half an image.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    metrics = read_metrics(csv_path)
    episodes = metrics["episode"]
    window = smoothing_window(len(episodes)) if window is None else window
    window = max(1, min(window, len(episodes)))
    eval_path = Path(csv_path).with_name("eval.csv")
    evaluations = read_eval(eval_path) if eval_path.is_file() else None
    n_panels = 3 if evaluations is None else 4
    fig = Figure(figsize=(5 * n_panels, 4.2), layout="constrained")
    FigureCanvasAgg(fig)
    axes = list(fig.subplots(1, n_panels))
    if evaluations is not None:
        _eval_panel(axes.pop(), evaluations)
    panels = (
        ("total_reward", "total reward per episode", "tab:green"),
        ("mean_loss", "mean loss per episode", "tab:red"),
        ("epsilon", "ε after the episode", "tab:blue"),
    )
    for ax, (column, label, colour) in zip(axes, panels, strict=True):
        values = metrics[column]
        ax.set_title(label)
        ax.set_xlabel("episode")
        ax.grid(alpha=0.3)
        if len(values) == 0:
            continue
        if column == "epsilon":  # a schedule: drawn as it is, never smoothed
            ax.plot(episodes, values, color=colour, linewidth=1.8)
            continue
        ax.plot(episodes, values, color=colour, alpha=0.25, linewidth=0.8)
        smooth = moving_average(values, window)
        if len(smooth):
            # The k-th smoothed point averages episodes k .. k+window-1: plot it at the last.
            ax.plot(episodes[window - 1 :], smooth, color=colour, linewidth=1.8,
                    label=f"moving average ({window})")
            ax.legend(loc="best", fontsize="small")
    if title:
        fig.suptitle(title)
    png_path = Path(png_path)
    from palace.paths import write_file

    write_file(png_path, lambda fh: fig.savefig(fh, format="png", dpi=80), what="the plot")
    return png_path


def _eval_panel(ax: Any, evaluations: dict[str, np.ndarray]) -> None:
    steps, mean, std = evaluations["step"], evaluations["mean_return"], evaluations["std_return"]
    epsilon = f" (ε = {evaluations['epsilon'][-1]:g})" if len(steps) else ""
    ax.set_title(f"evaluation mean ± std{epsilon}")
    ax.set_xlabel("agent step")
    ax.grid(alpha=0.3)
    if len(steps):
        ax.fill_between(steps, mean - std, mean + std, color="tab:purple", alpha=0.2)
        ax.plot(steps, mean, color="tab:purple", marker="o", markersize=3, linewidth=1.8)
