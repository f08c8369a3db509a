"""Workshop progress, in the review database (table `workshop_progress`): attempts, passes, times.

One row per exercise: `attempts`, `failures`, `first_check` and `passed_at` (Unix seconds),
`seconds_to_pass`, `status` ("new", "failing" or "passing"), the `levels` that passed at the
last check and `hints_shown`. Every change is one `BEGIN IMMEDIATE` transaction (store.py).
Readers get the same plain dict per exercise as before, so the screen and the commands do not
care where it is kept.

A pass counts toward its card's mastery (`passed_by_card`, read by palace/review/stats.py): a
card with exercises is *mastered* only when its prompts are recalled and every one of its
exercises has passed at least once (a reset does not take a pass back: it only makes the file
the starting one again).

Progress was kept in `exercises/progress.json` before the database held it: on the first
opening that file is copied in once (and left where it is, unchanged); a damaged one is
reported with its path and nothing is recorded until it is moved aside.
"""

from __future__ import annotations

import json
import sqlite3
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from palace.errors import PalaceError

STATUSES = ("new", "failing", "passing")
COLUMNS = ("status", "attempts", "failures", "first_check", "passed_at", "seconds_to_pass",
           "levels", "hints_shown")
IMPORTED_SETTING = "workshop_progress_json_imported"


def legacy_path() -> Path:
    """Where progress was kept before the review database held it."""
    from palace.workshop.files import exercises_dir

    return exercises_dir(create=False) / "progress.json"


@contextmanager
def _opened(conn: sqlite3.Connection | None) -> Iterator[sqlite3.Connection]:
    from palace.review import store

    own = conn is None
    conn = store.connect() if conn is None else conn
    try:
        _import_legacy(conn)
        yield conn
    finally:
        if own:
            conn.close()


def _read_legacy(path: Path) -> dict[str, dict[str, Any]]:
    from palace.workshop.files import _regular_or_missing

    if not _regular_or_missing(path) or not path.exists():
        return {}
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise PalaceError(f"{path}: damaged workshop progress ({str(exc).splitlines()[0]}); "
                          "move it aside to start afresh") from None
    if not isinstance(data, dict) or not all(isinstance(v, dict) for v in data.values()):
        raise PalaceError(f"{path}: damaged workshop progress (not an object of exercises)")
    return data


def _import_legacy(conn: sqlite3.Connection) -> None:
    """Copy exercises/progress.json into the database once (the file stays as it was)."""
    from palace.review import store

    if getattr(conn, "read_only", False):
        return
    if store.get_setting(conn, IMPORTED_SETTING, ""):
        return
    path = legacy_path()
    entries = _read_legacy(path)
    with store.transaction(conn):
        for exercise_id, entry in entries.items():
            row = _row(entry)
            conn.execute(
                f"INSERT OR IGNORE INTO workshop_progress (exercise_id, {', '.join(COLUMNS)}) "
                f"VALUES (?{', ?' * len(COLUMNS)})", (str(exercise_id), *row))
        conn.execute("INSERT INTO settings (key, value) VALUES (?, ?) ON CONFLICT (key) DO "
                     "UPDATE SET value = excluded.value", (IMPORTED_SETTING, str(path)))


def _number(value: Any, kind: type = float) -> Any:
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    return kind(value)


def _row(entry: dict[str, Any]) -> tuple[Any, ...]:
    """A JSON entry (or a dict read back) as the table's columns; odd values become defaults."""
    status = entry.get("status", "new")
    levels = entry.get("levels", [])
    if not isinstance(levels, list) or not all(isinstance(n, int) for n in levels):
        levels = []
    return (status if status in STATUSES else "new", _number(entry.get("attempts"), int) or 0,
            _number(entry.get("failures"), int) or 0, _number(entry.get("first_check")),
            _number(entry.get("passed_at")), _number(entry.get("seconds_to_pass")),
            json.dumps(sorted(levels)), _number(entry.get("hints_shown"), int) or 0)


def _entry(row: sqlite3.Row | tuple) -> dict[str, Any]:
    values = dict(zip(COLUMNS, tuple(row)[1:], strict=True))
    try:
        values["levels"] = json.loads(values["levels"])
    except (TypeError, json.JSONDecodeError):
        values["levels"] = []
    return {k: v for k, v in values.items() if v is not None}


def load_progress(conn: sqlite3.Connection | None = None) -> dict[str, dict[str, Any]]:
    """Every exercise with progress: id → {status, attempts, failures, passed_at, …}."""
    with _opened(conn) as db:
        rows = db.execute(f"SELECT exercise_id, {', '.join(COLUMNS)} FROM workshop_progress").fetchall()
    return {row[0]: _entry(row) for row in rows}


def status(progress: dict[str, dict[str, Any]], exercise_id: str) -> str:
    value = progress.get(exercise_id, {}).get("status", "new")
    return value if value in STATUSES else "new"


def ever_passed(progress: dict[str, dict[str, Any]], exercise_id: str) -> bool:
    return progress.get(exercise_id, {}).get("passed_at") is not None


