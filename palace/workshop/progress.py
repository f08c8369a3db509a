"""Workshop progress, in the data folder (`exercises/progress.json`): attempts, passes, times.

One small JSON object per exercise: `attempts`, `failures`, `first_check` and `passed_at`
(Unix seconds), `seconds_to_pass`, `status` ("failing" or "passing", absent = "new") and the
`levels` that passed at the last check. Written atomically; a damaged file is reported with its
path and left as it is (nothing is recorded over it).
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from palace.errors import PalaceError

STATUSES = ("new", "failing", "passing")


def progress_path() -> Path:
    from palace.workshop.files import exercises_dir

    return exercises_dir() / "progress.json"


def load_progress() -> dict[str, dict[str, Any]]:
    from palace.workshop.files import _regular_or_missing

    path = progress_path()
    if not _regular_or_missing(path):
        return {}
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise PalaceError(f"{path}: damaged workshop progress ({str(exc).splitlines()[0]}); "
                          "move it aside to start afresh") from None
    if not isinstance(data, dict) or not all(isinstance(v, dict) for v in data.values()):
        raise PalaceError(f"{path}: damaged workshop progress (not an object of exercises)")
    return data


def status(progress: dict[str, dict[str, Any]], exercise_id: str) -> str:
    value = progress.get(exercise_id, {}).get("status", "new")
    return value if value in STATUSES else "new"


def ever_passed(progress: dict[str, dict[str, Any]], exercise_id: str) -> bool:
    return progress.get(exercise_id, {}).get("passed_at") is not None


def record_check(exercise_id: str, passed: bool, levels_passed: list[int],
                 now: float | None = None) -> dict[str, Any]:
    """Count one check of the whole exercise; returns its updated entry."""
    from palace.workshop.files import write_file

    now = time.time() if now is None else now
    progress = load_progress()
    entry = dict(progress.get(exercise_id, {}))
    entry["attempts"] = int(entry.get("attempts", 0)) + 1
    entry.setdefault("first_check", now)
    entry["levels"] = sorted(levels_passed)
    entry["status"] = "passing" if passed else "failing"
    if passed and entry.get("passed_at") is None:
        entry["passed_at"] = now
        entry["seconds_to_pass"] = round(now - float(entry["first_check"]), 1)
    if not passed:
        entry["failures"] = int(entry.get("failures", 0)) + 1
    progress[exercise_id] = entry
    write_file(progress_path(), json.dumps(progress, indent=1, sort_keys=True) + "\n")
    return entry


def mark_reset(exercise_id: str) -> None:
    """After a reset the file is the starting one again: its status is 'new' (passes are kept)."""
    from palace.workshop.files import write_file

    progress = load_progress()
    if exercise_id in progress:
        progress[exercise_id] = {**progress[exercise_id], "status": "new", "levels": []}
        write_file(progress_path(), json.dumps(progress, indent=1, sort_keys=True) + "\n")


def next_hint(exercise_id: str, count: int) -> int:
    """The number (1-based) of the next hint to show, remembered; the last one repeats."""
    from palace.workshop.files import write_file

    progress = load_progress()
    entry = dict(progress.get(exercise_id, {}))
    shown = min(int(entry.get("hints_shown", 0)) + 1, count)
    entry["hints_shown"] = shown
    progress[exercise_id] = entry
    write_file(progress_path(), json.dumps(progress, indent=1, sort_keys=True) + "\n")
    return shown
