"""Other ways of writing a typed recall or predict answer that say the same thing
(text_grade.py grades each form the same way it grades the answer).

- **A compound for a phrase with a preposition**: 'one transfer to the GPU' is 'GPU
  transfer', "a state's four frames" is 'the four frames of a state' (English puts the
  possessor or the complement first in a compound). Only a side with no preposition of its
  own is compared with the other side's moved forms: 'the max of the mean' is never 'the mean
  of the max', because both keep their 'of'.
- **An answer, then its reason**: 'a mean, as nn.MSELoss does by default', 'memory allocated
  up front, so you know at start-up if it fits': graded by the part before the reason; a
  reason that negates or names a trap keeps the whole answer as it is.
- **A measured figure with its spread**: '18.9 ± 1.3' (the paper's own way of writing it) is
  18.9.
- **A rounded figure said as one** ('about 85 million' for 85,185,251, '~19' for 18.9), to
  two figures or more, is neither right nor wrong: the review asks again for the figure itself (`rounded_hedge`). A
  bare rounded figure ('19', '0.99' for 0.995) is the learner's own figure and graded as it
  stands, since a rounding of an exact value (γ's 0.99 for ε-decay's 0.995) is often the
  confusion itself. Recall and predict ask again only there: a text answer is judged by its
  words, and a vague one ('spinning in circles') is wrong, as a teacher marking a card would
  mark it; asking again would let every vague answer try twice.
- **A figure less precise than the question asks** ('0.61' when the question asks for 3
  decimals of 0.605) and **a share for a count** ('half' when the count is half of a number the
  question gives) are asked again too: the question itself says what is missing (`imprecise`).
  A share or a rounding that is not the answer's stays wrong.
"""

from __future__ import annotations

import decimal
import math
import re
from collections.abc import Sequence

from palace.review.answers import clean, key_words, normalise_text
from palace.review.numbers import read_number
from palace.review.verdicts import AskAgain, Grade

_PREPOSITIONS = frozenset({"of", "to", "in", "on", "for", "over", "into", "onto", "across"})
_ARTICLES = frozenset({"the", "a", "an"})


def _has_preposition(words: Sequence[str]) -> bool:
    return any(word in _PREPOSITIONS for word in words)


_POSSESSIVE = re.compile(r"(?<=[^\W\d_]{2})['’]s\b")  # "state's", not s' (s prime)


def _unpossessed(text: str) -> str | None:
    """"a state's four frames" as 'a state four frames'; None without a possessive."""
    bare = _POSSESSIVE.sub("", clean(text))
    return bare if bare != clean(text) else None


def compound_forms(text: str) -> list[str]:
    """The text with each 'A of B' written as the compound 'B A' (every start of A), and
    "B's A" as 'B A'; [] when it has neither."""
    words = normalise_text(text).split()
    forms: list[list[str]] = []
    if (bare := _unpossessed(text)) is not None:
        forms.append(normalise_text(bare).split())
    for p, word in enumerate(words):
        if word not in _PREPOSITIONS or p == 0 or p == len(words) - 1:
            continue
        tail = words[p + 1:]
        if _has_preposition(tail):
            continue  # one preposition moved at a time, and only the last
        for start in range(p):
            forms.append(words[:start] + tail + words[start:p])
    return [" ".join(form) for form in forms]


def same_compound(given: str, answer: str) -> list[tuple[str, str]]:
    """(given form, answer form) pairs to compare by key words: a side's compound forms
    against the other side only where that side has no preposition."""
    given_words, answer_words = normalise_text(given).split(), normalise_text(answer).split()
    pairs: list[tuple[str, str]] = []
    if not _has_preposition(answer_words):
        pairs += [(form, answer) for form in compound_forms(given)]
    if not _has_preposition(given_words):
        pairs += [(given, form) for form in compound_forms(answer)]
        if (bare := _unpossessed(given)) is not None:
            pairs += [(bare, form) for form in compound_forms(answer)]
    return [(key_words(a), key_words(b)) for a, b in pairs]


