"""Forms of a shape or tuple answer beside the bracketed one (parse_shape reads that).

- a note after the shape: '(6, 3): 6 states, 3 Q-values', '(4, 84, 84) uint8';
- a note before it: '6 values: torch.Size([6])';
- a mapping of the places 0 … n-1 to the tuple's values: '0→0, 1→3, 2→2' is (0, 3, 2).

The note may name the shape's sizes again (each one of the shape's; before the shape, in
words too: 'six values', where 'one per state' after it is no size) and a dtype; another
shape, a hedge ('or'), a size the shape lacks or a bracket in it and the answer is no shape. A
mapping must give each place 0 … n-1 once (a mapping from 1 … n is another reading: no shape).
"""

from __future__ import annotations

import re

from palace.review.answers import clean, parse_shape
from palace.review.numbers import read_number

_LEADING_SHAPE = re.compile(r"^\s*([\[(][\d\s,]+[\])])\s*[:,;-]?\s*(.*)$")
_TRAILING_SHAPE = re.compile(r"^(.*?)\s*[:=,;]\s*((?:torch\.Size\(\s*)?[\[(][\d\s,]+[\])]\)?)\s*$",
                             re.IGNORECASE)
_DIGITS = re.compile(r"(?<![\w.])\d+(?![\w.])")  # uint8's 8 is a name, not a figure
_PAIR = re.compile(r"\s*(\d+)\s*(?:→|->|=>|:|↦)\s*(-?\d+)\s*(?:[,;]|$)")


def _note_fits(note: str, typed: tuple[int, ...], number_words: bool = False) -> bool:
    if re.search(r"[\[\]()]|\bor\b|\d\s*[x×*]\s*\d", note, re.IGNORECASE):
        return False
    said = [int(n) for n in _DIGITS.findall(note)] + [  # and number words: 'six values'
        number.value for w in re.findall(r"[^\W\d_]+", note)
        if number_words and (number := read_number(w)) is not None]
    return all(n in typed for n in said)


def shape_with_note(given: str) -> tuple[int, ...] | None:
    """The shape of an answer that gives it with a note before or after it, else None."""
    text = clean(given)
    m = _LEADING_SHAPE.match(text)
    if m is not None and (typed := parse_shape(m.group(1))) is not None:
        return typed if _note_fits(m.group(2), typed) else None
    m = _TRAILING_SHAPE.match(text)
    if m is not None and m.group(1).strip() and (typed := parse_shape(m.group(2))) is not None:
        return typed if _note_fits(m.group(1), typed, number_words=True) else None
    return None


def mapped_tuple(given: str) -> tuple[int, ...] | None:
    """'0→0, 1→3, 2→2': the values of places 0 … n-1, each given once, in the places' order."""
    text = clean(given).strip().rstrip(".")
    pairs, at = {}, 0
    while at < len(text):
        m = _PAIR.match(text, at)
        if m is None or m.end() == at:
            return None
        key = int(m.group(1))
        if key in pairs:
            return None
        pairs[key] = int(m.group(2))
        at = m.end()
    if len(pairs) < 2 or sorted(pairs) != list(range(len(pairs))):
        return None
    return tuple(pairs[k] for k in range(len(pairs)))
