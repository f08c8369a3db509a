"""The one place that loads `content/`: rooms, cards and prompts as frozen dataclasses.

    palace = load_palace()            # cached; placeholders such as {seed.gamma} already filled
    card = palace.card("stone.bellman-tree")
    source = palace.live_code.live_source(card.code[0])  # imports dqn: call it in a worker

Loading reads TOML with `tomllib` and fills `{preset.field}` placeholders from `dqn.config`
(which imports no torch), so opening the app stays fast. Structural problems (bad TOML, a
missing required field, a wrong type, a duplicate id) raise `ContentError` as `file:line: message`;
everything else (unknown keys, references, cloze drift, minimums) is left to `palace check`,
which reuses `parse_palace` to collect every issue.
"""

from __future__ import annotations

import functools
import os
import re
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from palace.errors import PalaceError
from palace.review import kinds

# Content may name code only inside the project's own packages: a `code`, `demo`, cloze `code`
# or `compute` reference is "module:qualname" with the module one of these or below them.
# Nothing is imported for a reference outside them (a content folder from elsewhere must not
# run code by naming it: `compute = "tempfile:mkdtemp"` is refused, not called).
CODE_PACKAGES: tuple[str, ...] = ("dqn", "palace")
# Ids become file names (rooms/<id>.toml) and database keys: lowercase slugs, checked before
# any path is built ("../../etc/x" is refused).
SLUG = re.compile(r"[a-z0-9][a-z0-9-]*\Z")
_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")

# `{preset.field}` or `{preset.field:format-spec}`; any other braces are literal text.
PLACEHOLDER = re.compile(r"\{([A-Za-z_]\w*)\.([A-Za-z_]\w*)(?::([^{}]*))?\}")


class ContentError(PalaceError):
    """A content file that cannot be used; str() is `file:line: message`."""

    def __init__(self, path: str, line: int, message: str) -> None:
        self.path, self.line, self.message = path, line, message
        super().__init__(f"{path}:{line}: {message}")


@dataclass(frozen=True)
class Issue:
    """One problem found in the content, at a file and line."""

    path: str
    line: int
    message: str
    fatal: bool = False  # the loader cannot build the palace with it

    def __str__(self) -> str:
        return f"{self.path}:{self.line}: {self.message}"


@dataclass(frozen=True)
class Prompt:
    id: str
    card_id: str
    room_id: str
    kind: str
    question: str
    answers: tuple[str, ...] = ()
    options: tuple[str, ...] = ()
    answer: str = ""
    items: tuple[str, ...] = ()
    code: str = ""
    fragment: str = ""
    compute: str = ""
    number: str = ""
    direction: str = ""
    explain: str = ""
    traps: tuple[str, ...] = ()  # answers this prompt exists to catch: graded wrong by name
    accept: tuple[str, ...] = ()  # cloze: other writings of the fragment that are also right
    tolerance: float = 0.0  # relative, for a measured or rounded number only (exact if 0)
    rank: int = 0  # cloze: the rank of the tensors its dims count (dim=-1 is rank - 1); 0: unsaid
    line: int = 0
    # A registered kind's own fields that are not attributes above: ((name, value), ...).
    extra: tuple[tuple[str, Any], ...] = ()

    def field(self, name: str) -> Any:
        """A field by name: an attribute above, or one of `extra` (KeyError if neither)."""
        if name in self.__dataclass_fields__ and name != "extra":
            return getattr(self, name)
        for key, value in self.extra:
            if key == name:
                return value
        raise KeyError(name)


@dataclass(frozen=True)
class Card:
    id: str
    room_id: str
    object: str
    concept: str
    story: str
    meaning: str
    why: str
    formula: str = ""
    paper_check: str = ""
    code: tuple[str, ...] = ()
    demo: str = ""
    pegs: tuple[str, ...] = ()
    actions: tuple[str, ...] = ()  # screens the card opens with a key: "watch" (the shipped agent)
    prompts: tuple[Prompt, ...] = ()
    source_file: str = ""
    line: int = 0

    def text(self, name: str) -> str:
        """A text field by name (already filled): story, meaning, why, formula, paper_check…"""
        return str(getattr(self, name))


