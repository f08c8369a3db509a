"""`palace check`: every problem in content/, each as `file:line: message`.

The loader (`palace.content.parse_palace`) reports what stops the palace from being built;
this module adds everything that keeps the cards true and complete: unknown keys (likely typos),
id forms, route numbers, code and demo references, cloze fragments against the live source,
`predict` functions that run, placeholders, pegs and the major system, and the palace's
minimums (6 cards per room, 3 prompts per card, every prompt kind used). What is particular to
a prompt kind is checked by the kind itself (`check` in palace/review/kinds/).
"""

from __future__ import annotations

import difflib
import importlib
import inspect
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from palace.content import (
    CARD_FIELDS,
    PLACEHOLDER,
    PROMPT_COMMON,
    ROOM_FIELDS,
    SLUG,
    TEXT_FIELDS,
    Issue,
    Palace,
    TomlLines,
    display_path,
    parse_palace,
    placeholder_problem,
    read_toml,
    ref_problem,
)
from palace.errors import PalaceError
from palace.live_code import live_source
from palace.major import PEG_IN_TEXT
from palace.review import kinds

MIN_CARDS_PER_ROOM = 6
MIN_PROMPTS_PER_CARD = 3
SLOW_PREDICT_S = 1.0  # predict functions run when a prompt is shown: above this, say so


@dataclass
class Report:
    issues: list[Issue]
    rooms: int
    cards: int
    prompts: int
    slow: list[tuple[str, float]] = field(default_factory=list)  # (compute ref, seconds)

    @property
    def ok(self) -> bool:
        return not self.issues

    def summary(self) -> str:
        counts = ", ".join(_plural(n, word) for n, word in
                           ((self.rooms, "room"), (self.cards, "card"), (self.prompts, "prompt")))
        if self.ok:
            return f"{counts}: ok"
        return f"{counts}: {_plural(len(self.issues), 'error')}"


def _plural(count: int, word: str) -> str:
    return f"{count} {word}{'' if count == 1 else 's'}"


def check_content(root: Path) -> Report:
    """Check the content folder `root`; the report holds every issue, sorted by file and line."""
    if not (root / "palace.toml").is_file():
        raise PalaceError(f"{display_path(root)}: not a content folder (no palace.toml)")
    issues: list[Issue] = []
    palace = parse_palace(root, issues, fill=False)
    checker = _Checker(root, issues)
    if palace is not None:
        checker.check_palace_file()
        checker.check_rooms(palace)
    checker.check_major()
    if (root / "workshop").is_dir():  # the Workshop's exercises: palace/workshop/validate.py
        from palace.workshop.validate import check_workshop

        check_workshop(root, palace, issues)
    unique = {(i.path, i.line, i.message): i for i in issues}
    ordered = sorted(unique.values(), key=lambda i: (i.path, i.line))
    cards = sum(len(r.cards) for r in palace.rooms) if palace else 0
    prompts = sum(len(c.prompts) for r in palace.rooms for c in r.cards) if palace else 0
    slow = sorted(checker.slow, key=lambda item: -item[1])
    return Report(ordered, len(palace.rooms) if palace else 0, cards, prompts, slow)


