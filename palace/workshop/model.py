"""The Workshop's one schema: an `Exercise` as `content/workshop/*.toml` declares it, and its loader.

Each file holds `[[exercises]]` tables (format: docs/WORKSHOP.md). An exercise names its room,
its card, the real function it stands for (`module:qualname` inside the project's own packages,
the same form as a card's `code`), its kind (`build`: write the body; `repair`: find the one
bug), the check levels it runs and its hints. A repair's bug is data too: a `find` text of the
live source and the `replace` that breaks it, so the exercise is rebuilt from the code on every
run and `palace check` notices when the code moved away from it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from palace.content import Issue, display_path, read_toml, ref_problem

KINDS = ("build", "repair")
LEVELS = (1, 2, 3)
LEVEL_NAMES = {1: "behaviour", 2: "probe environments", 3: "CartPole learns"}
SLUG = re.compile(r"[a-z0-9][a-z0-9-]*\Z")
# Extra imports an exercise file may start with: names from the project's own packages only.
IMPORT_LINE = re.compile(r"from (dqn|palace)(\.\w+)* import \w+( as \w+)?(, \w+( as \w+)?)*\Z")

# field: (type, required). `bug` is a table with find / replace / what.
FIELDS: dict[str, tuple[type, bool]] = {
    "id": (str, True), "room": (str, True), "card": (str, True), "function": (str, True),
    "kind": (str, True), "title": (str, True), "task": (str, True), "hints": (list, True),
    "levels": (list, True), "formula": (str, False), "imports": (list, False),
    "bug": (dict, False),
}
BUG_FIELDS = ("find", "replace", "what")


@dataclass(frozen=True)
class Bug:
    find: str  # text of the live (dedented) source, present exactly once
    replace: str  # what it becomes in the starting file
    what: str  # one line: the bug, shown with the solution


@dataclass(frozen=True)
class Exercise:
    id: str
    room: str
    card: str
    function: str  # "dqn.agent:AgentDQN._sample_targets"
    kind: str
    title: str
    task: str
    hints: tuple[str, ...]
    levels: tuple[int, ...]
    formula: str = ""
    imports: tuple[str, ...] = ()
    bug: Bug | None = None
    source_file: str = ""
    line: int = 0

    @property
    def name(self) -> str:
        """The function's own name: what the learner's file must define."""
        return self.function.rpartition(".")[2].rpartition(":")[2]

    @property
    def is_method(self) -> bool:
        return "." in self.function.partition(":")[2]


def workshop_root(content: Path | None = None) -> Path:
    """content/workshop of the checkout or of the installed wheel."""
    if content is None:
        from palace.content import content_root

        content = content_root()
    return Path(content) / "workshop"


def _line_of(lines: list[str], index: int, key: str | None = None) -> int:
    """The line of the index-th `[[exercises]]` header, or of `key` inside that table."""
    starts = [n for n, text in enumerate(lines, 1) if text.strip() == "[[exercises]]"]
    if index >= len(starts):
        return 1
    start = starts[index]
    end = starts[index + 1] if index + 1 < len(starts) else len(lines) + 1
    if key:
        pattern = re.compile(rf"^\s*({re.escape(key)}\s*=|\[exercises\.{re.escape(key)}\])")
        for n in range(start, end):
            if pattern.match(lines[n - 1]):
                return n
    return start


def parse_exercise(table: Any, index: int, shown: str, lines: list[str],
                   issues: list[Issue]) -> Exercise | None:
    """One `[[exercises]]` table; every problem goes to `issues` as file:line: message."""
    def bad(message: str, key: str | None = None) -> None:
        issues.append(Issue(shown, _line_of(lines, index, key), message))

    if not isinstance(table, dict):
        bad("an exercise must be a table")
        return None
    ok = True
    for key in table:
        if key not in FIELDS:
            bad(f"unknown key {key!r} in an exercise (known: {', '.join(FIELDS)})", key)
            ok = False
    for key, (kind, required) in FIELDS.items():
        if key not in table:
            if required:
                bad(f"exercise is missing {key!r}")
                ok = False
            continue
        value = table[key]
        if not isinstance(value, kind) or (kind is str and not value.strip()):
            bad(f"{key}: expected {'text' if kind is str else kind.__name__}, got {value!r}", key)
            ok = False
    if not ok:
        return None
    ident = table["id"]
    if not SLUG.match(ident):
        bad(f"id {ident!r}: use lower-case letters, digits and dashes", "id")
        ok = False
    if table["kind"] not in KINDS:
        bad(f"kind {table['kind']!r} is not one of {', '.join(KINDS)}", "kind")
        ok = False
    problem = ref_problem(table["function"], "function")
    if problem:
        bad(problem, "function")
        ok = False
    hints = table["hints"]
    if not hints or not all(isinstance(h, str) and h.strip() for h in hints):
        bad("hints: give at least one hint, each a non-empty text", "hints")
        ok = False
    levels = table["levels"]
    if (not levels or not all(isinstance(n, int) and not isinstance(n, bool) and n in LEVELS for n in levels)
            or 1 not in levels or len(set(levels)) != len(levels)):
        bad(f"levels: a list of distinct levels from {list(LEVELS)}, with 1 (got {levels!r})", "levels")
        ok = False
    imports = table.get("imports", [])
    for line in imports:
        if not isinstance(line, str) or not IMPORT_LINE.match(line):
            bad(f"imports: {line!r} is not 'from dqn.… import name' (only the project's own "
                "packages may be imported)", "imports")
            ok = False
    bug = None
    raw_bug = table.get("bug")
    if table["kind"] == "repair":
        if raw_bug is None:
            bad("a repair exercise needs a [exercises.bug] table with find, replace, what")
            ok = False
        else:
            unknown = set(raw_bug) - set(BUG_FIELDS)
            missing = [k for k in BUG_FIELDS if not isinstance(raw_bug.get(k), str)
                       or (k != "replace" and not raw_bug[k].strip())]  # replace "" deletes
            if unknown or missing:
                bad(f"bug: needs text fields {', '.join(BUG_FIELDS)}"
                    + (f"; unknown {sorted(unknown)}" if unknown else "")
                    + (f"; missing or empty {missing}" if missing else ""), "bug")
                ok = False
            elif raw_bug["find"] == raw_bug["replace"]:
                bad("bug: replace is the same as find (no bug)", "bug")
                ok = False
            else:
                bug = Bug(raw_bug["find"], raw_bug["replace"], raw_bug["what"].strip())
    elif raw_bug is not None and table["kind"] in KINDS:
        bad("only a repair exercise has a bug", "bug")
        ok = False
    if not ok:
        return None
    return Exercise(
        id=ident, room=table["room"], card=table["card"], function=table["function"],
        kind=table["kind"], title=table["title"].strip(), task=" ".join(table["task"].split()),
        hints=tuple(h.strip() for h in hints), levels=tuple(sorted(levels)),
        formula=table.get("formula", "").strip(), imports=tuple(imports), bug=bug,
        source_file=shown, line=_line_of(lines, index),
    )


def parse_workshop(root: Path, issues: list[Issue]) -> list[Exercise]:
    """Every exercise under `root` (content/workshop), files in name order; duplicates reported."""
    exercises: list[Exercise] = []
    if not root.is_dir():
        issues.append(Issue(display_path(root), 1, "no workshop folder (content/workshop)"))
        return exercises
    seen: dict[str, str] = {}
    for path in sorted(root.glob("*.toml")):
        data, toml_lines = read_toml(path, issues)
        if data is None or toml_lines is None:
            continue
        shown = display_path(path)
        lines = toml_lines.lines
        unknown = set(data) - {"exercises"}
        if unknown:
            issues.append(Issue(shown, 1, f"unknown top-level keys {sorted(unknown)} (only [[exercises]])"))
        tables = data.get("exercises", [])
        if not isinstance(tables, list):
            issues.append(Issue(shown, 1, "exercises must be [[exercises]] tables"))
            continue
        for index, table in enumerate(tables):
            exercise = parse_exercise(table, index, shown, lines, issues)
            if exercise is None:
                continue
            if exercise.id in seen:
                issues.append(Issue(shown, exercise.line,
                                    f"exercise id {exercise.id!r} is also used at {seen[exercise.id]}"))
                continue
            seen[exercise.id] = f"{shown}:{exercise.line}"
            exercises.append(exercise)
    return exercises


_CACHE: dict[str, list[Exercise]] = {}


def load_exercises(root: Path | None = None) -> list[Exercise]:
    """The shipped exercises (cached); a broken file raises PalaceError naming file:line."""
    from palace.errors import PalaceError

    root = workshop_root() if root is None else Path(root)
    key = str(root)
    if key not in _CACHE:
        issues: list[Issue] = []
        exercises = parse_workshop(root, issues)
        if issues:
            raise PalaceError(f"{issues[0]} (run `palace check` for every problem)")
        _CACHE[key] = route_order(exercises, root.parent)
    return _CACHE[key]


def route_order(exercises: list[Exercise], content: Path) -> list[Exercise]:
    """Room by room along the route (1 → 5), in file order within a room."""
    try:
        numbers = _room_numbers(content)
    except Exception:  # noqa: BLE001 - a broken palace: keep file order, `palace check` says why
        return exercises
    return sorted(exercises, key=lambda e: numbers.get(e.room, 99))


def _room_numbers(content: Path) -> dict[str, int]:
    """{room id: its number}, read from palace.toml's room list and each room file's `number`
    alone: a one-shot command needs no more (the whole palace, placeholders filled, costs it
    0.35 s of CPU; this 0.06 s). Anything unexpected falls back to the whole palace."""
    import tomllib

    try:
        listed = tomllib.loads((content / "palace.toml").read_text(encoding="utf-8"))["rooms"]
        numbers = {}
        for room_id in listed:
            number = tomllib.loads((content / "rooms" / f"{room_id}.toml")
                                   .read_text(encoding="utf-8"))["number"]
            if type(number) is not int:
                raise TypeError(number)
            numbers[room_id] = number
        return numbers
    except (OSError, ValueError, KeyError, TypeError):
        from palace.content import load_palace

        return {room.id: room.number for room in load_palace(content).rooms}


def find_exercise(ident: str, exercises: list[Exercise] | None = None) -> Exercise:
    """The exercise called `ident` (or its 1-based number in `palace workshop list`)."""
    from palace.errors import PalaceError

    exercises = load_exercises() if exercises is None else exercises
    for exercise in exercises:
        if exercise.id == ident:
            return exercise
    if ident.isdigit() and 1 <= int(ident) <= len(exercises):
        return exercises[int(ident) - 1]
    close = [e.id for e in exercises if ident in e.id][:3]
    more = f"; did you mean {', '.join(close)}?" if close else "; `palace workshop list` shows them"
    raise PalaceError(f"no exercise {ident!r}{more}")