@dataclass(frozen=True)
class Room:
    id: str
    name: str
    number: int
    topic: str
    intro: str
    cards: tuple[Card, ...] = ()
    source_file: str = ""
    demos: str = ""  # the module of its @demo experiments (`palace demo NUMBER` runs them)


def default_demos_module(room_id: str) -> str:
    """Where a room's demos live unless its file says `demos = "module"`."""
    return f"palace.demos.{room_id.replace('-', '_')}"


@dataclass(frozen=True)
class Palace:
    title: str
    rooms: tuple[Room, ...]
    root: str = ""
    _cards: dict[str, Card] = field(default_factory=dict, repr=False, compare=False)
    _prompts: dict[str, Prompt] = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        for room in self.rooms:
            for card in room.cards:
                self._cards[card.id] = card
                for prompt in card.prompts:
                    self._prompts[prompt.id] = prompt

    def room(self, room_id: str | int) -> Room:
        """A room by id ("stone") or route number (4 or "4"); KeyError if there is none."""
        for room in self.rooms:
            if room.id == room_id or str(room.number) == str(room_id):
                return room
        raise KeyError(room_id)

    def card(self, card_id: str) -> Card:
        return self._cards[card_id]

    def prompt(self, prompt_id: str) -> Prompt:
        return self._prompts[prompt_id]

    def cards(self) -> list[Card]:
        """Every card, in route order."""
        return [card for room in self.rooms for card in room.cards]

    def prompts(self) -> list[Prompt]:
        """Every prompt, in route order (room by room, card by card)."""
        return [p for room in self.rooms for card in room.cards for p in card.prompts]


def ref_problem(ref: object, what: str = "code reference") -> str | None:
    """Why a content reference may not be resolved (None when it may): it must be
    "module:qualname" with dotted identifiers, no dunder names but `__init__`, the module inside
    CODE_PACKAGES (`__main__` modules excluded: importing one runs a program)."""
    if not isinstance(ref, str):
        return f"{what} must be a string"
    module_name, sep, qualname = ref.partition(":")
    parts_m, parts_q = module_name.split("."), qualname.split(".")
    if not sep or not all(_IDENTIFIER.match(p) for p in parts_m + parts_q):
        return f"{what} {ref!r} is not of the form 'module:qualname' (dotted names)"
    if any(p.startswith("__") for p in parts_m) or any(
            p.startswith("__") and p != "__init__" for p in parts_q):
        return f"{what} {ref!r}: dunder names (other than a class's __init__) are not allowed"
    if parts_m[0] not in CODE_PACKAGES:
        return (f"{what} {ref!r}: content may only name code in the project's own packages "
                f"({', '.join(p + '.' for p in CODE_PACKAGES)}); nothing was imported")
    return None


# ---------------------------------------------------------------- where content lives


def content_root() -> Path:
    """content/ of a checkout (or editable install), else the `palace._content` of a wheel."""
    import palace

    checkout = Path(palace.__file__).resolve().parent.parent / "content"
    if (checkout / "palace.toml").is_file():
        return checkout
    import importlib.util

    # content/ has no __init__.py, so in a wheel palace._content is a namespace package: look
    # through its search locations rather than importlib.resources (a MultiplexedPath there).
    try:
        spec = importlib.util.find_spec("palace._content")
    except ModuleNotFoundError:
        spec = None
    for location in (spec.submodule_search_locations or []) if spec else []:
        if (Path(location) / "palace.toml").is_file():
            return Path(location)
    raise PalaceError(f"no content found: neither {checkout} nor an installed palace._content")


def display_path(path: Path) -> str:
    """A path as errors show it: relative to the working directory when it lies below it."""
    try:
        rel = os.path.relpath(path)
    except ValueError:  # another drive on Windows
        return str(path)
    return str(path) if rel.startswith("..") else rel


# ---------------------------------------------------------------- placeholders


