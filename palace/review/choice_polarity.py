"""An answer that says the opposite of an option that contrasts something moving with
something still.

'A target that moves with every update makes the agent chase its own tail; a frozen one gives
stable labels' pairs each of its words with one side: the target that moves, the labels that
are stable. 'Labels that move with every update' has most of its words, and says the
opposite of it. A word bag cannot see that, so for an option whose clauses hold both sides
(a still word: frozen, fixed, stable, static, constant, unchanged; a moving word: moves,
changes, shifts, drifts), an answer's clause contradicts it when

- it says both of one thing ('the frozen twin moves with each update'), unless it says when
  ('only at a sync', 'until', 'except', 'between'), or
- it says one side of a word the option says only on the other side ('labels that move').

'Doesn't move' is still and 'not stable' is moving. A word the answer rules out ('not a
target that moves') is no claim about that word. 'One' in an option's later clause ('a
frozen one') is the thing its first clause names, so 'the target stays fixed' is no
contradiction of 'a target that moves …; a frozen one …'. And the other way round, an answer
that says the still side by ruling out the moving one ('so the target doesn't move with every
update') agrees with such an option: what it rules out is the side the option contrasts it
with, no conflict (`agreed`, read by choice_words' weighing).
"""

from __future__ import annotations

import re

from palace.review.answers import clean
from palace.review.choice_words import words

# Snowball stems (after choice_words' synonyms: 'steady' and 'stabilises' are 'stabl')
_STILL = frozenset({"frozen", "freez", "fix", "stabl", "static", "constant", "unchang",
                    "stationari"})
_MOVE = frozenset({"move", "chang", "shift", "drift"})
_WHEN = re.compile(r"\b(?:only|until|till|unless|except|between|at\s+(?:a|each|every)\s+sync)",
                   re.IGNORECASE)
_CLAUSE = re.compile(r"[;:,.!?()]|\s[-–—]\s|[—–]|\b(?:but|while|whereas|and|so|because|since)\b",
                     re.IGNORECASE)


def _sides(text: str) -> tuple[set[str], frozenset[str]]:
    """A clause's sides ('still', 'move') and the other words it asserts."""
    said = words(text)
    sides = set()
    if said.positive & _STILL or said.negated & _MOVE:
        sides.add("still")
    if said.positive & _MOVE or said.negated & _STILL:
        sides.add("move")
    return sides, said.positive - _STILL - _MOVE - {"not", "one"}


def _option_sides(option: str) -> dict[str, set[str]]:
    """Per side, the words the option's clauses on that side use ('one' read as the thing the
    first clause names)."""
    by_side: dict[str, set[str]] = {"still": set(), "move": set()}
    first: frozenset[str] = frozenset()
    for k, part in enumerate(p for p in _CLAUSE.split(option) if p and p.strip()):
        sides, rest = _sides(part)
        rest = set(rest) | (set(first) if k and re.search(r"\bone\b", part, re.I) else set())
        if not k:  # the thing the first clause names: its first word that is not a filler
            head = next((w for w in re.findall(r"[^\W\d_]+", part)
                         if words(w).positive - {"not"}), "")
            first = words(head).positive - _STILL - _MOVE - {"not"} if head else frozenset()
        for side in sides:
            by_side[side] |= rest
    return by_side


def contradicts(typed: str, option: str) -> bool:
    """Whether an answer's clause says the opposite side of what the option pairs it with."""
    by_side = _option_sides(option)
    if not (by_side["still"] and by_side["move"]):
        return False  # no contrast in the option: nothing to cross
    for part in _CLAUSE.split(clean(typed)):
        if not part or not part.strip():
            continue
        sides, rest = _sides(part)
        if len(sides) == 2 and not _WHEN.search(part):
            return True  # 'the frozen twin moves with each update'
        for side in sides:
            other = "move" if side == "still" else "still"
            if rest & (by_side[other] - by_side[side]):
                return True  # 'labels that move' where the option's labels are stable
    return False


def agreed(typed: str, option: str) -> frozenset[str]:
    """The words an answer rules out that the option's moving side asserts, where the answer
    says the still side by ruling out motion ('so the target doesn't move with every update'
    for 'A target that moves with every update makes …; a frozen one gives stable labels'):
    the same idea as the option's contrast, not a conflict with it (and the other way round)."""
    by_side = _option_sides(option)
    if not (by_side["still"] and by_side["move"]):
        return frozenset()
    found: set[str] = set()
    for part in _CLAUSE.split(clean(typed)):
        if not part or not part.strip():
            continue
        said = words(part)
        for side, ruled_out in (("move", _MOVE), ("still", _STILL)):
            if said.negated & ruled_out and not said.positive & ruled_out:
                found |= said.negated & (by_side[side] | ruled_out)
    option_words = words(option)
    return frozenset(found & option_words.positive)