# 'the answer, as/so/because … (its reason)'
_REASON = re.compile(r"^(.*?\w.*?)(?:\s*(?:,|;|:|\s[-–—]\s)\s*(?:as|so|because|since|which|like|"
                     r"i\.?\s?e\.?|e\.?\s?g\.?|that\s+is|meaning|thanks\s+to|due\s+to|hence|"
                     r"therefore|thus)|\s+because)\b(.*)$", re.IGNORECASE)
_NEGATIVE = re.compile(r"\b(?:not|no|never|n't|cannot|nor|rather|instead|opposed|unlike|nothing|"
                       r"none|neither)\b",
                       re.IGNORECASE)


def answer_before_reason(given: str, traps: Sequence[str] = ()) -> str | None:
    """The answer part of 'answer, as/so/because …', when the reason neither negates nor
    names a trap; None when there is no such reason."""
    m = _REASON.match(clean(given))
    if m is None or not m.group(2).strip():
        return None
    reason = m.group(2)
    if _NEGATIVE.search(reason):
        return None
    reason_key = f" {key_words(reason)} "
    if any((key := key_words(trap)) and f" {key} " in reason_key for trap in traps):
        return None
    return m.group(1)


_SPREAD = re.compile(r"^\s*(.*?\d\.?\d*)\s*(?:\(\s*)?(?:±|\+/-|\+-|plus\s+or\s+minus)\s*"
                     r"\d+(?:\.\d+)?\s*\)?\s*(.*)$", re.IGNORECASE)


def without_spread(given: str) -> str | None:
    """'18.9 ± 1.3', '18.9 (± 1.3)', '18.9 +/- 1.3 points': the figure without its spread."""
    m = _SPREAD.match(clean(given))
    if m is None:
        return None
    return f"{m.group(1)} {m.group(2)}".strip()


_HEDGE = re.compile(r"(?:^|\s)(?:about|around|approximately|approx\.?|roughly|nearly|almost|"
                    r"circa|ca\.|some|close\s+to|just\s+(?:under|over|below|above)|~|≈)\s*",
                    re.IGNORECASE)
_FIGURE = re.compile(r"\d[\d,]*(?:\.\d+)?|\.\d+")


def _significant(figure: str) -> int:
    digits = figure.replace(",", "")
    if "." in digits:
        return len(digits.replace(".", "").lstrip("0")) or 1
    return len(digits.lstrip("0").rstrip("0")) or 1


def rounded_hedge(given: str, answers: Sequence[str]) -> bool:
    """'about 85 million' for 85,185,251: a hedged figure that is an answer rounded to the
    figures typed (fewer than the answer has)."""
    text = clean(given)
    if not _HEDGE.search(f" {text}"):
        return False
    bare = _HEDGE.sub(" ", f" {text}").strip()
    typed, figures = read_number(bare), _FIGURE.findall(bare)
    if typed is None or len(figures) != 1:
        return False
    digits = _significant(figures[0])
    if digits < 2:
        return False  # 'about 100k' for 100,800 says little more than its size: wrong
    for answer in answers:
        expected = read_number(clean(answer))
        if expected is None or expected.value == 0:
            continue
        figures_there = _FIGURE.findall(clean(answer))
        if len(figures_there) != 1 or _significant(figures_there[0]) <= digits:
            continue
        rounded = float(f"{expected.value:.{digits}g}")
        if math.isclose(typed.value, rounded, rel_tol=1e-9) and typed.value != expected.value:
            return True
    return False


