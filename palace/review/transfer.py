"""Review history in and out: a JSON backup that round-trips, and the palace as an Anki deck."""

from __future__ import annotations

import json
import os
import sqlite3
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from palace.errors import PalaceError
from palace.review import scheduler as sched
from palace.review.store import transaction

FORMAT = "dqn-palace-reviews"
FORMAT_VERSION = 1
_STATE_COLUMNS = ("prompt_id", "state", "step", "stability", "difficulty", "due", "last_review",
                  "reps", "lapses", "first_review")
_REVIEW_COLUMNS = ("prompt_id", "reviewed_at", "rating", "answer", "verdict", "duration_ms",
                   "prior_state", "stability_before")


def _atomic_write(path: Path, data: bytes) -> None:
    """Write next to `path`, then rename: an existing file is replaced whole or not at all."""
    path = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent or ".")
    except OSError as exc:
        raise PalaceError(f"{path}: cannot write here ({exc.strerror})") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def export_json(conn: sqlite3.Connection, path: str | os.PathLike[str]) -> tuple[int, int]:
    """Write every prompt state, review and setting to `path`; returns (prompts, reviews)."""
    states = [dict(zip(_STATE_COLUMNS, row, strict=True)) for row in conn.execute(
        f"SELECT {', '.join(_STATE_COLUMNS)} FROM prompt_state ORDER BY prompt_id")]
    reviews = [dict(zip(_REVIEW_COLUMNS, row, strict=True)) for row in conn.execute(
        f"SELECT {', '.join(_REVIEW_COLUMNS)} FROM reviews ORDER BY reviewed_at, id")]
    settings = dict(conn.execute("SELECT key, value FROM settings").fetchall())
    document = {"format": FORMAT, "version": FORMAT_VERSION,
                "exported_at": sched.to_text(sched.now_utc()),
                "settings": settings, "prompt_states": states, "reviews": reviews}
    _atomic_write(Path(path), json.dumps(document, indent=1, ensure_ascii=False).encode())
    return len(states), len(reviews)


@dataclass(frozen=True)
class ImportResult:
    reviews_added: int
    reviews_known: int
    states_updated: int


def _check(where: str, value: Any, kind: type | tuple[type, ...], optional: bool = False) -> Any:
    if value is None and optional:
        return None
    if not isinstance(value, kind) or isinstance(value, bool):
        raise PalaceError(f"{where}: expected {getattr(kind, '__name__', kind)}, got {value!r:.40}")
    return value


def _timestamp(where: str, value: Any, optional: bool = False) -> str | None:
    if value is None and optional:
        return None
    _check(where, value, str)
    try:
        return sched.to_text(sched.from_text(value))
    except ValueError:
        raise PalaceError(f"{where}: not a timestamp: {value!r:.40}") from None


def _validated(path: Path, document: Any) -> tuple[list[tuple], list[tuple]]:
    name = str(path)
    if not isinstance(document, dict) or document.get("format") != FORMAT:
        raise PalaceError(f"{name}: not a DQN Palace review export (no \"format\": \"{FORMAT}\")")
    if document.get("version") != FORMAT_VERSION:
        raise PalaceError(f"{name}: export version {document.get('version')!r}; this palace reads "
                          f"version {FORMAT_VERSION}")
    states, reviews = [], []
    for i, item in enumerate(_check(f"{name}: prompt_states", document.get("prompt_states"), list)):
        w = f"{name}: prompt_states[{i}]"
        _check(w, item, dict)
        state = _check(f"{w}.state", item.get("state"), int)
        if state not in (1, 2, 3):
            raise PalaceError(f"{w}.state: expected 1, 2 or 3, got {state}")
        states.append((
            _check(f"{w}.prompt_id", item.get("prompt_id"), str), state,
            _check(f"{w}.step", item.get("step"), int, optional=True),
            _check(f"{w}.stability", item.get("stability"), (int, float), optional=True),
            _check(f"{w}.difficulty", item.get("difficulty"), (int, float), optional=True),
            _timestamp(f"{w}.due", item.get("due")),
            _timestamp(f"{w}.last_review", item.get("last_review"), optional=True),
            _check(f"{w}.reps", item.get("reps", 0), int),
            _check(f"{w}.lapses", item.get("lapses", 0), int),
            _timestamp(f"{w}.first_review", item.get("first_review"))))
    for i, item in enumerate(_check(f"{name}: reviews", document.get("reviews"), list)):
        w = f"{name}: reviews[{i}]"
        _check(w, item, dict)
        rating = _check(f"{w}.rating", item.get("rating"), int)
        if rating not in sched.RATING_NAMES:
            raise PalaceError(f"{w}.rating: expected 1–4, got {rating}")
        reviews.append((
            _check(f"{w}.prompt_id", item.get("prompt_id"), str),
            _timestamp(f"{w}.reviewed_at", item.get("reviewed_at")), rating,
            _check(f"{w}.answer", item.get("answer", ""), str),
            _check(f"{w}.verdict", item.get("verdict", ""), str),
            _check(f"{w}.duration_ms", item.get("duration_ms"), int, optional=True),
            _check(f"{w}.prior_state", item.get("prior_state"), str, optional=True),
            _check(f"{w}.stability_before", item.get("stability_before"), (int, float),
                   optional=True)))
    return states, reviews


