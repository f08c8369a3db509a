"""Grading an order prompt: the items as the numbers they were shown with, or by name."""

from __future__ import annotations

import re
from collections.abc import Sequence

from palace.review.answers import clean, key_words, normalise_text, similarity
from palace.review.verdicts import Grade

# Separators a learner may type between item names, strongest first: items themselves may
# contain commas or arrows, so only the strongest one present splits.
_ORDER_SEPARATORS = ("\n", ";", "|", "→", "->", "=>", ">", ",", " - ", " then ")
_ORDER_NUMBERS = re.compile(r"^[\d\s,;|>→\-–—=.:/+)(\[\]]+$")


def _name_score(part: str, name: str) -> float:
    """How well a typed part names an item: similar text, or its words all in the item
    (compared by their stems: 'observe' names 'The agent observes the current state'), each
    whole or as the start of one of the item's words."""
    words = key_words(part).split() or part.split()  # 'a' is a filler word, and an item
    name_words = set(key_words(name).split()) | set(name.split())
    # a word may be the start of the item's ('gray' for 'Grayscale', 'norm' for 'normalise')
    cover = sum(1 for w in words if w in name_words or len(w) >= 3 and any(
        n.startswith(w) for n in name_words)) / len(words) if words else 0.0
    return max(similarity(part, name), cover * 0.95)


# a symbol said by its name ('equals sign' for the "=" of an item), on both sides
_SYMBOL_NAMES = ((re.compile(r"\bequals?(?:\s+sign)?\b|(?<![<>!=])=(?!=)"), " equals "),
                 (re.compile(r"\bplus(?:\s+sign)?\b|\+"), " plus "))


def _spoken(text: str) -> str:
    for pattern, name in _SYMBOL_NAMES:
        text = pattern.sub(name, text)
    return normalise_text(text)


def _bare_names(typed: str, items: Sequence[str]) -> list[int] | None:
    """'state action reward next-state done' for 'state (s)', 'action (a)', …, 'next state
    (s′)', 'done': items named by their text without the bracket, one after another with
    nothing between them; the words split into those names, the longest first ('next state'
    before 'state'), with none left over, else None."""
    bare = [normalise_text(re.sub(r"\([^)]*\)", " ", item)).split() for item in items]
    if not all(bare):
        return None
    said = normalise_text(re.sub(r"(?<=[^\W\d_])[-_](?=[^\W\d_])", " ", typed)).split()
    sequence: list[int] = []
    at = 0
    while at < len(said):
        fits = [i for i, name in enumerate(bare) if said[at:at + len(name)] == name]
        if not fits:
            return None
        best = max(fits, key=lambda i: len(bare[i]))
        sequence.append(best)
        at += len(bare[best])
    return sequence if len(sequence) >= 2 else None


def _items_by_name(typed: str, items: Sequence[str]) -> list[int | None]:
    names = [_spoken(item) for item in items]
    text = _spoken(typed)
    # 'BCHW' or 'B C H W': each item by its first letter, where those letters are distinct.
    initials = [name[:1] for name in names]
    compact = text.replace(" ", "")
    if len(names) > 1 and len(set(initials)) == len(names) and len(compact) == len(names) and \
            compact.isalpha() and all(len(w) == 1 for w in text.split()) or (
            " " not in text and len(text) == len(names) and len(set(initials)) == len(names)
            and text.isalpha()):
        if sorted(compact) == sorted(initials):
            return [initials.index(letter) for letter in compact]
    # Every item written out in full: the order is where each one appears.
    positions = [text.find(name) if name else -1 for name in names]
    if names and all(p >= 0 for p in positions) and len(set(positions)) == len(names):
        return sorted(range(len(names)), key=positions.__getitem__)
    separator = next((sep for sep in _ORDER_SEPARATORS if sep in typed), None)
    if separator is None and (sequence := _bare_names(typed, items)) is not None:
        return list(sequence)
    parts = typed.split(separator) if separator else [typed]
    sequence: list[int | None] = []
    for part in parts[: len(names) * 2]:
        part_text = _spoken(part)
        if not part_text or not names:
            continue
        scores = [_name_score(part_text, name) for name in names]
        # a tie goes to the item the part starts: 'store' is 'store writes …', not 'fill stores …'
        best = max(range(len(names)), key=lambda i: (scores[i], names[i].startswith(part_text)))
        sequence.append(best if scores[best] >= 0.6 else None)
    return sequence


def _items_by_number(typed: str, n: int, shown_order: Sequence[int]) -> list[int | None] | None:
    """'3 1 2', '3-1-2', '3 > 1 > 2', '3→1→2', '3;1;2', '312': the shown numbers."""
    if not _ORDER_NUMBERS.match(typed):
        return None
    numbers = re.findall(r"\d+", typed)
    if len(numbers) == 1 and n <= 9 and len(numbers[0]) == n:
        numbers = list(numbers[0])  # '312' typed without spaces
    if sorted(numbers) != sorted(str(k) for k in range(1, n + 1)) and \
            not all(1 <= int(tok) <= n for tok in numbers if len(tok) < 6):
        return None  # not the shown numbers: maybe the items' own numbers ('84 20 9 7')
    return [shown_order[int(tok) - 1] if len(tok) < 6 and 1 <= int(tok) <= n else None
            for tok in numbers]


_VALUE = re.compile(r"(?<![\w.])\d+(?:\.\d+)?(?![\w.])")  # '20' in '20 (after conv1)', not in 'conv1'


def _items_by_value(typed: str, items: Sequence[str]) -> list[int | None] | None:
    """'84 20 9 7' for items '84 (the input frame)', '20 (after conv1)', …: where each item
    has its own number (the first one in its text, a different one for each item), a
    sequence of those numbers, and only those, is the order. (The shown numbers 1 to n are
    read first.)"""
    if not _ORDER_NUMBERS.match(typed):
        return None
    values = [float(m.group(0)) if (m := _VALUE.search(item)) else None for item in items]
    if None in values or len(set(values)) != len(values):
        return None
    typed_values = [float(tok) for tok in _VALUE.findall(typed)]
    if not typed_values or not set(typed_values) <= set(values):
        return None
    return [values.index(value) for value in typed_values]


def grade_order(items: Sequence[str], given: str, shown_order: Sequence[int] | None = None) -> Grade:
    """Items typed as the numbers they were shown with ('3 1 2') or by name ('a, b, c').

    `shown_order[k]` is the index (in the right order) of the item shown as number k+1.
    Right only when every item is in its place; the detail counts the ones that are.
    """
    n = len(items)
    shown_order = list(shown_order) if shown_order is not None else list(range(n))
    shown = " → ".join(items)
    typed = clean(given)
    if not typed:
        return Grade("wrong", shown, "no answer")
    sequence = _items_by_number(typed, n, shown_order)
    if sequence is None:
        sequence = _items_by_value(typed, items)
    if sequence is None:
        sequence = _items_by_name(typed, items)
    in_place = sum(1 for i, item in enumerate(sequence[:n]) if item == i)
    credit = in_place / n if n else 0.0
    detail = f"{in_place} of {n} in place"
    if len(sequence) != n:
        detail += f" (you gave {len(sequence)} items, there are {n})"
    if in_place == n and len(sequence) == n:
        return Grade("right", shown, detail, 1.0)
    return Grade("wrong", shown, detail, credit)
