"""An answer with its working: '210*160 = 33600', 'max(0, −0.7) = 0', '0 (max(0, −0.7))',
'0.99^10 ≈ 0.904', '20% of 200 = 40', 'lr = 2.5e-4', 'the targets y = r + γ max Q(s′, a′)'.

The graders (text_grade.py) grade such an answer by its answer part, when the working agrees
with it: every side of an equation that holds a number gives the same one (rounded as people
round), a side that is only a name labels it, and a bracket after the answer that computes a
number computes that one ('0 (max(0, 0.7))' is wrong: its working gives 0.7).
"""

from __future__ import annotations

import re

from palace.review.answers import clean
from palace.review.numbers import arithmetic, call_value, read_number

# The answer, then a restatement or its working in brackets, one level of brackets inside it:
# '0.00025 (2.5e-4)', '0 (max(0, −0.7))'.
PAREN_TAIL = re.compile(r"^(.*\S)\s*\(((?:[^()]|\([^()]*\))*)\)\s*\.?$")


def working_disagrees(head: str, working: str) -> bool:
    """'0 (max(0, 0.7))': the working in the brackets computes another number than the head."""
    value, number = call_value(working), read_number(clean(head))
    if value is None:
        worked = equation_value(working)
        value = arithmetic(working) if worked is None else side_value(worked)
    return value is not None and number is not None and not any(  # '90.4 (0.99^10)' agrees
        agrees(value * scale, number.value) for scale in (1, 100, 0.01))


def agrees(worked: float, stated: float) -> bool:
    """A worked value and the figure stated for it, rounded as people round (0.6 %)."""
    return abs(worked - stated) <= 0.006 * abs(stated) + 1e-12


_PERCENT_OF = re.compile(r"^(.+?)\s*(?:%|percent)\s+of\s+(.+)$", re.IGNORECASE)
_LABEL_SIDE = re.compile(r"^[^\W\d][\w′'.\s]{0,24}$")  # 'lr', 'γ', 'batch size', 'ε'
# '10 × lr', 'lr * 10', '√(0.01 g²)', '|e| - 0.5': a computation over names, the working before
# its result
_FORMULA_SIDE = re.compile(r"^(?=[^=]*[^\W\d_])(?=[^=]*[×x·*/+^√-])[\w′'.\s()|×·*/+^√²-]{1,40}$|"
                           r"^\d+(?:\.\d+)?\s*[^\W\d_][\w′']{0,12}$")  # '10lr': 10 times lr


def side_value(side: str) -> float | None:
    if (m := _PERCENT_OF.match(side)) is not None:  # '20% of 200' is 40
        part, whole = read_number(m.group(1)), read_number(m.group(2))
        return None if part is None or whole is None else part.value * whole.value / 100
    if (value := call_value(side)) is not None:  # 'max(0, −0.7) = 0'
        return value
    number = read_number(side)
    return None if number is None else number.value


def equation_value(given: str) -> str | None:
    """'210*160 = 33600', '0.99^10 ≈ 0.904', '20% of 200 = 40', 'lr = 2.5e-4': the last
    number when every side that holds a number agrees; a side that is only a name (no digit)
    labels the number. None when a side is neither, or two numbers disagree."""
    sides = [side.strip() for side in re.split(r"≈|~=|=", given)]  # '0.99^10 ≈ 0.904' too
    if len(sides) < 2 or not all(sides):
        return None
    values = []
    for side in sides:
        value = side_value(side)
        if value is None and not (_LABEL_SIDE.match(side) or side is not sides[-1] and
                                  _FORMULA_SIDE.match(side)):
            return None
        values.append(value)
    if values[-1] is None:
        return None
    last = values[-1]
    if all(v is None or agrees(v, last) for v in values):
        return sides[-1]
    return None


# A name in words, then its formula: the words are the answer, the formula restates them.
NAMED_FORMULA = re.compile(r"^([^=\d]*[^\W\d_]{3}[^=\d]*?)\s*=(?!=)\s*(?=.*[^\W\d_])(\S.*)$")


def worked_each(given: str, count: int) -> list[float] | None:
    """'84*84 = 7056 and 4*7056 = 28224': an answer of `count` figures (split at 'and' or ';'),
    each with its working; the figures, or None when a part is not one worked figure."""
    parts = re.split(r"\s+and\s+|\s*;\s*", clean(given))
    if len(parts) != count or count < 2 or "=" not in given:
        return None
    values = []
    for part in parts:
        worked = equation_value(part)
        value = side_value(worked if worked is not None else part)
        if value is None:
            return None
        values.append(value)
    return values