RUN_GROUP = "pong_run"  # {pong_run.NAME}: the shipped Pong run's figures (palace.shipped)


@functools.cache
def preset_values() -> dict[str, dict[str, Any]]:
    """{preset: {field: value}} from dqn.config (which imports no torch)."""
    import dataclasses

    from dqn import config

    values: dict[str, dict[str, Any]] = {}
    for name in config.PRESETS:
        preset = config.get_preset(name)
        values[name] = {f.name: getattr(preset, f.name) for f in dataclasses.fields(preset)}
    return values


@functools.cache
def run_values() -> dict[str, Any] | None:
    """The shipped run's figures, computed from its files, or None in a checkout without it.
    Read only when a text names {pong_run.*}: it costs numpy and two CSV files."""
    from palace.shipped import shipped_summary

    summary = shipped_summary()
    return None if summary is None else summary.values()


def _placeholder_group(group: str) -> dict[str, Any] | None:
    if group == RUN_GROUP:
        return run_values()
    return preset_values().get(group)


def format_value(value: Any, spec: str = "") -> str:
    """A config value as text: floats in their shortest exact form (0.00025, not 2.5e-04)."""
    if spec:
        return format(value, spec)
    if isinstance(value, tuple):
        return ", ".join(format_value(v) for v in value)
    if isinstance(value, float):
        text = repr(value)
        if "e" in text:  # 1e-05 reads worse than 0.00001 for a learner
            text = f"{value:.12f}".rstrip("0").rstrip(".")
        return text
    return str(value)


def placeholder_problem(match: re.Match[str]) -> str | None:
    """Why a placeholder cannot be filled, or None when it can."""
    preset, name, spec = match.group(1), match.group(2), match.group(3)
    values = _placeholder_group(preset)
    if values is None:
        groups = [*preset_values(), *([RUN_GROUP] if run_values() is not None else [])]
        return f"unknown placeholder {match.group(0)}: no preset {preset!r} (presets: {', '.join(groups)})"
    if name not in values:
        import difflib

        near = difflib.get_close_matches(name, list(values), n=1)
        hint = f" (did you mean {{{preset}.{near[0]}}}?)" if near else ""
        return f"unknown placeholder {match.group(0)}: {preset} has no field {name!r}{hint}"
    if spec:
        try:
            format(values[name], spec)
        except (ValueError, TypeError) as exc:
            return f"placeholder {match.group(0)}: bad format spec ({exc})"
    return None


def fill_placeholders(text: str) -> str:
    """Replace each known `{preset.field}` with its value; unknown ones are left as written."""
    if "{" not in text:
        return text

    def replace(match: re.Match[str]) -> str:
        if placeholder_problem(match) is not None:
            return match.group(0)
        values = _placeholder_group(match.group(1))
        assert values is not None  # placeholder_problem said it can be filled
        return format_value(values[match.group(2)], match.group(3) or "")

    return PLACEHOLDER.sub(replace, text)


# ---------------------------------------------------------------- loading


def load_palace(root: str | os.PathLike[str] | None = None) -> Palace:
    """The palace from content/ (or `root`), placeholders filled; cached per folder."""
    path = Path(root) if root is not None else content_root()
    return _load_cached(str(path.resolve()))


def clear_cache() -> None:
    """Forget loaded palaces (after content files changed)."""
    _load_cached.cache_clear()


@functools.cache
def _load_cached(root: str) -> Palace:
    issues: list[Issue] = []
    palace = parse_palace(Path(root), issues)
    fatal = [i for i in issues if i.fatal]
    if fatal or palace is None:
        first = fatal[0] if fatal else issues[0]
        more = f" (and {len(fatal) - 1} more; run `palace check`)" if len(fatal) > 1 else ""
        raise ContentError(first.path, first.line, first.message + more)
    return palace


