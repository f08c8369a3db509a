"""Workshop progress in `palace export` / `palace import` (palace/review/transfer.py calls these).

The backup's `workshop_progress` is a list of one object per exercise, the columns of the
`workshop_progress` table (palace/workshop/progress.py). An import checks every value first
(a malformed entry is one error naming the file, the entry and the field; nothing is written)
and then merges, so importing the same file twice changes nothing:

- an exercise this database has no row for gets the backup's row;
- one it has keeps its own status and levels (they describe the file in this data folder),
  and takes the larger count of checks, failures and hints seen, the earlier first check and
  the earlier pass (with its time to pass): a pass, once made anywhere, is kept.
"""

from __future__ import annotations

import json
import math
import re
import sqlite3
from typing import Any

from palace.errors import PalaceError
from palace.workshop.progress import COLUMNS, STATUSES

KEY = "workshop_progress"
EARLIEST, LATEST = 0.0, 7_258_118_400.0  # Unix seconds: 1970 to 2200-01-01
MAX_COUNT = 2**31 - 1
_ID = re.compile(r"[a-z0-9][a-z0-9-]{0,79}")


def export_rows(conn: sqlite3.Connection) -> list[dict[str, Any]]:
    """Every exercise's progress, as plain JSON objects in id order."""
    try:
        rows = conn.execute(f"SELECT exercise_id, {', '.join(COLUMNS)} FROM workshop_progress "
                            "ORDER BY exercise_id").fetchall()
    except sqlite3.OperationalError:  # a database from before schema 3 (read-only): none
        return []
    entries = []
    for row in rows:
        entry = dict(zip(("exercise_id", *COLUMNS), tuple(row), strict=True))
        try:
            entry["levels"] = json.loads(entry["levels"] or "[]")
        except (TypeError, json.JSONDecodeError):
            entry["levels"] = []
        entries.append(entry)
    return entries


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _count(where: str, value: Any) -> int:
    if value is None:
        return 0
    if not isinstance(value, int) or isinstance(value, bool) or not 0 <= value <= MAX_COUNT:
        raise PalaceError(f"{where}: expected a whole number 0–{MAX_COUNT}, got {_short(value)}")
    return value


def _seconds(where: str, value: Any, low: float, high: float) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or \
            (isinstance(value, int) and abs(value) > 10**15):
        raise PalaceError(f"{where}: expected a number of seconds, got {_short(value)}")
    if not math.isfinite(value) or not low <= value <= high:
        raise PalaceError(f"{where}: {_short(value)} must be a finite number in {low:g}..{high:g}")
    return float(value)


def validated_rows(name: str, raw: Any) -> list[tuple[Any, ...]]:
    """The backup's entries as table rows (exercise_id first, then COLUMNS); PalaceError names
    the first bad value as 'FILE: workshop_progress[i].field: …'."""
    if raw is None:
        return []  # a backup written before the Workshop kept its progress there
    if not isinstance(raw, list):
        raise PalaceError(f"{name}: {KEY}: expected a list of exercises, got {_short(raw)}")
    rows: list[tuple[Any, ...]] = []
    seen: set[str] = set()
    for i, item in enumerate(raw):
        w = f"{name}: {KEY}[{i}]"
        if not isinstance(item, dict):
            raise PalaceError(f"{w}: expected an object, got {_short(item)}")
        unknown = sorted(set(item) - {"exercise_id", *COLUMNS})
        if unknown:
            raise PalaceError(f"{w}: unknown field {unknown[0]!r}")
        exercise_id = item.get("exercise_id")
        if not isinstance(exercise_id, str) or not _ID.fullmatch(exercise_id):
            raise PalaceError(f"{w}.exercise_id: {_short(exercise_id)} is not an exercise id")
        if exercise_id in seen:
            raise PalaceError(f"{w}.exercise_id: {exercise_id!r} is listed twice")
        seen.add(exercise_id)
        status = item.get("status", "new")
        if status not in STATUSES:
            raise PalaceError(f"{w}.status: expected one of {', '.join(STATUSES)}, got {_short(status)}")
        levels = item.get("levels", [])
        if not isinstance(levels, list) or not all(
                isinstance(n, int) and not isinstance(n, bool) and 1 <= n <= 3 for n in levels):
            raise PalaceError(f"{w}.levels: expected a list of levels 1–3, got {_short(levels)}")
        first = _seconds(f"{w}.first_check", item.get("first_check"), EARLIEST, LATEST)
        passed = _seconds(f"{w}.passed_at", item.get("passed_at"), EARLIEST, LATEST)
        to_pass = _seconds(f"{w}.seconds_to_pass", item.get("seconds_to_pass"), 0.0, LATEST - EARLIEST)
        if passed is not None and first is not None and passed < first:
            raise PalaceError(f"{w}.passed_at: before its first_check")
        rows.append((exercise_id, status, _count(f"{w}.attempts", item.get("attempts")),
                     _count(f"{w}.failures", item.get("failures")), first, passed, to_pass,
                     json.dumps(sorted(set(levels))), _count(f"{w}.hints_shown", item.get("hints_shown"))))
    return rows


def merge_rows(conn: sqlite3.Connection, rows: list[tuple[Any, ...]]) -> int:
    """Merge validated rows inside the caller's transaction; returns the exercises changed."""
    before = conn.total_changes
    # excluded.* is the backup's row; the WHERE keeps a merge that changes nothing from
    # counting (or writing) anything.
    conn.executemany(
        f"INSERT INTO workshop_progress (exercise_id, {', '.join(COLUMNS)}) "
        f"VALUES (?{', ?' * len(COLUMNS)}) ON CONFLICT (exercise_id) DO UPDATE SET "
        "attempts = max(attempts, excluded.attempts), "
        "failures = max(failures, excluded.failures), "
        "hints_shown = max(hints_shown, excluded.hints_shown), "
        "first_check = coalesce(min(first_check, excluded.first_check), first_check, excluded.first_check), "
        "seconds_to_pass = CASE WHEN excluded.passed_at IS NOT NULL AND (passed_at IS NULL OR "
        "excluded.passed_at < passed_at) THEN excluded.seconds_to_pass ELSE seconds_to_pass END, "
        "passed_at = coalesce(min(passed_at, excluded.passed_at), passed_at, excluded.passed_at) "
        "WHERE excluded.attempts > attempts OR excluded.failures > failures "
        "OR excluded.hints_shown > hints_shown "
        "OR (excluded.first_check IS NOT NULL AND (first_check IS NULL OR excluded.first_check < first_check)) "
        "OR (excluded.passed_at IS NOT NULL AND (passed_at IS NULL OR excluded.passed_at < passed_at))",
        rows)
    return conn.total_changes - before
