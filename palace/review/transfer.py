"""Review history in and out: a JSON backup that round-trips, and the palace as an Anki deck."""

from __future__ import annotations

import json
import math
import os
import sqlite3
from collections.abc import Collection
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
    """Replace `path` whole or not at all, through an O_EXCL temp file (palace.paths)."""
    from palace.paths import write_file

    write_file(path, lambda fh: fh.write(data), what="the backup file")


def export_json(conn: sqlite3.Connection, path: str | os.PathLike[str]) -> tuple[int, int]:
    """Write every prompt state, review and setting to `path`; returns (prompts, reviews)."""
    states = [dict(zip(_STATE_COLUMNS, row, strict=True)) for row in conn.execute(
        f"SELECT {', '.join(_STATE_COLUMNS)} FROM prompt_state ORDER BY prompt_id")]
    reviews = [dict(zip(_REVIEW_COLUMNS, row, strict=True)) for row in conn.execute(
        f"SELECT {', '.join(_REVIEW_COLUMNS)} FROM reviews ORDER BY reviewed_at, id")]
    settings = {key: value for key, value in conn.execute("SELECT key, value FROM settings")
                if key not in LOCAL_SETTINGS}
    from palace.workshop import transfer as workshop

    document = {"format": FORMAT, "version": FORMAT_VERSION,
                "exported_at": sched.to_text(sched.now_utc()),
                "settings": settings, "prompt_states": states, "reviews": reviews,
                workshop.KEY: workshop.export_rows(conn)}
    _atomic_write(Path(path), json.dumps(document, indent=1, ensure_ascii=False).encode())
    return len(states), len(reviews)


@dataclass(frozen=True)
class ImportResult:
    reviews_added: int
    reviews_known: int
    states_updated: int
    unknown_ids: tuple[str, ...] = ()
    exercises_updated: int = 0  # workshop progress rows added or merged
    unknown_exercises: tuple[str, ...] = ()


# Bounds of what an import may bring: each refused value is named with its place in the file.
MAX_INT = 2**31 - 1  # counters and durations; SQLite's own limit is 2^63 - 1
MAX_TEXT = 20_000  # an answer or a stored state, in characters
MAX_ID = 200
EARLIEST, LATEST = "2000-01-01T00:00:00.000000Z", "2200-01-01T00:00:00.000000Z"
SETTINGS = {"new_limit": (int, 0, 1000), "desired_retention": (float, 0.7, 0.99)}
# Bookkeeping of one data folder (where its old exercises/progress.json was copied from): not
# exported, and skipped when an export made before this rule carries it.
LOCAL_SETTINGS = {"workshop_progress_json_imported"}
FLIP_SETTING = "flip"  # palace.review.flip.SETTING: which kinds review as flip cards


def _check(where: str, value: Any, kind: type | tuple[type, ...], optional: bool = False) -> Any:
    if value is None and optional:
        return None
    if not isinstance(value, kind) or isinstance(value, bool):
        name = " or ".join(k.__name__ for k in kind) if isinstance(kind, tuple) else kind.__name__
        raise PalaceError(f"{where}: expected {name}, got {_short(value)}")
    if isinstance(value, str) and len(value) > MAX_TEXT:
        raise PalaceError(f"{where}: a text of {len(value)} characters (at most {MAX_TEXT})")
    return value


def _short(value: Any) -> str:
    text = repr(value) if not isinstance(value, int) or abs(value) < 10**30 else \
        f"a {len(str(abs(value)))}-digit number"
    return text if len(text) <= 40 else text[:37] + "..."


def _int(where: str, value: Any, low: int, high: int = MAX_INT, optional: bool = False) -> Any:
    value = _check(where, value, int, optional)
    if value is not None and not low <= value <= high:
        raise PalaceError(f"{where}: expected {low}–{high}, got {_short(value)}")
    return value


def _number(where: str, value: Any, low: float, high: float, optional: bool = False,
            open_low: bool = False) -> Any:
    value = _check(where, value, (int, float), optional)
    if value is None:
        return None
    if isinstance(value, int) and abs(value) > 10**15:
        raise PalaceError(f"{where}: {_short(value)} is outside {low:g}..{high:g}")
    value = float(value)
    if not math.isfinite(value) or not (low < value if open_low else low <= value) \
            or value > high:
        bound = f"above {low:g} and at most {high:g}" if open_low else f"in {low:g}..{high:g}"
        raise PalaceError(f"{where}: {value!r} must be a finite number {bound}")
    return value