def coarser_figure(given: str, answers: Sequence[str], percent: bool = False) -> str | None:
    """Why to ask again when a bare figure is an answer rounded to fewer significant figures
    than the prompt states it ('19' for 18.9, '80 %' for 79 %), else None. Only a measured
    value or a share: a decimal of 1 or more with two figures typed at least, or a percentage
    (`percent`: the prompt asks for one). An exact count rounded ('20' for 21 points, '130' for
    128) is a different count, a setting below 1 rounded another setting ('0.99' for ε's
    0.995, '0.0003' for 0.00025), and a hedged figure is rounded_hedge's."""
    text = clean(given)
    typed, figures = read_number(text), _FIGURE.findall(text)
    if typed is None or len(figures) != 1 or _HEDGE.search(f" {text}"):
        return None
    digits, figure = _significant(figures[0]), float(figures[0].replace(",", ""))
    for answer in answers:
        expected, there = read_number(clean(answer)), _FIGURE.findall(clean(answer))
        if expected is None or expected.value == 0 or len(there) != 1 or \
                _significant(there[0]) <= digits:
            continue
        shown = float(there[0].replace(",", ""))
        if expected.percent and (typed.percent or percent):
            why = "give the whole percent" if shown.is_integer() else "give it to one decimal"
        elif "." in there[0] and abs(shown) >= 1 and digits >= 2 and not typed.percent:
            places = len(there[0].partition(".")[2])
            why = "give it to one decimal" if places == 1 else f"give it to {places} decimals"
        else:
            continue
        if math.isclose(float(f"{shown:.{digits}g}"), figure, rel_tol=1e-9) and \
                (typed.value < 0) == (expected.value < 0):
            return f"that is the figure rounded: {why}"
    return None


def _rounded(value: float, places: int) -> float:
    """Rounded as a person rounds the figure they see: 0.605 to 2 places is 0.61 (half up, on
    its shortest decimal form; round() gives 0.6, the float being 0.6049999…)."""
    try:
        exact = decimal.Decimal(repr(float(value)))
        return float(exact.quantize(decimal.Decimal(1).scaleb(-places), decimal.ROUND_HALF_UP))
    except (decimal.InvalidOperation, ValueError, OverflowError):
        return math.nan


_PLACES = re.compile(r"\b(\d|one|two|three|four|five|six)\s+(?:decimals?|decimal\s+places|"
                     r"d\.?\s?p\.?|places|digits\s+after\s+the\s+point)\b", re.IGNORECASE)
_PLACE_WORDS = {"one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6}


def imprecise(given: str, expected: Sequence[float], question: str) -> str | None:
    """Why a wrong figure is to be asked again ('to 3 decimals, please'; 'half of 32 is how
    many?'), or None: the figure is the expected one rounded to fewer decimals than the
    question asks for (two decimals and two figures at least: '1' for 0.603, '0.4' for 0.366,
    '3.0' for 2.98 (γ left out of 1 + 2.0) is a different answer, often the confusion itself),
    or a share in words (no digit) of a number in the question that is the
    expected count."""
    text = clean(given)
    typed = read_number(text)
    if typed is None:
        return None
    if (m := _PLACES.search(question)) is not None and len(figures := _FIGURE.findall(text)) == 1:
        places = int(_PLACE_WORDS.get(m.group(1).casefold(), m.group(1)))
        typed_places = len(figures[0].partition(".")[2])
        if 2 <= typed_places < places and _significant(figures[0]) >= 2 and any(
                math.isclose(_rounded(value, typed_places), typed.value, abs_tol=1e-12)
                for value in expected):
            return f"to {places} decimals, please"
    if not re.search(r"\d", text) and 0 < typed.value < 1:
        for figure in re.findall(r"(?<![\w.])\d+(?:\.\d+)?(?![\w.])", question):
            share = float(figure) * typed.value
            if any(math.isclose(share, value, rel_tol=1e-9) for value in expected):
                return f"{text[:20]} of {figure} is how many? Give the number"
    return None


def asked_again_if_imprecise(grade: Grade, given: str, values: Sequence[float],
                             question: str) -> Grade:
    """`grade`, unless it is a different number that the question says how to make precise
    (`imprecise`): then AskAgain, with what to add."""
    if grade.detail == "a different number" and (why := imprecise(given, values, question)):
        raise AskAgain(why)
    return grade
