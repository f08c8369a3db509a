"""Graders: one per prompt kind, each turns a typed answer into right / close / wrong.

A grader never raises on what a learner can type (empty, 10,000 characters, control
characters, emoji, right-to-left text): input is cleaned and capped before it is compared.
Everything a grader needs beyond the prompt (a computed value, the shown order of items, the
major-system decoder) is passed in, so the graders stay pure and fast.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from palace.review.answers import (  # noqa: F401 - re-exported: graders.clean etc.
    MAX_ANSWER_CHARS,
    Verdict,
    char_diff,
    clean,
    compare_numbers,
    format_value,
    is_shape,
    normalise_text,
    parse_number,
    parse_shape,
    similarity,
)

CLOSE_RATIO = 0.8  # text similarity (difflib ratio) above which a miss counts as a near miss

SUGGESTED_RATING: dict[str, int] = {"wrong": 1, "close": 2, "right": 3}  # Again / Hard / Good


@dataclass(frozen=True)
class Grade:
    """The outcome of grading one answer.

    `diff` is a sequence of (op, text) with op "=" (same), "-" (expected but missing), "+"
    (typed but not expected), set for near misses so the screen can show what differed.
    """

    verdict: Verdict
    expected: str
    detail: str = ""
    credit: float = 0.0
    diff: tuple[tuple[str, str], ...] = field(default=())

    @property
    def right(self) -> bool:
        return self.verdict == "right"

    @property
    def suggested_rating(self) -> int:
        """The fsrs rating the screen preselects: wrong ⇒ Again, close ⇒ Hard, right ⇒ Good."""
        return SUGGESTED_RATING[self.verdict]


def _text_grade(given: str, accepted: Sequence[str], shown: str) -> Grade:
    """Grade against accepted texts (numbers numerically, the rest normalised)."""
    if not clean(given):
        return Grade("wrong", shown, "no answer")
    given_number = parse_number(given)
    given_text = normalise_text(given)
    best: tuple[float, str, str] = (0.0, "", shown)  # (ratio, accepted normalised, accepted)
    near_number = False
    for answer in accepted:
        expected_number = parse_number(answer)
        if given_number is not None and expected_number is not None:
            verdict = compare_numbers(given_number, expected_number)
            if verdict == "right":
                return Grade("right", shown, credit=1.0)
            near_number = near_number or verdict == "close"
            continue
        expected_text = normalise_text(answer)
        if expected_text and given_text == expected_text:
            return Grade("right", shown, credit=1.0)
        ratio = similarity(given_text, expected_text)
        if ratio > best[0]:
            best = (ratio, expected_text, answer)
    if near_number:
        return Grade("close", shown, "a near number", credit=0.5)
    if best[0] >= CLOSE_RATIO:
        return Grade("close", shown, "almost", credit=0.5, diff=char_diff(given_text, best[1]))
    return Grade("wrong", shown)


# ---------------------------------------------------------------- one grader per kind


def grade_recall(answers: Sequence[str], given: str) -> Grade:
    shown = answers[0] if answers else ""
    return _text_grade(given, answers, shown)


def option_letter(index: int) -> str:
    return chr(ord("a") + index)


_LETTER = re.compile(r"^\(?([a-z])\s*[).:]?$")
_LETTER_PREFIX = re.compile(r"^\(?[a-z]\s*[).:]\s+")


def grade_choice(options: Sequence[str], answer: str, given: str) -> Grade:
    """The right option's letter or its text; the expected shown is 'b) text'."""
    right_index = ord(answer.strip().lower()[:1] or "?") - ord("a")
    right_text = options[right_index] if 0 <= right_index < len(options) else ""
    shown = f"{answer.strip().lower()}) {right_text}"
    typed = clean(given).casefold()
    if not typed:
        return Grade("wrong", shown, "no answer")
    if m := _LETTER.match(typed):
        index = ord(m.group(1)) - ord("a")
        if index == right_index:
            return Grade("right", shown, credit=1.0)
        if 0 <= index < len(options):
            return Grade("wrong", shown, f"you chose {m.group(1)}) {options[index]}")
        # not a letter of an option: maybe a one-letter option text, read on
    typed_text = normalise_text(_LETTER_PREFIX.sub("", typed))
    for index, option in enumerate(options):
        if typed_text and typed_text == normalise_text(option):
            if index == right_index:
                return Grade("right", shown, credit=1.0)
            return Grade("wrong", shown, f"you chose {option_letter(index)}) {option}")
    expected_text = normalise_text(right_text)
    if similarity(typed_text, expected_text) >= CLOSE_RATIO:
        return Grade("close", shown, "almost", 0.5, char_diff(typed_text, expected_text))
    return Grade("wrong", shown)