def _timestamp(where: str, value: Any, optional: bool = False) -> str | None:
    if value is None and optional:
        return None
    _check(where, value, str)
    try:
        text = sched.to_text(sched.from_text(value))
    except (ValueError, OverflowError):
        raise PalaceError(f"{where}: not a timestamp: {_short(value)}") from None
    if not EARLIEST <= text < LATEST:
        raise PalaceError(f"{where}: {value!r} is outside the years 2000..2199")
    return text


def _prompt_id(where: str, value: Any) -> str:
    value = _check(where, value, str)
    if not value or len(value) > MAX_ID or not value.isprintable():
        raise PalaceError(f"{where}: {_short(value)} is not a prompt id")
    return value


def _prior_state(where: str, value: Any) -> str | None:
    value = _check(where, value, str, optional=True)
    if value is None:
        return None
    try:
        parsed = json.loads(value, parse_constant=_refuse_constant)
    except (ValueError, RecursionError):
        parsed = None
    if not isinstance(parsed, dict):
        raise PalaceError(f"{where}: not the JSON of a prompt state")
    return value


def _refuse_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a number JSON allows")


def _flip_value(where: str, text: str) -> str:
    """The saved flip choice, refused unless it is '', 'all' or known kinds' names."""
    from palace.review import kinds

    names = [part.strip() for part in text.lower().split(",")] if text.strip() else []
    unknown = [name for name in names if name not in kinds.names() and name != "all"]
    if unknown or ("all" in names and len(names) > 1):
        raise PalaceError(f"{where}: {_short(text)} is not 'all' or prompt kinds "
                          f"({', '.join(kinds.names())})")
    return ",".join(names)


def _settings(name: str, raw: Any) -> list[tuple[str, str]]:
    if raw is None:
        return []
    if not isinstance(raw, dict):
        raise PalaceError(f"{name}: settings: expected an object of settings, got {_short(raw)}")
    settings = []
    for key, value in raw.items():
        where = f"{name}: settings.{key}"
        if key in LOCAL_SETTINGS:
            continue
        if key not in SETTINGS and key != FLIP_SETTING:
            known = ", ".join([*SETTINGS, FLIP_SETTING])
            raise PalaceError(f"{where}: unknown setting (known: {known})")
        text = _check(where, value, str)
        if key == FLIP_SETTING:  # '' (typed answers), 'all', or kinds: 'order,recall'
            settings.append((key, _flip_value(where, text)))
            continue
        kind, low, high = SETTINGS[key]
        try:
            number = kind(text)
        except ValueError:
            raise PalaceError(f"{where}: {_short(value)} is not a {kind.__name__}") from None
        if not (math.isfinite(number) and low <= number <= high):
            raise PalaceError(f"{where}: {_short(value)} is outside {low}..{high}")
        settings.append((key, text))
    return settings


def _validated(path: Path, document: Any) -> tuple[list[tuple], list[tuple], list[tuple]]:
    name = str(path)
    if not isinstance(document, dict) or document.get("format") != FORMAT:
        raise PalaceError(f"{name}: not a DQN Palace review export (no \"format\": \"{FORMAT}\")")
    version = document.get("version")
    if not isinstance(version, int) or isinstance(version, bool) or version != FORMAT_VERSION:
        raise PalaceError(f"{name}: export version {_short(version)}; this palace reads "
                          f"version {FORMAT_VERSION} (a whole number)")
    states, reviews = [], []
    for i, item in enumerate(_check(f"{name}: prompt_states", document.get("prompt_states"), list)):
        w = f"{name}: prompt_states[{i}]"
        _check(w, item, dict)
        state = _int(f"{w}.state", item.get("state"), 1, 3)
        states.append((
            _prompt_id(f"{w}.prompt_id", item.get("prompt_id")), state,
            _int(f"{w}.step", item.get("step"), 0, 1000, optional=True),
            _number(f"{w}.stability", item.get("stability"), 0.0, 1e6, optional=True,
                    open_low=True),
            _number(f"{w}.difficulty", item.get("difficulty"), 1.0, 10.0, optional=True),
            _timestamp(f"{w}.due", item.get("due")),
            _timestamp(f"{w}.last_review", item.get("last_review"), optional=True),
            _int(f"{w}.reps", item.get("reps", 0), 0),
            _int(f"{w}.lapses", item.get("lapses", 0), 0),
            _timestamp(f"{w}.first_review", item.get("first_review"))))
    for i, item in enumerate(_check(f"{name}: reviews", document.get("reviews"), list)):
        w = f"{name}: reviews[{i}]"
        _check(w, item, dict)
        reviews.append((
            _prompt_id(f"{w}.prompt_id", item.get("prompt_id")),
            _timestamp(f"{w}.reviewed_at", item.get("reviewed_at")),
            _int(f"{w}.rating", item.get("rating"), 1, 4),
            _check(f"{w}.answer", item.get("answer", ""), str),
            _check(f"{w}.verdict", item.get("verdict", ""), str),
            _int(f"{w}.duration_ms", item.get("duration_ms"), 0, optional=True),
            _prior_state(f"{w}.prior_state", item.get("prior_state")),
            _number(f"{w}.stability_before", item.get("stability_before"), 0.0, 1e6,
                    optional=True)))
    return states, reviews, _settings(name, document.get("settings"))