def _unknown_keys(table: dict[str, Any], known: set[str], where: str,
                  at: Callable[[str | None], int], shown: str, issues: list[Issue]) -> None:
    for key in table:
        if key not in known:
            near = difflib.get_close_matches(key, sorted(known), n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else " (a typo?)"
            issues.append(Issue(shown, at(key), f"{where}: unknown key {key!r}{hint}"))


def foreign_function(ref: str) -> str | None:
    """A compute reference must name a function defined in its own module: one merely imported
    there (`palace.x:os.getcwd`, `palace.x:tempfile.mkdtemp`) is refused before it is called."""
    from palace.live_code import resolve_ref

    module_name, _, qualname = ref.partition(":")
    func = resolve_ref(ref, what="compute")
    if not inspect.isfunction(func) or func.__module__ != module_name \
            or func.__qualname__ != qualname:
        return (f"compute {ref} is not a function defined in {module_name} "
                "(only the module's own functions are run)")
    return None


class _Checker:
    def __init__(self, root: Path, issues: list[Issue]) -> None:
        self.root = root
        self.issues = issues
        self._sources: dict[str, str | None] = {}
        self.kinds_used: set[str] = set()
        self.major_pegs: dict[str, str] | None = None
        self._ref_errors: dict[str, str] = {}
        self.slow: list[tuple[str, float]] = []

    def add(self, path: str, line: int, message: str) -> None:
        self.issues.append(Issue(path, line, message))

    def source(self, ref: str, path: str, line: int) -> str | None:
        """Live source of a code ref, reporting a dangling one once per place."""
        if ref_problem(ref) is not None:
            return None  # outside the project's packages: never imported (the loader said so)
        if ref not in self._sources:
            try:
                self._sources[ref] = live_source(ref)
            except PalaceError as exc:
                self._sources[ref] = None
                self._ref_errors[ref] = str(exc)
            except Exception as exc:  # importing the module itself failed
                self._sources[ref] = None
                self._ref_errors[ref] = f"code reference {ref!r}: import failed: {type(exc).__name__}: {exc}"
        if self._sources[ref] is None:
            self.add(path, line, self._ref_errors[ref])
        return self._sources[ref]

    # ------------------------------------------------------------ palace.toml and rooms

    def check_palace_file(self) -> None:
        path = self.root / "palace.toml"
        data, lines = read_toml(path, [])
        if data is None or lines is None:
            return
        shown = display_path(path)
        _unknown_keys(data, {"title", "rooms"}, "palace.toml", lines.top, shown, self.issues)
        listed = set(data.get("rooms", []))
        if len(listed) != len(data.get("rooms", [])):
            self.add(shown, lines.top("rooms"), "a room is listed twice in rooms")
        rooms_dir = self.root / "rooms"
        for extra in sorted(rooms_dir.glob("*.toml")) if rooms_dir.is_dir() else []:
            if extra.stem not in listed:
                self.add(display_path(extra), 1, f"room file is not listed in {shown} rooms")

    def check_rooms(self, palace: Palace) -> None:
        data, _ = read_toml(self.root / "palace.toml", [])
        route = [r for r in (data or {}).get("rooms", []) if isinstance(r, str)]
        for room in palace.rooms:
            position = route.index(room.id) + 1 if room.id in route else 0
            path = self.root / "rooms" / f"{room.id}.toml"
            data, lines = read_toml(path, [])
            if data is None or lines is None:
                continue
            shown = display_path(path)
            if room.number != position:
                self.add(shown, lines.top("number"), f"room {room.id}: number is {room.number}, "
                         f"but it is room {position} on the route in palace.toml")
            _unknown_keys(data, set(ROOM_FIELDS), f"room {room.id}", lines.top, shown, self.issues)
            self.check_text(data, lines.top, shown)
            cards = [c for c in data.get("cards", []) if isinstance(c, dict)]
            if len(cards) < MIN_CARDS_PER_ROOM:
                self.add(shown, lines.top("id"), f"room {room.id} has {len(cards)} cards; "
                         f"at least {MIN_CARDS_PER_ROOM} are needed")
            for ci, card in enumerate(cards):
                self.check_card(room.id, ci, card, lines, shown)
        unused = [k for k in kinds.names() if k not in self.kinds_used]
        if unused and palace.rooms:
            self.add(display_path(self.root / "palace.toml"), 1,
                     f"prompt kind{'s' if len(unused) > 1 else ''} never used: {', '.join(unused)}")

    def check_text(self, table: dict[str, Any], at: Callable[[str | None], int], shown: str,
                   kind_text: frozenset[str] = frozenset()) -> None:
        """Placeholders in the text fields (and a prompt kind's `kind_text`) are known;
        required text is not blank."""
        for key, value in table.items():
            if key not in TEXT_FIELDS and key not in kind_text:
                continue
            texts = value if isinstance(value, list) else [value]
            for text in texts:
                if not isinstance(text, str):
                    continue
                for match in PLACEHOLDER.finditer(text):
                    problem = placeholder_problem(match)
                    if problem:
                        self.add(shown, at(key), problem)
                if key in ("name", "topic", "intro", "object", "concept", "story", "meaning", "why",
                           "question") \
                        and not text.strip():
                    self.add(shown, at(key), f"{key} is empty")

    def check_card(self, room_id: str, ci: int, card: dict[str, Any], lines: TomlLines,
                   shown: str) -> None:
        def at(key: str | None) -> int:
            return lines.card(ci, key)

        card_id = card.get("id")
        if not isinstance(card_id, str):
            return  # the loader reported it
        _unknown_keys(card, set(CARD_FIELDS), f"card {card_id}", at, shown, self.issues)
        if not (card_id.startswith(room_id + ".") and SLUG.match(card_id[len(room_id) + 1:])):
            self.add(shown, at("id"), f"card id {card_id!r} must be '{room_id}.<slug>' "
                     "(lowercase letters, digits, dashes)")
        self.check_text(card, at, shown)
        code = card.get("code", [])
        if code == []:
            self.add(shown, at("code" if "code" in card else "id"),
                     f"card {card_id}: no code reference (every card points at its live code)")
        for ref in code if isinstance(code, list) else []:
            if isinstance(ref, str):
                self.source(ref, shown, at("code"))
        demo_ref = card.get("demo")
        if isinstance(demo_ref, str):
            self.check_demo(demo_ref, shown, at("demo"))
        for number in card.get("pegs", []) if isinstance(card.get("pegs"), list) else []:
            if isinstance(number, str) and number not in self.pegs():
                self.add(shown, at("pegs"), f"card {card_id}: peg {number!r} is not in major.toml")
        self.check_peg_links(card_id, card, at, shown)
        prompts = [p for p in card.get("prompts", []) if isinstance(p, dict)]
        if len(prompts) < MIN_PROMPTS_PER_CARD:
            self.add(shown, at("id"), f"card {card_id} has {len(prompts)} prompts; "
                     f"at least {MIN_PROMPTS_PER_CARD} are needed")
        for pi, prompt in enumerate(prompts):
            self.check_prompt(card_id, card, ci, pi, prompt, lines, shown)

    def check_peg_links(self, card_id: str, card: dict[str, Any], at: Callable, shown: str) -> None:
        """A peg written into the card's text ("fire (84)") is listed in its `pegs`."""
        from palace.major import word_to_number

        listed = card.get("pegs") if isinstance(card.get("pegs"), list) else []
        for key in ("story", "meaning", "why", "paper_check"):
            text = card.get(key)
            if not isinstance(text, str):
                continue
            for word, number in PEG_IN_TEXT.findall(text):
                lowered = word.lower()
                decodes = {word_to_number(lowered), word_to_number(lowered.removesuffix("s"))}
                if number in decodes and number not in listed and number in self.pegs():
                    self.add(shown, at(key), f"card {card_id}: {key} uses the peg {word!r} "
                             f"({number}); list \"{number}\" in its pegs")

    def check_demo(self, ref: str, shown: str, line: int) -> None:
        from palace.demos.base import get_demo

        if ref_problem(ref) is not None:
            return  # never imported; the loader reported it
        try:
            get_demo(ref)
        except PalaceError as exc:
            self.add(shown, line, str(exc))
        except Exception as exc:
            self.add(shown, line, f"demo reference {ref!r}: import failed: {type(exc).__name__}: {exc}")

    def check_prompt(self, card_id: str, card: dict[str, Any], ci: int, pi: int,
                     prompt: dict[str, Any], lines: TomlLines, shown: str) -> None:
        def at(key: str | None) -> int:
            return lines.prompt(ci, pi, key)

        prompt_id, kind = prompt.get("id"), prompt.get("kind")
        if not isinstance(prompt_id, str):
            return  # the loader reported it
        if not (prompt_id.startswith(card_id + ".") and SLUG.match(prompt_id[len(card_id) + 1:])):
            self.add(shown, at("id"), f"prompt id {prompt_id!r} must be '{card_id}.<slug>'")
        if not isinstance(kind, str) or kind not in kinds.names():
            return  # the loader reported it
        self.kinds_used.add(kind)
        where = f"prompt {prompt_id}"
        spec = kinds.get(kind)
        _unknown_keys(prompt, set(PROMPT_COMMON) | set(spec.fields), f"{where} ({kind})",
                      at, shown, self.issues)
        self.check_text(prompt, at, shown, spec.text_fields)
        spec.check(self, where, card, prompt, at, shown)
        self.check_grading_fields(where, kind, prompt, at, shown)

    def check_grading_fields(self, where: str, kind_name: str, prompt: dict,
                             at: Callable, shown: str) -> None:
        """traps, accept and tolerance (a number's relative tolerance) only on the kinds that
        take them (`takes_traps`…), and no trap that is a right answer."""
        from palace.review.answers import normalise_text

        kind = kinds.get(kind_name)

        def taking(flag: str) -> list[str]:
            return [k.name for k in kinds.all_kinds() if getattr(k, flag)]

        traps, accept, tolerance = (prompt.get(k) for k in ("traps", "accept", "tolerance"))
        if accept is not None and not kind.takes_accept:
            self.add(shown, at("accept"), f"{where}: accept is for "
                     f"{kinds.joined(taking('takes_accept'), 'or')} prompts (recall lists its "
                     "answers)")
        if traps is not None and not kind.takes_traps:
            self.add(shown, at("traps"), f"{where}: traps are for "
                     f"{kinds.joined(taking('takes_traps'))} prompts (a wrong option is "
                     "already a trap)")
        if tolerance is not None and (not kind.takes_tolerance or not
                                      isinstance(tolerance, int | float) or
                                      not 0 <= tolerance < 0.5):
            self.add(shown, at("tolerance"), f"{where}: tolerance is a relative tolerance "
                     f"0 <= t < 0.5 for a {kinds.joined(taking('takes_tolerance'), 'or')} number")
        rank = prompt.get("rank")
        if rank is not None and (not kind.takes_rank or isinstance(rank, bool) or
                                 not isinstance(rank, int) or not 1 <= rank <= 8):
            self.add(shown, at("rank"), f"{where}: rank is the number of dims (1-8) of the "
                     f"tensors a {kinds.joined(taking('takes_rank'), 'or')} prompt's dims count")
        def listed(value: Any) -> list[Any]:  # a wrong type is the loader's to report
            return value if isinstance(value, list) else []

        right = kind.right_answers(prompt) + [a for a in listed(accept) if isinstance(a, str)]
        for trap in listed(traps):
            if not isinstance(trap, str) or not trap.strip():
                self.add(shown, at("traps"), f"{where}: a trap is blank")
            elif normalise_text(trap) in {normalise_text(a) for a in right}:
                self.add(shown, at("traps"), f"{where}: trap {trap!r} is also a right answer")

    def import_engines(self) -> None:
        """Start torch and gymnasium once, so their start-up is not timed as a slow predict.

        torch imports its compiler (`torch._dynamo`, about 4 CPU-s here) the first time any
        optimizer is built, so one throwaway optimizer is built here too; otherwise the first
        predict that trains was reported slow for that import.
        """
        if not getattr(self, "_engines_imported", False):
            self._engines_imported = True
            for name in ("torch", "gymnasium"):
                try:
                    importlib.import_module(name)
                except ImportError:
                    pass
            torch = sys.modules.get("torch")
            if torch is not None:
                torch.optim.SGD([torch.zeros(1, requires_grad=True)], lr=0.0)

    # ------------------------------------------------------------ major.toml

    def pegs(self) -> dict[str, str]:
        if self.major_pegs is None:
            data, _ = read_toml(self.root / "major.toml", [])
            pegs = (data or {}).get("pegs")
            from palace.major import ALL_NUMBERS

            pegs = pegs if isinstance(pegs, dict) else {}
            self.major_pegs = {str(k): v for k, v in pegs.items() if str(k) in ALL_NUMBERS}
        return self.major_pegs

    def check_major(self) -> None:
        from palace.major import ALL_NUMBERS, word_to_number

        path = self.root / "major.toml"
        data, lines = read_toml(path, self.issues)
        if data is None or lines is None:
            return
        shown = display_path(path)
        _unknown_keys(data, {"rules", "pegs"}, "major.toml", lines.top, shown, self.issues)
        rules, pegs = data.get("rules"), data.get("pegs")
        if not isinstance(rules, dict) or not isinstance(pegs, dict):
            self.add(shown, 1, "major.toml needs a [rules] and a [pegs] table")
            return

        def line_of(table: str, key: str) -> int:
            section = next((n for n, name in lines.headers if name == table), 1)
            end = next((n for n, _ in lines.headers if n > section), len(lines.lines) + 1)
            return lines._key_in(section, end, key)

        for digit in (str(d) for d in range(10)):
            if not str(rules.get(digit, "")).strip():
                self.add(shown, line_of("rules", digit), f"rules: no consonant sounds for digit {digit}")
        for key in rules:
            if key not in {str(d) for d in range(10)}:
                self.add(shown, line_of("rules", key), f"rules: {key!r} is not a digit 0..9")
        missing = [n for n in ALL_NUMBERS if n not in pegs]
        if missing:
            shown_missing = ", ".join(missing[:10]) + (" …" if len(missing) > 10 else "")
            self.add(shown, line_of("pegs", None), f"pegs: {len(missing)} numbers have no peg "
                     f"word: {shown_missing}")
        for number, word in pegs.items():
            line = line_of("pegs", number)
            if number not in ALL_NUMBERS:
                self.add(shown, line, f"pegs: {number!r} is not a number 0..9 or 00..99")
            elif not isinstance(word, str) or not word.strip():
                self.add(shown, line, f"pegs: {number} needs a peg word (a string)")
            elif word_to_number(word) != number:
                self.add(shown, line, f"pegs: {word!r} decodes to {word_to_number(word) or 'nothing'!r} "
                         f"by the consonant rules, not {number!r}")