# Separators a learner may type between item names, strongest first: items themselves may
# contain commas or arrows, so only the strongest one present splits.
_ORDER_SEPARATORS = ("\n", ";", "|", "→", "->", ">", ",")


def _name_score(part: str, name: str) -> float:
    """How well a typed part names an item: similar text, or its words all in the item."""
    words = part.split()
    cover = sum(1 for w in words if w in name.split()) / len(words) if words else 0.0
    return max(similarity(part, name), cover * 0.95)


def _items_by_name(typed: str, items: Sequence[str]) -> list[int | None]:
    names = [normalise_text(item) for item in items]
    text = normalise_text(typed)
    # Every item written out in full: the order is where each one appears.
    positions = [text.find(name) if name else -1 for name in names]
    if names and all(p >= 0 for p in positions) and len(set(positions)) == len(names):
        return sorted(range(len(names)), key=positions.__getitem__)
    separator = next((sep for sep in _ORDER_SEPARATORS if sep in typed), None)
    parts = typed.split(separator) if separator else [typed]
    sequence: list[int | None] = []
    for part in parts[: len(names) * 2]:
        part_text = normalise_text(part)
        if not part_text or not names:
            continue
        scores = [_name_score(part_text, name) for name in names]
        best = max(range(len(names)), key=scores.__getitem__)
        sequence.append(best if scores[best] >= 0.6 else None)
    return sequence


def grade_order(items: Sequence[str], given: str, shown_order: Sequence[int] | None = None) -> Grade:
    """Items typed as the numbers they were shown with ('3 1 2') or by name ('a, b, c').

    `shown_order[k]` is the index (in the right order) of the item shown as number k+1.
    Partial credit: the share of positions that hold the right item.
    """
    n = len(items)
    shown_order = list(shown_order) if shown_order is not None else list(range(n))
    shown = " → ".join(items)
    typed = clean(given)
    if not typed:
        return Grade("wrong", shown, "no answer")
    sequence: list[int | None] = []
    numbers = typed.replace(",", " ").split()
    if all(tok.isdigit() for tok in numbers) and numbers:
        if len(numbers) == 1 and n <= 9 and len(numbers[0]) == n:
            numbers = list(numbers[0])  # '312' typed without spaces
        for tok in numbers:
            k = int(tok) - 1 if len(tok) < 6 else -1
            sequence.append(shown_order[k] if 0 <= k < n else None)
    else:
        sequence = _items_by_name(typed, items)
    in_place = sum(1 for i, item in enumerate(sequence[:n]) if item == i)
    credit = in_place / n if n else 0.0
    detail = f"{in_place} of {n} in place"
    if len(sequence) != n:
        detail += f" (you gave {len(sequence)} items, there are {n})"
    if in_place == n and len(sequence) == n:
        return Grade("right", shown, detail, 1.0)
    if credit >= 0.5:
        return Grade("close", shown, detail, credit)
    return Grade("wrong", shown, detail, credit)


def _squash(text: str) -> str:
    return "".join(text.split())


def grade_cloze(fragment: str, given: str) -> Grade:
    """The hidden fragment of the live source; whitespace never counts, case does."""
    typed = _squash(clean(given))
    expected = _squash(fragment)
    if not typed:
        return Grade("wrong", fragment, "no answer")
    if typed == expected:
        return Grade("right", fragment, credit=1.0)
    if typed.casefold() == expected.casefold():
        return Grade("close", fragment, "check the case", 0.5, char_diff(typed, expected))
    if similarity(typed, expected) >= CLOSE_RATIO:
        return Grade("close", fragment, "almost", 0.5, char_diff(typed, expected))
    return Grade("wrong", fragment)