class TomlLines:
    """A light line scan of a room file, to point errors at the line of the offending key.

    Cards are `[[cards]]` tables and prompts `[[cards.prompts]]` tables (the format of
    docs/CONTENT.md), so the n-th card is the n-th `[[cards]]` header, and a key of it is the
    first `key =` line between its header and its first prompt.
    """

    _HEADER = re.compile(r"^\s*\[\[?\s*([\w.\-\"']+)\s*\]\]?")

    def __init__(self, text: str) -> None:
        self.lines = text.splitlines()
        self.headers = [(n, m.group(1)) for n, line in enumerate(self.lines, 1)
                        if (m := self._HEADER.match(line))]

    def _key_in(self, start: int, end: int, key: str | None) -> int:
        if key is not None:
            pattern = re.compile(rf"^\s*[\"']?{re.escape(key)}[\"']?\s*=")
            for n in range(start, min(end, len(self.lines) + 1)):
                if pattern.match(self.lines[n - 1]):
                    return n
        return start

    def _next_header(self, after: int, names: tuple[str, ...] | None = None) -> int:
        for n, name in self.headers:
            if n > after and (names is None or name in names):
                return n
        return len(self.lines) + 1

    def top(self, key: str | None = None) -> int:
        """The line of a top-level key (before the first table), or 1."""
        return self._key_in(1, self._next_header(0), key)

    def card(self, index: int, key: str | None = None) -> int:
        starts = [n for n, name in self.headers if name == "cards"]
        if index >= len(starts):
            return self.top(key)
        start = starts[index]
        return self._key_in(start, self._next_header(start), key)

    def prompt(self, card_index: int, index: int, key: str | None = None) -> int:
        starts = [n for n, name in self.headers if name == "cards"]
        if card_index >= len(starts):
            return self.top()
        card_start = starts[card_index]
        card_end = self._next_header(card_start, ("cards",))
        prompt_starts = [n for n, name in self.headers
                         if name == "cards.prompts" and card_start < n < card_end]
        if index >= len(prompt_starts):
            return card_start
        start = prompt_starts[index]
        return self._key_in(start, self._next_header(start), key)


def read_toml(path: Path, issues: list[Issue]) -> tuple[dict[str, Any] | None, TomlLines | None]:
    """A TOML file and its line index; a syntax error becomes a fatal issue at its line."""
    shown = display_path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        issues.append(Issue(shown, 1, "file not found", fatal=True))
        return None, None
    except (OSError, UnicodeDecodeError) as exc:
        issues.append(Issue(shown, 1, f"cannot read: {exc}", fatal=True))
        return None, None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        message = str(exc)
        m = re.search(r"\(at line (\d+), column \d+\)", message)
        line = int(m.group(1)) if m else 1
        message = re.sub(r"\s*\(at line \d+, column \d+\)", "", message) if m else message
        issues.append(Issue(shown, line, f"TOML syntax error: {message}", fatal=True))
        return None, None
    return data, TomlLines(text)


# (field, type, required) per table; `list` means a list of strings.
ROOM_FIELDS = {"id": (str, True), "name": (str, True), "number": (int, True),
               "topic": (str, True), "intro": (str, True), "cards": (list, True),
               "demos": (str, False)}
CARD_FIELDS = {"id": (str, True), "object": (str, True), "concept": (str, True),
               "story": (str, True), "meaning": (str, True), "why": (str, True),
               "formula": (str, False), "paper_check": (str, False), "code": (list, False),
               "demo": (str, False), "pegs": (list, False), "actions": (list, False),
               "prompts": (list, False)}
# What a card's `actions` may name: "watch" puts "w Watch it play" (the shipped agent) on it.
CARD_ACTIONS = ("watch",)
PROMPT_COMMON = {"id": (str, True), "kind": (str, True), "question": (str, True),
                 "explain": (str, False), "traps": (list, False), "tolerance": (float, False),
                 "accept": (list, False), "rank": (int, False)}
# The fields each kind needs (all required) are its `fields` in palace/review/kinds/.
# Fields filled from dqn.config when shown (ids, references and code fragments are not); a
# prompt's kind adds its own `text_fields` (recall's answers, choice's options, order's items).
TEXT_FIELDS = ("name", "topic", "intro", "object", "concept", "story", "meaning", "why",
               "formula", "paper_check", "question", "explain", "traps")