def import_json(conn: sqlite3.Connection, path: str | os.PathLike[str]) -> ImportResult:
    """Merge a backup into the database: reviews already there are not added twice, and a
    prompt's state is taken from the backup only where the backup saw it more recently.
    All or nothing: a bad file changes nothing."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise PalaceError(f"{path}: cannot read ({getattr(exc, 'strerror', None) or exc})") from None
    try:
        document = json.loads(text)
    except json.JSONDecodeError as exc:
        raise PalaceError(f"{path}:{exc.lineno}: not valid JSON ({exc.msg})") from None
    states, reviews = _validated(path, document)
    with transaction(conn):
        before = conn.total_changes
        conn.executemany(f"INSERT OR IGNORE INTO reviews ({', '.join(_REVIEW_COLUMNS)}) "
                         "VALUES (?, ?, ?, ?, ?, ?, ?, ?)", reviews)
        added = conn.total_changes - before
        before = conn.total_changes
        # A state replaces ours only if it reflects a later review (or we have none).
        conn.executemany(
            f"INSERT INTO prompt_state ({', '.join(_STATE_COLUMNS)}) "
            "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?) ON CONFLICT (prompt_id) DO UPDATE SET "
            "state = excluded.state, step = excluded.step, stability = excluded.stability, "
            "difficulty = excluded.difficulty, due = excluded.due, "
            "last_review = excluded.last_review, reps = excluded.reps, "
            "lapses = excluded.lapses, first_review = min(first_review, excluded.first_review) "
            "WHERE coalesce(excluded.last_review, '') > coalesce(prompt_state.last_review, '')",
            states)
        updated = conn.total_changes - before
        for key, value in (document.get("settings") or {}).items():
            if isinstance(key, str) and isinstance(value, str):
                conn.execute("INSERT OR IGNORE INTO settings (key, value) VALUES (?, ?)",
                             (key, value))
    return ImportResult(added, len(reviews) - added, updated)


# ---------------------------------------------------------------- Anki

ANKI_MODEL_ID = 1_607_392_319  # fixed ids: re-importing the deck updates notes, not duplicates
ANKI_DECK_ID = 2_059_400_110


def _anki_answer(prompt: Any, view: Any) -> str:
    from palace.review import graders

    if prompt.kind == "recall":
        return prompt.answers[0] if prompt.answers else ""
    if prompt.kind == "choice":
        return graders.grade_choice(list(prompt.options), prompt.answer, "").expected
    if prompt.kind == "order":
        return " → ".join(prompt.items)
    if prompt.kind == "cloze":
        return prompt.fragment
    if prompt.kind == "predict":
        return graders.format_value(view.grade_context["expected_value"])
    if prompt.kind == "peg":
        word = view.grade_context.get("palace_word", "")
        return prompt.number if prompt.direction == "to_number" else word
    return ""


def export_anki(palace: Any, path: str | os.PathLike[str]) -> tuple[int, list[str]]:
    """The palace as an Anki deck: one note per prompt, story on the back, tagged by room.

    Returns (notes written, problems): a prompt whose code cannot run (it cannot be asked in
    the palace either) is left out and named in `problems`.
    """
    import html

    import genanki

    from palace.review.session import prepare

    model = genanki.Model(
        ANKI_MODEL_ID, "DQN Palace prompt",
        fields=[{"name": "Question"}, {"name": "Answer"}, {"name": "Story"},
                {"name": "Place"}, {"name": "PromptId"}],
        templates=[{"name": "Recall",
                    "qfmt": "<div class=place>{{Place}}</div>{{Question}}",
                    "afmt": "{{FrontSide}}<hr id=answer><b>{{Answer}}</b>"
                            "<div class=story>{{Story}}</div>"}],
        css=".card{font-family:sans-serif;font-size:20px}.place{color:#888;font-size:14px}"
            ".story{margin-top:1em;font-style:italic}pre{text-align:left;font-size:14px}")
    deck = genanki.Deck(ANKI_DECK_ID, palace.title)
    count = 0
    problems: list[str] = []
    for prompt in palace.prompts():
        view = prepare(palace, prompt)
        if view.problem:
            problems.append(view.problem)
            continue
        question = html.escape(prompt.question)
        if view.lines:
            question += "<pre>" + html.escape("\n".join(view.lines)) + "</pre>"
        place = html.escape(f"{view.room_name} · {view.object_name}")
        story = html.escape(view.story).replace("\n", "<br>")
        answer = html.escape(_anki_answer(prompt, view))
        if prompt.explain:
            answer += "<br>" + html.escape(prompt.explain)
        deck.add_note(genanki.Note(model=model, fields=[question, answer, story, place, prompt.id],
                                   guid=genanki.guid_for(prompt.id), tags=[prompt.room_id]))
        count += 1
    target = Path(path)
    tmp = target.with_name(f".{target.name}.tmp")
    try:
        genanki.Package(deck).write_to_file(str(tmp))
        os.replace(tmp, target)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise PalaceError(f"{target}: cannot write the deck ({exc.strerror})") from None
    return count, problems