def grade_predict(expected: Any, given: str) -> Grade:
    """Against the value computed by running project code (a shape, a number, text or bool)."""
    if hasattr(expected, "item") and getattr(expected, "ndim", 0) == 0:
        expected = expected.item()  # a 0-d tensor or numpy scalar
    if is_shape(expected):
        shape = tuple(int(v) for v in expected)
        shown = format_value(shape)
        typed = parse_shape(given)
        if typed is None:
            return Grade("wrong", shown, "not a shape" if clean(given) else "no answer")
        if typed == shape:
            return Grade("right", shown, credit=1.0)
        if len(typed) == len(shape) and (
            sorted(typed) == sorted(shape) or sum(a != b for a, b in zip(typed, shape, strict=True)) == 1
        ):
            return Grade("close", shown, "one dimension off or in the wrong place", 0.5)
        return Grade("wrong", shown)
    if isinstance(expected, bool):
        truthy = {"yes", "true", "y", "1"} if expected else {"no", "false", "n", "0"}
        shown = "yes" if expected else "no"
        typed = normalise_text(given)
        if not typed:
            return Grade("wrong", shown, "no answer")
        return Grade("right", shown, credit=1.0) if typed in truthy else Grade("wrong", shown)
    shown = format_value(expected)
    if isinstance(expected, int | float):
        return _text_grade(given, [repr(float(expected))], shown)
    return _text_grade(given, [shown], shown)


def grade_peg(
    number: str,
    direction: str,
    palace_word: str,
    given: str,
    word_to_number: Callable[[str], str],
) -> Grade:
    """Major-system pegs. to_word: any word whose consonants spell the number is right (the
    palace's own word is shown); to_number: the digits of the palace's word, exactly ('01' ≠ '1')."""
    if direction == "to_number":
        typed = "".join(clean(given).split())
        if not typed:
            return Grade("wrong", number, "no answer")
        if typed == number:
            return Grade("right", number, credit=1.0)
        if typed.isdigit() and len(typed) < 6 and int(typed) == int(number):
            return Grade("close", number, f"{typed} and {number} are different pegs", 0.5)
        return Grade("wrong", number, f"{palace_word} spells {number}")
    shown = palace_word
    typed = clean(given)
    if not typed:
        return Grade("wrong", shown, "no answer")
    if normalise_text(typed) == normalise_text(palace_word):
        return Grade("right", shown, credit=1.0)
    try:
        spelled = word_to_number(typed)
    except ValueError:
        spelled = ""
    if spelled == number:
        return Grade("right", shown, f"your own peg spells {number}; the palace uses {palace_word}", 1.0)
    if similarity(normalise_text(typed), normalise_text(palace_word)) >= CLOSE_RATIO:
        return Grade("close", shown, "almost", 0.5, char_diff(normalise_text(typed), palace_word))
    detail = f"{typed[:40]} spells {spelled}" if spelled else f"{typed[:40]} spells no number"
    return Grade("wrong", shown, detail)


# ---------------------------------------------------------------- dispatch


def grade(
    prompt: Any,
    given: str,
    *,
    expected_value: Any = None,
    shown_order: Sequence[int] | None = None,
    palace_word: str | None = None,
    word_to_number: Callable[[str], str] | None = None,
) -> Grade:
    """Grade `given` for `prompt` (any object with the Prompt fields of docs/CONTENT.md)."""
    kind = prompt.kind
    if kind == "recall":
        return grade_recall(list(prompt.answers or []), given)
    if kind == "choice":
        return grade_choice(list(prompt.options or []), prompt.answer or "", given)
    if kind == "order":
        return grade_order(list(prompt.items or []), given, shown_order)
    if kind == "cloze":
        return grade_cloze(prompt.fragment or "", given)
    if kind == "predict":
        return grade_predict(expected_value, given)
    if kind == "peg":
        if word_to_number is None or palace_word is None:
            raise ValueError("a peg prompt needs palace_word and word_to_number")
        return grade_peg(str(prompt.number), prompt.direction or "to_word", palace_word, given,
                         word_to_number)
    raise ValueError(f"prompt {getattr(prompt, 'id', '?')}: unknown kind {kind!r}")