def _typed(table: dict[str, Any], spec: dict[str, tuple[type, bool]], where: str,
           at: Callable[[str | None], int], shown: str, issues: list[Issue]) -> bool:
    """Check required fields and types of one table; False when it cannot be built."""
    ok = True
    for key, (kind, required) in spec.items():
        if key not in table:
            if required:
                issues.append(Issue(shown, at(None), f"{where}: missing required field {key!r}", True))
                ok = False
            continue
        value = table[key]
        if kind is list and key not in ("cards", "prompts"):
            good = isinstance(value, list) and all(isinstance(v, str) for v in value)
            expected = "a list of strings"
        elif kind is list:
            good = isinstance(value, list) and all(isinstance(v, dict) for v in value)
            expected = "an array of tables"
        elif kind is int:
            good = isinstance(value, int) and not isinstance(value, bool)
            expected = "a whole number"
        elif kind is float:
            good = isinstance(value, int | float) and not isinstance(value, bool)
            expected = "a number"
        else:
            good = isinstance(value, kind)
            expected = "a string"
        if not good:
            issues.append(Issue(shown, at(key), f"{where}: {key} must be {expected}, "
                                f"got {type(value).__name__}", True))
            ok = False
    return ok


def _check_refs(table: dict[str, Any], keys: tuple[str, ...], where: str,
                at: Callable[[str | None], int], shown: str, issues: list[Issue]) -> bool:
    """Every code/demo/compute reference of one table may be resolved (see ref_problem);
    a refused one is a fatal issue, so no loaded palace ever holds it."""
    ok = True
    for key in keys:
        value = table.get(key)
        for ref in value if isinstance(value, list) else [value] if value is not None else []:
            problem = ref_problem(ref, f"{where}: {key}")
            if problem is not None:
                issues.append(Issue(shown, at(key), problem, True))
                ok = False
    return ok


def _fill(value: Any, fill: bool) -> Any:
    if not fill:
        return value
    if isinstance(value, list):
        return tuple(fill_placeholders(v) for v in value)
    return fill_placeholders(value) if isinstance(value, str) else value


def _tupled(value: Any) -> Any:
    return tuple(value) if isinstance(value, list) else value