def import_json(conn: sqlite3.Connection, path: str | os.PathLike[str],
                known_ids: Collection[str] | None = None,
                known_exercises: Collection[str] | None = None) -> ImportResult:
    """Merge a backup into the database: reviews already there are not added twice, and a
    prompt's state is taken from the backup only where the backup saw it more recently.
    All or nothing: a bad file changes nothing. Every value is checked first (types, ranges,
    dates, finite numbers, settings, Workshop progress); prompt ids not in `known_ids` are kept
    (a prompt removed from the content keeps its history) and named in the result's
    `unknown_ids`, and exercise ids not in `known_exercises` in `unknown_exercises`; Workshop
    progress merges as palace/workshop/transfer.py says."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise PalaceError(f"{path}: cannot read ({getattr(exc, 'strerror', None) or exc})") from None
    try:
        document = json.loads(text, parse_constant=_refuse_constant)
    except json.JSONDecodeError as exc:
        raise PalaceError(f"{path}:{exc.lineno}: not valid JSON ({exc.msg})") from None
    except RecursionError:
        raise PalaceError(f"{path}: nested too deeply to be a review export") from None
    except ValueError as exc:  # NaN/Infinity, or an integer of thousands of digits
        raise PalaceError(f"{path}: not a review export ({' '.join(str(exc).split())[:80]})") \
            from None
    states, reviews, settings = _validated(path, document)
    from palace.workshop import transfer as workshop

    exercises = workshop.validated_rows(str(path), document.get(workshop.KEY))
    ids = {row[0] for row in states} | {row[0] for row in reviews}
    unknown = sorted(ids - set(known_ids)) if known_ids is not None else []
    unknown_exercises = sorted({row[0] for row in exercises} - set(known_exercises)) \
        if known_exercises is not None else []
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
        conn.executemany("INSERT OR IGNORE INTO settings (key, value) VALUES (?, ?)", settings)
        merged = workshop.merge_rows(conn, exercises)
    return ImportResult(added, len(reviews) - added, updated, tuple(unknown), merged,
                        tuple(unknown_exercises))


# ---------------------------------------------------------------- Anki

ANKI_MODEL_ID = 1_607_392_319  # fixed ids: re-importing the deck updates notes, not duplicates
ANKI_DECK_ID = 2_059_400_110


def _anki_answer(prompt: Any, view: Any) -> str:
    from palace.review import kinds

    return kinds.of(prompt).anki_answer(prompt, view)


def _anki_paragraphs(text: str) -> str:
    """Text as HTML paragraphs: a blank line starts a new one, a single line break is a space.

    (The TOML wraps long sentences over several lines; a <br> there broke sentences apart.)
    """
    import html

    paragraphs = [" ".join(part.split()) for part in text.split("\n\n")]
    return "<br><br>".join(html.escape(p) for p in paragraphs if p)


def anki_deck_name(palace: Any, room: Any) -> str:
    """The room's subdeck, "DQN Palace::1 Drawing Table" (Anki nests decks at "::")."""
    return f"{palace.title}::{room.number} {room.name}"


def export_anki(palace: Any, path: str | os.PathLike[str]) -> tuple[int, list[str]]:
    """The palace as an Anki deck: one subdeck per room, one note per prompt, story on the back,
    tagged by room.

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
    # One subdeck per room, with fixed ids (re-importing updates them), in route order.
    decks = {room.id: genanki.Deck(ANKI_DECK_ID + room.number, anki_deck_name(palace, room))
             for room in palace.rooms}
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
        story = _anki_paragraphs(view.story)
        answer = html.escape(_anki_answer(prompt, view))
        if prompt.explain:
            answer += "<br>" + _anki_paragraphs(prompt.explain)
        decks[prompt.room_id].add_note(genanki.Note(model=model, fields=[question, answer, story, place, prompt.id],
                                   guid=genanki.guid_for(prompt.id), tags=[prompt.room_id]))
        count += 1
    from palace.paths import write_file

    package = genanki.Package([deck for deck in decks.values() if deck.notes])
    write_file(path, package.write_to_file, what="the deck file")
    return count, problems
