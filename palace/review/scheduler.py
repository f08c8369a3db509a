"""FSRS scheduling over the review database: rate a prompt, undo a rating, find leeches.

The `fsrs` package does the maths (stability, difficulty, learning and relearning steps); this
module only keeps its Card for each prompt id in SQLite and writes each rating, with the state
it replaced, in one transaction.
"""

from __future__ import annotations

import json
import sqlite3
from dataclasses import dataclass
from datetime import UTC, datetime, timedelta

from fsrs import Card, Rating, Scheduler, State

from palace.errors import PalaceError
from palace.review.store import get_setting, set_setting, transaction

LEECH_LAPSES = 8  # this many lapses (Again on a learned prompt) flags the story as not working
DEFAULT_RETENTION = 0.9
DEFAULT_NEW_LIMIT = 15
RATING_NAMES = {1: "Again", 2: "Hard", 3: "Good", 4: "Easy"}


def now_utc() -> datetime:
    return datetime.now(UTC)


def to_text(moment: datetime) -> str:
    """UTC ISO text with a fixed width, so SQL can compare and sort timestamps as text."""
    return moment.astimezone(UTC).strftime("%Y-%m-%dT%H:%M:%S.%fZ")


def from_text(text: str) -> datetime:
    return datetime.fromisoformat(text.replace("Z", "+00:00")).astimezone(UTC)


def desired_retention(conn: sqlite3.Connection) -> float:
    # A stored value out of range or not a number (written by hand, or by an import from
    # before imports were checked) means the default: `palace review` must still open.
    try:
        value = float(get_setting(conn, "desired_retention", str(DEFAULT_RETENTION)))
    except ValueError:
        return DEFAULT_RETENTION
    return value if 0.7 <= value <= 0.99 else DEFAULT_RETENTION


def set_desired_retention(conn: sqlite3.Connection, value: float) -> None:
    if not 0.7 <= value <= 0.99:
        raise PalaceError(f"desired retention {value}: choose between 0.70 and 0.99")
    set_setting(conn, "desired_retention", repr(float(value)))


def new_limit(conn: sqlite3.Connection) -> int:
    try:  # as desired_retention: a bad stored value means the default
        value = int(get_setting(conn, "new_limit", str(DEFAULT_NEW_LIMIT)))
    except ValueError:
        return DEFAULT_NEW_LIMIT
    return value if 0 <= value <= 1000 else DEFAULT_NEW_LIMIT


def set_new_limit(conn: sqlite3.Connection, value: int) -> None:
    if not 0 <= value <= 1000:
        raise PalaceError(f"new-prompt limit {value}: choose between 0 and 1000")
    set_setting(conn, "new_limit", str(int(value)))


def make_scheduler(conn: sqlite3.Connection, *, fuzz: bool = True) -> Scheduler:
    return Scheduler(desired_retention=desired_retention(conn), enable_fuzzing=fuzz)


@dataclass(frozen=True)
class PromptState:
    """What the database knows about one prompt: its fsrs Card plus our counters."""

    prompt_id: str
    card: Card
    reps: int
    lapses: int
    first_review: datetime

    def to_json(self) -> str:
        return json.dumps({"card": self.card.to_dict(), "reps": self.reps, "lapses": self.lapses,
                           "first_review": to_text(self.first_review),
                           "stability": self.card.stability})


def _card_from_row(row: sqlite3.Row) -> Card:
    return Card(card_id=1, state=State(row["state"]), step=row["step"],
                stability=row["stability"], difficulty=row["difficulty"],
                due=from_text(row["due"]),
                last_review=from_text(row["last_review"]) if row["last_review"] else None)


def load_state(conn: sqlite3.Connection, prompt_id: str) -> PromptState | None:
    row = conn.execute("SELECT * FROM prompt_state WHERE prompt_id = ?", (prompt_id,)).fetchone()
    if row is None:
        return None
    return PromptState(prompt_id, _card_from_row(row), row["reps"], row["lapses"],
                       from_text(row["first_review"]))


def _write_state(conn: sqlite3.Connection, state: PromptState) -> None:
    card = state.card
    conn.execute(
        "INSERT INTO prompt_state (prompt_id, state, step, stability, difficulty, due, "
        "last_review, reps, lapses, first_review) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?) "
        "ON CONFLICT (prompt_id) DO UPDATE SET state = excluded.state, step = excluded.step, "
        "stability = excluded.stability, difficulty = excluded.difficulty, due = excluded.due, "
        "last_review = excluded.last_review, reps = excluded.reps, lapses = excluded.lapses, "
        "first_review = excluded.first_review",
        (state.prompt_id, int(card.state), card.step, card.stability, card.difficulty,
         to_text(card.due), to_text(card.last_review) if card.last_review else None,
         state.reps, state.lapses, to_text(state.first_review)))


def _state_from_json(prompt_id: str, text: str) -> PromptState:
    data = json.loads(text)
    return PromptState(prompt_id, Card.from_dict(data["card"]), int(data["reps"]),
                       int(data["lapses"]), from_text(data["first_review"]))


@dataclass(frozen=True)
class RatingResult:
    review_id: int
    prompt_id: str
    rating: int
    due: datetime
    state: PromptState
    leech: bool


