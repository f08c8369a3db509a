"""An answer that bounds a quantity the option says can pass that bound: the opposite claim.

'Returns are always between 0 and 1' uses the words of 'Q-values are returns: they can be
negative or above 1, …' (returns, 1) and says the opposite of it. A word bag cannot see that
'between 0 and 1' rules out 'above 1', so this reads the range claims of both texts:

- a quantity that can pass a number: 'above 1', 'over 1', 'greater than 1', 'exceeds 1',
  'bigger than one' (up), 'negative', 'below 0', 'less than 0' (down);
- a bound: 'between 0 and 1', 'in [0, 1]', 'within 0 and 1', 'at most 1', 'never above 1',
  'no more than 1' (an upper bound), 'never negative', 'can't be negative', 'non-negative',
  'always positive', 'at least 0' (a lower bound).

The two conflict when one says the quantity can pass a number in one direction and the other
bounds it at or inside that number in the same direction ('above 1' and 'at most 1';
'negative' and 'never negative'). A clause with a negation of its own is read only through the
bound phrases above ('not bounded to [0, 1]' bounds nothing), so the check stays conservative.
"""

from __future__ import annotations

import re

from palace.review.answers import clean
from palace.review.numbers import read_number

_NUMBER = r"([-−+]?\d+(?:\.\d+)?|zero|one|two|ten|a hundred)"
_CLAUSES = re.compile(r"[;:,.!?]\s|[;:!?]|\b(?:but|while|whereas|so|because|since)\b",
                      re.IGNORECASE)
_NEGATION = re.compile(r"\b(?:no|not|never|cannot|without|nor)\b|n't\b", re.IGNORECASE)
_NEVER = r"(?:never|not|n't|cannot|can\s+not)(?:\s+(?:be|go|get|become|lie|fall))?"

# (pattern, kind, side); kind "passes" or "bound", side "up" or "down"; group 1 is the number
# or None for zero
_NEGATED_BOUNDS = (
    (re.compile(rf"{_NEVER}\s+(?:negative|below\s+0|below\s+zero|less\s+than\s+(?:0|zero))"),
     "bound", "down", None),
    (re.compile(rf"{_NEVER}\s+(?:above|over|greater\s+than|more\s+than|bigger\s+than|"
                rf"larger\s+than|exceed\w*|beyond)\s+{_NUMBER}"), "bound", "up", 1),
    (re.compile(rf"\bno\s+(?:more|greater|bigger|larger)\s+than\s+{_NUMBER}"), "bound", "up", 1),
    (re.compile(r"\bnon-?negative\b"), "bound", "down", None),
)
_PLAIN = (
    (re.compile(rf"\b(?:above|over|greater\s+than|more\s+than|bigger\s+than|larger\s+than|"
                rf"exceed\w*|beyond)\s+{_NUMBER}"), "passes", "up", 1),
    (re.compile(r"\b(?:below|under|less\s+than|smaller\s+than)\s+(?:0|zero)\b|\bnegative\b"),
     "passes", "down", None),
    (re.compile(rf"\b(?:at\s+most|up\s+to)\s+{_NUMBER}"), "bound", "up", 1),
    (re.compile(rf"\bat\s+least\s+{_NUMBER}"), "bound", "down", 1),
    (re.compile(r"\b(?:always|only)\s+positive\b|\bpositive\s+only\b"), "bound", "down", None),
)
_BETWEEN = re.compile(rf"\b(?:between|within|from)\s+{_NUMBER}\s+(?:and|to)\s+{_NUMBER}")
_INTERVAL = re.compile(rf"[\[(]\s*{_NUMBER}\s*,\s*{_NUMBER}\s*[\])]")  # '[0, 1]'; '(0, 1)' too


def _value(token: str | None) -> float:
    if token is None:
        return 0.0
    number = read_number(token.replace("−", "-"))
    return float("nan") if number is None else float(number.value)


def claims(text: str) -> set[tuple[str, str, float]]:
    """The range claims of a text: (kind, side, number)."""
    found: set[tuple[str, str, float]] = set()
    text = _INTERVAL.sub(r"between \1 and \2", clean(text).casefold().replace("’", "'"))
    for clause in _CLAUSES.split(text):
        if not clause or not clause.strip():
            continue
        rest = clause
        for pattern, kind, side, group in _NEGATED_BOUNDS:
            for m in pattern.finditer(rest):
                found.add((kind, side, _value(m.group(group) if group else None)))
            rest = pattern.sub(" ", rest)
        if _NEGATION.search(rest):
            continue  # 'not bounded to [0, 1]', 'no squashing above 1': no plain claim
        for m in _BETWEEN.finditer(rest):
            found |= {("bound", "down", _value(m.group(1))), ("bound", "up", _value(m.group(2)))}
        rest = _BETWEEN.sub(" ", rest)
        for pattern, kind, side, group in _PLAIN:
            for m in pattern.finditer(rest):
                found.add((kind, side, _value(m.group(group) if group else None)))
    return found


def _conflict(passes: set[tuple[str, str, float]], bounds: set[tuple[str, str, float]]) -> bool:
    for kind, side, past in passes:
        for other_kind, other_side, bound in bounds:
            if kind != "passes" or other_kind != "bound" or side != other_side:
                continue
            if (side == "up" and bound <= past) or (side == "down" and bound >= past):
                return True
    return False


def contradicts(typed: str, option: str) -> bool:
    """Whether the answer bounds what the option says can pass the bound, or the other way."""
    answer, said = claims(typed), claims(option)
    return bool(answer and said) and (_conflict(said, answer) or _conflict(answer, said))
