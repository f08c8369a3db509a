"""Per-room progress for the palace map: due now, new, mastery. One query; no torch."""

from __future__ import annotations

import sqlite3
from dataclasses import dataclass
from typing import Any

from palace.review import scheduler as sched
from palace.review import store
from palace.review.session import LEARN_AHEAD
from palace.review.stats import retrievability


@dataclass(frozen=True)
class RoomProgress:
    due: int  # prompts due now (or within the learning-step look-ahead)
    new: int  # prompts never reviewed
    mastery: float | None  # mean recall probability over the room's prompts; None = not started


def room_progress(palace: Any, conn: sqlite3.Connection | None = None) -> dict[str, RoomProgress]:
    """Progress of every room, keyed by room id (raises PalaceError for a broken database)."""
    own = conn is None
    conn = store.connect() if conn is None else conn
    try:
        now = sched.now_utc()
        horizon = sched.to_text(now + LEARN_AHEAD)
        scheduler = sched.make_scheduler(conn)
        rows = {r[0]: r for r in conn.execute(
            "SELECT prompt_id, due, state, stability, last_review FROM prompt_state")}
    finally:
        if own:
            conn.close()
    result: dict[str, RoomProgress] = {}
    for room in palace.rooms:
        due = new = seen = 0
        recall = 0.0
        total = 0
        for card in room.cards:
            for prompt in card.prompts:
                total += 1
                row = rows.get(prompt.id)
                if row is None:
                    new += 1
                    continue
                seen += 1
                due += row[1] <= horizon
                recall += retrievability(scheduler, (row[2], row[3], row[4]), now)
        result[room.id] = RoomProgress(due, new, recall / total if seen else None)
    return result


def leech_ids() -> dict[str, int]:
    """Every leech: prompt id → lapses (for the card screen's 'rewrite this story' nudge)."""
    conn = store.connect()
    try:
        return dict(sched.leeches(conn))
    finally:
        conn.close()