def rate(
    conn: sqlite3.Connection,
    scheduler: Scheduler,
    prompt_id: str,
    rating: int,
    *,
    answer: str = "",
    verdict: str = "",
    duration_ms: int | None = None,
    when: datetime | None = None,
) -> RatingResult:
    """Schedule `prompt_id` with `rating` (1–4) and commit it, with the state it replaces.

    Returns only after COMMIT: a kill afterwards cannot lose this rating.
    """
    if rating not in RATING_NAMES:
        raise ValueError(f"rating must be 1–4, not {rating!r}")
    when = now_utc() if when is None else when.astimezone(UTC)
    with transaction(conn):
        before = load_state(conn, prompt_id)
        card = before.card if before else Card(card_id=1, due=when)
        new_card, _log = scheduler.review_card(card, Rating(rating), review_datetime=when,
                                               review_duration=duration_ms)
        lapse = before is not None and card.state == State.Review and rating == 1
        after = PromptState(prompt_id, new_card, (before.reps if before else 0) + 1,
                            (before.lapses if before else 0) + int(lapse),
                            before.first_review if before else when)
        _write_state(conn, after)
        cursor = conn.execute(
            "INSERT INTO reviews (prompt_id, reviewed_at, rating, answer, verdict, duration_ms, "
            "prior_state, stability_before) VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
            (prompt_id, to_text(when), rating, answer[:2000], verdict, duration_ms,
             before.to_json() if before else None, card.stability if before else None))
    return RatingResult(int(cursor.lastrowid or 0), prompt_id, rating, new_card.due, after,
                        after.lapses >= LEECH_LAPSES)


def undo(conn: sqlite3.Connection, review_id: int) -> str | None:
    """Remove one review and put back the prompt's state from before it; returns the prompt id.

    Only the latest review of a prompt can be undone (a later one was scheduled from it).
    """
    with transaction(conn):
        row = conn.execute("SELECT prompt_id, reviewed_at, prior_state FROM reviews WHERE id = ?",
                           (review_id,)).fetchone()
        if row is None:
            return None
        later = conn.execute("SELECT 1 FROM reviews WHERE prompt_id = ? AND reviewed_at > ?",
                             (row["prompt_id"], row["reviewed_at"])).fetchone()
        if later is not None:
            raise PalaceError(f"{row['prompt_id']}: only its latest rating can be undone")
        conn.execute("DELETE FROM reviews WHERE id = ?", (review_id,))
        if row["prior_state"] is None:
            conn.execute("DELETE FROM prompt_state WHERE prompt_id = ?", (row["prompt_id"],))
        else:
            _write_state(conn, _state_from_json(row["prompt_id"], row["prior_state"]))
    return str(row["prompt_id"])


def preview(conn: sqlite3.Connection, scheduler: Scheduler, prompt_id: str,
            when: datetime | None = None) -> dict[int, timedelta]:
    """The next interval each rating 1–4 would give `prompt_id` now, as Anki shows them above
    its buttons. Computed by the same fsrs parameters without fuzz (the committed rating adds
    fsrs's small random fuzz to intervals of days, as Anki does)."""
    when = now_utc() if when is None else when.astimezone(UTC)
    state = load_state(conn, prompt_id)
    card = state.card if state else Card(card_id=1, due=when)
    plain = Scheduler(parameters=scheduler.parameters,
                      desired_retention=scheduler.desired_retention,
                      learning_steps=scheduler.learning_steps,
                      relearning_steps=scheduler.relearning_steps,
                      maximum_interval=scheduler.maximum_interval, enable_fuzzing=False)
    out = {}
    for rating in RATING_NAMES:
        new_card, _log = plain.review_card(card, Rating(rating), review_datetime=when)
        out[rating] = new_card.due - when
    return out


def format_interval(interval: timedelta) -> str:
    """'<1m', '10m', '5h', '3d', '2.1mo', '1.4y': Anki's short interval labels."""
    seconds = interval.total_seconds()
    if seconds < 60:
        return "<1m"
    if seconds < 3600:
        return f"{round(seconds / 60)}m"
    if seconds < 86400:
        return f"{round(seconds / 3600)}h"
    days = seconds / 86400
    if days < 30:
        return f"{round(days)}d"
    if days < 365:
        return f"{days / 30:.1f}mo".replace(".0mo", "mo")
    return f"{days / 365:.1f}y".replace(".0y", "y")


def leeches(conn: sqlite3.Connection) -> list[tuple[str, int]]:
    """(prompt id, lapses) of every leech, worst first."""
    rows = conn.execute("SELECT prompt_id, lapses FROM prompt_state WHERE lapses >= ? "
                        "ORDER BY lapses DESC, prompt_id", (LEECH_LAPSES,)).fetchall()
    return [(r[0], r[1]) for r in rows]


def overridden_answers(conn: sqlite3.Connection) -> list[tuple[str, str, int, str]]:
    """(prompt id, answer, times, last review) of every answer the learner marked right with
    "I was right" (verdict 'overridden'), most often first: what a prompt should learn."""
    rows = conn.execute(
        "SELECT prompt_id, answer, count(*), max(reviewed_at) FROM reviews "
        "WHERE verdict = 'overridden' GROUP BY prompt_id, answer "
        "ORDER BY count(*) DESC, prompt_id, answer").fetchall()
    return [(r[0], r[1], int(r[2]), r[3]) for r in rows]