def parse_room(path: Path, issues: list[Issue], fill: bool = True) -> Room | None:
    """One room file → Room, appending its structural problems (fatal) to `issues`."""
    shown = display_path(path)
    data, lines = read_toml(path, issues)
    if data is None or lines is None:
        return None
    if not _typed(data, ROOM_FIELDS, "room", lines.top, shown, issues):
        return None
    room_id = data["id"]
    demos = data.get("demos", default_demos_module(room_id))
    if "demos" in data and ref_problem(f"{demos}:room", "demos module") is not None:
        issues.append(Issue(shown, lines.top("demos"), f"room {room_id}: demos {demos!r} must be "
                            "a module inside the project's packages "
                            f"({', '.join(p + '.' for p in CODE_PACKAGES)})", True))
        return None
    cards = []
    for ci, raw in enumerate(data["cards"]):
        where = f"card {raw.get('id', f'#{ci + 1}')!s}"
        if not _typed(raw, CARD_FIELDS, where, lambda k, ci=ci: lines.card(ci, k), shown, issues):
            continue
        _check_refs(raw, ("code", "demo"), where, lambda k, ci=ci: lines.card(ci, k), shown,
                    issues)
        for action in raw.get("actions", ()):
            if action not in CARD_ACTIONS:
                issues.append(Issue(shown, lines.card(ci, "actions"), f"{where}: unknown action "
                                    f"{action!r} (actions: {', '.join(CARD_ACTIONS)})", True))
        prompts = []
        for pi, praw in enumerate(raw.get("prompts", [])):
            at = functools.partial(lines.prompt, ci, pi)
            fallback = f"#{pi + 1} of {raw['id']}"
            pwhere = f"prompt {praw.get('id', fallback)!s}"
            if not _typed(praw, PROMPT_COMMON, pwhere, at, shown, issues):
                continue
            try:
                kind = kinds.get(praw["kind"])
            except KeyError:
                issues.append(Issue(shown, at("kind"), f"{pwhere}: unknown kind {praw['kind']!r} "
                                    f"(kinds: {', '.join(kinds.names())})", True))
                continue
            if not _typed(praw, {k: (t, True) for k, t in kind.fields.items()},
                          f"{pwhere} ({kind.name})", at, shown, issues):
                continue
            if not _check_refs(praw, ("code", "compute"), pwhere, at, shown, issues):
                continue
            own = set(Prompt.__dataclass_fields__) - {"card_id", "room_id", "line", "extra"}
            texts = set(TEXT_FIELDS) | kind.text_fields
            known = {k: _fill(v, fill and k in texts) for k, v in praw.items() if k in own}
            extra = tuple((k, _tupled(_fill(praw[k], fill and k in texts)))
                          for k in kind.fields if k not in own)
            prompts.append(Prompt(card_id=raw["id"], room_id=room_id, line=at("id"),
                                  extra=extra, **known))
        fields = {k: _fill(v, fill and k in TEXT_FIELDS) for k, v in raw.items()
                  if k in CARD_FIELDS and k != "prompts"}
        fields["code"] = tuple(raw.get("code", ()))
        fields["pegs"] = tuple(raw.get("pegs", ()))
        fields["actions"] = tuple(a for a in raw.get("actions", ()) if a in CARD_ACTIONS)
        cards.append(Card(room_id=room_id, prompts=tuple(prompts), source_file=shown,
                          line=lines.card(ci, "id"), **fields))
    return Room(id=room_id, name=_fill(data["name"], fill), number=data["number"],
                topic=_fill(data["topic"], fill), intro=_fill(data["intro"], fill),
                cards=tuple(cards), source_file=shown, demos=demos)


def parse_palace(root: Path, issues: list[Issue], fill: bool = True) -> Palace | None:
    """Parse palace.toml and every room it lists, appending each structural problem to `issues`.

    Returns the palace built from what could be parsed (None if palace.toml is unusable).
    """
    index_path = root / "palace.toml"
    shown = display_path(index_path)
    data, lines = read_toml(index_path, issues)
    if data is None or lines is None:
        return None
    spec = {"title": (str, True), "rooms": (list, True)}
    if not _typed(data, spec, "palace.toml", lines.top, shown, issues):
        return None
    rooms: list[Room] = []
    for room_id in data["rooms"]:
        if not SLUG.match(room_id):  # before any path is built from it
            issues.append(Issue(shown, lines.top("rooms"), f"room id {room_id!r} must be a "
                                "lowercase slug (letters, digits, dashes)", True))
            continue
        path = root / "rooms" / f"{room_id}.toml"
        if not path.is_file():
            issues.append(Issue(shown, lines.top("rooms"),
                                f"room {room_id!r} has no file {display_path(path)}", True))
            continue
        room = parse_room(path, issues, fill)
        if room is None:
            continue
        if room.id != room_id:
            issues.append(Issue(room.source_file, 1, f"room id {room.id!r} does not match its "
                                f"entry {room_id!r} in palace.toml", True))
        rooms.append(room)
    _check_unique(rooms, issues)
    return Palace(title=data["title"], rooms=tuple(rooms), root=str(root))


def _check_unique(rooms: list[Room], issues: list[Issue]) -> None:
    seen: dict[str, tuple[str, int]] = {}
    for room in rooms:
        for card in room.cards:
            for item_id, line in [(card.id, card.line)] + [(p.id, p.line) for p in card.prompts]:
                if item_id in seen:
                    first = seen[item_id]
                    issues.append(Issue(room.source_file, line, f"duplicate id {item_id!r} "
                                        f"(first at {first[0]}:{first[1]})", True))
                else:
                    seen[item_id] = (room.source_file, line)