def _update(exercise_id: str, change: Any, conn: sqlite3.Connection | None) -> dict[str, Any]:
    """Read one entry, change it (a function of the dict) and write it back, in one transaction."""
    from palace.review import store

    with _opened(conn) as db, store.transaction(db):
        row = db.execute(f"SELECT exercise_id, {', '.join(COLUMNS)} FROM workshop_progress "
                         "WHERE exercise_id = ?", (exercise_id,)).fetchone()
        entry = _entry(row) if row is not None else {}
        change(entry)
        db.execute(
            f"INSERT INTO workshop_progress (exercise_id, {', '.join(COLUMNS)}) "
            f"VALUES (?{', ?' * len(COLUMNS)}) ON CONFLICT (exercise_id) DO UPDATE SET "
            + ", ".join(f"{c} = excluded.{c}" for c in COLUMNS), (exercise_id, *_row(entry)))
    return entry


def record_check(exercise_id: str, passed: bool, levels_passed: list[int],
                 now: float | None = None, conn: sqlite3.Connection | None = None) -> dict[str, Any]:
    """Count one check of the whole exercise; returns its updated entry."""
    now = time.time() if now is None else now

    def change(entry: dict[str, Any]) -> None:
        entry["attempts"] = int(entry.get("attempts", 0)) + 1
        entry.setdefault("first_check", now)
        entry["levels"] = sorted(levels_passed)
        entry["status"] = "passing" if passed else "failing"
        if passed and entry.get("passed_at") is None:
            entry["passed_at"] = now
            entry["seconds_to_pass"] = round(now - float(entry["first_check"]), 1)
        if not passed:
            entry["failures"] = int(entry.get("failures", 0)) + 1

    return _update(exercise_id, change, conn)


def mark_reset(exercise_id: str, conn: sqlite3.Connection | None = None) -> None:
    """After a reset the file is the starting one again: its status is 'new' (passes are kept)."""
    def change(entry: dict[str, Any]) -> None:
        entry["status"], entry["levels"] = "new", []

    with _opened(conn) as db:
        known = db.execute("SELECT 1 FROM workshop_progress WHERE exercise_id = ?",
                           (exercise_id,)).fetchone()
        if known:
            _update(exercise_id, change, db)


def next_hint(exercise_id: str, count: int, conn: sqlite3.Connection | None = None) -> int:
    """The number (1-based) of the next hint to show, remembered; the last one repeats."""
    shown: list[int] = []

    def change(entry: dict[str, Any]) -> None:
        entry["hints_shown"] = min(int(entry.get("hints_shown", 0)) + 1, count)
        shown.append(entry["hints_shown"])

    _update(exercise_id, change, conn)
    return shown[0]


def passed_ids(conn: sqlite3.Connection) -> set[str]:
    """Exercises that have passed at least once (what counts toward mastery)."""
    try:
        rows = conn.execute("SELECT exercise_id FROM workshop_progress WHERE passed_at IS NOT NULL")
        return {row[0] for row in rows}
    except sqlite3.OperationalError:  # a read-only database of an older schema: none yet
        return set()


def exercises_of(palace: Any) -> list[Any]:
    """The exercises of a palace's own content folder ([] for a palace built in memory, one
    without exercises, or broken ones: `palace check` names the problem; stats still show the
    reviews)."""
    from palace.workshop.model import load_exercises, workshop_root

    if not getattr(palace, "root", ""):
        return []
    root = workshop_root(Path(palace.root))
    if not any(root.glob("*.toml")):
        return []
    try:
        return load_exercises(root)
    except PalaceError:
        return []


def passed_by_card(palace: Any, conn: sqlite3.Connection) -> dict[str, tuple[int, int]]:
    """card id → (exercises passed at least once, exercises) for every card with exercises."""
    passed = passed_ids(conn)
    result: dict[str, tuple[int, int]] = {}
    for exercise in exercises_of(palace):
        done, total = result.get(exercise.card, (0, 0))
        result[exercise.card] = (done + (exercise.id in passed), total + 1)
    return result


def passed_by_room(palace: Any, conn: sqlite3.Connection) -> dict[str, tuple[int, int]]:
    """room id → (exercises passed at least once, exercises) for every room with exercises."""
    passed = passed_ids(conn)
    result: dict[str, tuple[int, int]] = {}
    for exercise in exercises_of(palace):
        done, total = result.get(exercise.room, (0, 0))
        result[exercise.room] = (done + (exercise.id in passed), total + 1)
    return result


def workshop_counts(palace: Any) -> tuple[dict[str, tuple[int, int]], dict[str, tuple[int, int]]]:
    """(passed_by_room, passed_by_card) from one connection, for the map and the room screens."""
    from palace.review import store

    conn = store.connect()
    try:
        return passed_by_room(palace, conn), passed_by_card(palace, conn)
    finally:
        conn.close()


def workshop_mark(counts: tuple[int, int] | None, short: bool = False) -> str:
    """'workshop 2/5' ('⚒ 2/5' when short), ✓ after it once all have passed; '' without any."""
    if not counts or not counts[1]:
        return ""
    done, total = counts
    text = f"{'⚒' if short else 'workshop'} {done}/{total}"
    return text + (" ✓" if done == total else "")
