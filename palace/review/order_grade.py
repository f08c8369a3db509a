"""Grading an order prompt: the items as the numbers they were shown with, or by name."""

from __future__ import annotations

import re
from collections.abc import Sequence
from itertools import permutations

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
    name_keys = key_words(name).split()
    # 'zero_grad' and 'loss.backward' name their parts ('zero', 'backward') too
    name_words = set(name_keys) | set(name.split()) | set(re.split(r"[_.\s]+", name)) - {""}

    def named(w: str) -> bool:  # the start of the item's word ('gray' for 'Grayscale'), or
        return w in name_words or len(w) >= 3 and any(n.startswith(w) for n in name_words) \
            or len(w) >= 5 and any(len(n) >= 4 and w.startswith(n) for n in name_words)
        # the item's word is the start of it ('gradients' for 'zero_grad')

    cover = sum(1 for w in words if named(w)) / len(words) if words else 0.0
    score = max(similarity(part, name), cover * 0.95)
    if words and name_keys and words[0] == name_keys[0] and cover >= 0.5:
        score = max(score, 0.96)  # 'store the transition' is 'store writes …', not 'fill stores …'
    return score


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
    if "n" not in initials and "b" in initials and "batch" in names[initials.index("b")]:
        compact = compact.replace("n", "b")  # NCHW: PyTorch's docs write the batch as N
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
    table: list[list[float]] = []
    for part in parts[: len(names) * 2]:
        part_text = _spoken(_STEP_WORD.sub("", part))  # ', then gather': the item is 'gather'
        if not part_text or not names:
            continue
        scores = [_name_score(part_text, name) for name in names]
        # a tie goes to the item the part starts: 'store' is 'store writes …', not 'fill stores …'
        best = max(range(len(names)), key=lambda i: (scores[i], names[i].startswith(part_text)))
        sequence.append(best if scores[best] >= 0.6 else None)
        table.append(scores)
    return _by_elimination(_left_by_words(sequence, table, len(names)), len(names))


def _left_by_words(sequence: list[int | None], table: list[list[float]],
                   n: int) -> list[int | None]:
    """'see state -> pick action -> env step -> reward + new state': parts that name no item
    clearly (`table[k]`: part k's score for each item), as many as the items no other part
    names, each put on one of those items by the one best matching of them all (every pair
    sharing a word at least, the best clearly better than the next: else they stay unnamed).
    A part that names an item clearly keeps it, so a wrong order stays wrong."""
    named = [item for item in sequence if item is not None]
    unnamed = [k for k, item in enumerate(sequence) if item is None]
    if len(sequence) != n or len(set(named)) != len(named) or not 2 <= len(unnamed) <= 7:
        return sequence
    left = sorted(set(range(n)) - set(named))
    totals = sorted(((sum(table[k][i] for k, i in zip(unnamed, order, strict=True)), order)
                     for order in permutations(left)), reverse=True)
    best, order = totals[0]
    if totals[1][0] > best - _CLEARLY or any(
            table[k][i] < _SHARES_A_WORD for k, i in zip(unnamed, order, strict=True)):
        return sequence
    placed = dict(zip(unnamed, order, strict=True))
    return [placed.get(k, item) for k, item in enumerate(sequence)]


_CLEARLY = 0.05  # how much better the best matching of the unnamed parts must be
_SHARES_A_WORD = 0.3  # a part's score for an item it shares a word with, at least


# Words that only say a step comes next, before an item's name in a list of steps
# ('first', 'next' and 'last' only with a comma or colon after them: 'next state' is an item)
_STEP_WORD = re.compile(r"^\s*(?:(?:(?:and\s+)?then|firstly|finally|lastly|after\s+that|"
                        r"afterwards)\b|(?:first|next|last)\s*[,:])[\s,:]*", re.IGNORECASE)


def _by_elimination(sequence: list[int | None], n: int) -> list[int | None]:
    """'forward pass, unsqueeze the actions, gather, squeeze': every part but one names an
    item, each a different one, so the part left over ('forward pass', the step in other
    words) is the item left over. The order is what is graded: the items are on screen, and
    the parts placed by name keep their places (a wrong order stays wrong)."""
    named = [item for item in sequence if item is not None]
    if len(sequence) != n or len(named) != n - 1 or len(set(named)) != n - 1 or n < 3:
        return sequence
    (left,) = set(range(n)) - set(named)
    return [left if item is None else item for item in sequence]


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
