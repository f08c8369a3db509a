"""An answer that says the opposite of the option whose words it uses: it is never that option.

`denies`: an answer with no negation of its own that asserts what the option denies
('someone labels the right action' for 'No one labels the right action; …', 'it calls the
network' for '… drawn without calling the network', 'it changes everything' for 'it changes
nothing'). What a negation denies is its first word (the next one where the option asserts
that word elsewhere); a clause that says what happens under a condition ('without
exploration …', '… would …') denies nothing; an answer that denies by a word of its own
('missing', 'unsupported', 'skips') is weighed by choice_words instead.
The veto is conservative: a restrictor ('only the taken action has a target y in this
transition' for '…; the other actions have no target …') says of one thing what the option
denies of the others, unless it restricts to the thing the option names in its denial ('only
the other actions'); a verb that itself denies ('to cut the future term') rules out the words
it governs.

`contradicts`: an option that contrasts something moving with something still.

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
from palace.review.choice_words import _SOMETHING, words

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


# a sentence that says what happens under a condition ('without exploration the agent …
# never finds better moves', 'squashing them would …') denies nothing of what does happen
_CONDITIONAL = re.compile(r"^\W*(?:without|if|unless|otherwise)\b|\b(?:would|could)\b",
                          re.IGNORECASE)
# words that deny without a negation word ('its direction is missing', 'unsupported')
_PRIVATIVE = re.compile(r"\b(?:miss(?:es|ing)?|lack\w*|absent|un(?:supported|able|available|"
                        r"defined|known|used)|impossible|invalid|skip\w*|stop\w*|ignor\w*|"
                        r"drop\w*|remov\w*|zero(?:e?s|ed|ing)?|free\s+of|instead|rather)\b",
                        re.IGNORECASE)
# a verb that itself denies what follows it ('to cut the future term'): the words it governs,
# its next few, are no assertion
_CUT = re.compile(r"\b(?:cut|cuts|cutting|truncat\w*|mask\w*|prevent\w*|block\w*|exclud\w*|"
                  r"discard\w*|omit\w*|eliminat\w*|suppress\w*|disabl\w*|kill\w*)"
                  r"((?:\W+[^\W\d_]+){1,5})", re.IGNORECASE)
_NEGATION = re.compile(r"\b(?:no|not|never|without|cannot|nothing|none|nobody|no\s+one)\b|n't\b",
                       re.IGNORECASE)
# a restrictor says of one thing what the option denies of the others ('only the taken action
# has a target y in this transition' for '…; the other actions have no target …'): no denial,
# unless what it restricts to is the thing the option denies it of ('only the other actions')
_RESTRICTOR = re.compile(r"\b(?:only|just|solely|merely|except|exclusively)((?:\W+[^\W\d_]+){1,4})",
                         re.IGNORECASE)
_FACT_CLAUSE = re.compile(r"[;,]|\.(?:\s|$)|\b(?:so|but|while|whereas)\b", re.IGNORECASE)


def denies(typed: str, option_text: str) -> bool:
    """Whether an answer with no negation of its own asserts what the option denies
    ('someone labels the right action' for 'No one labels the right action; …', 'it calls the
    network' for '… drawn without calling the network', 'it changes everything' for 'it
    changes nothing'): whatever else it shares with the option, it says the opposite."""
    answer = words(typed)
    if "not" in answer.positive or answer.negated or _PRIVATIVE.search(clean(typed)):
        return False  # an answer with a negation of its own is weighed by _best_by_words
    denied: set[str] = set()
    subjects: set[str] = set()  # what the option denies something of, said nowhere else in it
    # what the option denies of one thing and asserts of another ('the target y was earned
    # by that action; the other actions have no target') is no denial of the word itself:
    # the negation's next word is ('… in this transition')
    asserted_anywhere = words(option_text).positive
    for clause in _FACT_CLAUSE.split(clean(option_text)):
        if clause and clause.strip() and not _CONDITIONAL.search(clause):
            said = words(clause)
            for heads in said.denied:
                denied |= set([t for t in heads if t not in asserted_anywhere][:1])
            denied |= {"noth"} if "noth" in said.positive else set()
            if said.denied and (before := _NEGATION.split(clause, maxsplit=1)[0]).strip():
                others = words(clean(option_text).replace(clause, " ")).positive
                subjects |= words(before).positive - others - {"not"}
    text = clean(typed)
    restricted = [words(m.group(1)).positive for m in _RESTRICTOR.finditer(text)]
    if restricted and not any(stems & subjects for stems in restricted):
        return False  # it says the option's denial the other way round, not its opposite
    asserted = (answer.positive - {"noth"}) | ({"noth"} if answer.positive & _SOMETHING else set())
    for m in _CUT.finditer(text):  # 'to cut the future term': the future is denied, not added
        asserted -= words(m.group(1)).positive
    return bool(asserted & denied)
