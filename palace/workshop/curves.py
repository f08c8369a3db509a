"""Level 3's learning curves: the healthy one (nothing replaced), cached in the data folder.

The healthy run is the same training as level 3 with the project's own code; it is computed
once (a minute on a busy machine) and kept in `exercises/healthy-cartpole.json`, keyed by the
dqn sources and the torch version, so a changed agent gets a fresh curve.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any


def _key() -> str:
    import torch

    import dqn

    digest = hashlib.sha256(torch.__version__.encode())
    for path in sorted(Path(dqn.__file__).parent.glob("*.py")):
        digest.update(path.read_bytes())
    from palace.workshop import cartpole

    digest.update(Path(cartpole.__file__).read_bytes())
    return digest.hexdigest()[:16]


def healthy_path() -> Path:
    from palace.workshop.files import exercises_dir

    return exercises_dir() / "healthy-cartpole.json"


def cached_healthy() -> dict[str, Any] | None:
    from palace.workshop.files import _regular_or_missing

    path = healthy_path()
    try:
        if not _regular_or_missing(path):
            return None
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):  # a damaged cache is only recomputed
        return None
    if not isinstance(data, dict) or data.get("key") != _key() or not isinstance(data.get("evals"), list):
        return None
    return data


def healthy_curve(exercise: Any, on_event: Callable[[dict[str, Any]], None] | None = None) -> dict[str, Any] | None:
    """The healthy curve: from the cache, else trained now (in a child process) and cached."""
    from palace.workshop.files import write_file
    from palace.workshop.runner import run_check

    cached = cached_healthy()
    if cached is not None:
        return cached
    report = run_check(exercise, "-", (3,), on_event=on_event)
    if not report.curves:
        return None
    curve = {**report.curves[0], "key": _key()}
    write_file(healthy_path(), json.dumps(curve) + "\n")
    return curve


def curve_lines(curve: dict[str, Any]) -> tuple[list[float], list[float]]:
    points = [(float(x), float(y)) for x, y in curve.get("evals", [])]
    return [p[0] for p in points], [p[1] for p in points]


def save_png(path: Path, yours: dict[str, Any], healthy: dict[str, Any] | None, title: str) -> Path:
    """Both curves in one PNG (matplotlib, no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(figsize=(7, 3.5), dpi=100)
    for curve, label, style in ((healthy, "healthy (the project's code)", "--"), (yours, "yours", "-")):
        if curve:
            x, y = curve_lines(curve)
            axes.plot(x, y, style, marker="o", label=label)
    axes.axhline(yours.get("target", 150.0), color="grey", linewidth=0.8)
    axes.set_xlabel("agent steps")
    axes.set_ylabel("greedy return")
    axes.set_title(title)
    axes.legend()
    figure.tight_layout()
    import io

    buffer = io.BytesIO()
    figure.savefig(buffer, format="png")
    plt.close(figure)
    write_file_bytes(path, buffer.getvalue())
    return path


def write_file_bytes(path: Path, data: bytes) -> None:
    import os
    import tempfile

    from palace.workshop.files import _regular_or_missing

    _regular_or_missing(path)
    fd, temp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
        os.replace(temp, path)
    except BaseException:
        Path(temp).unlink(missing_ok=True)
        raise
