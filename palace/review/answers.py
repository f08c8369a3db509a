"""Reading what a learner typed: cleaning, normalising, numbers, shapes, and diffs.

Shared by the graders; every function here accepts any text (hostile included) and never
raises on it.
"""

from __future__ import annotations

import difflib
import math
import re
import unicodedata
from typing import Any, Literal

from palace.review.numbers import read_number

Verdict = Literal["right", "close", "wrong"]

# Longer answers are cut before comparing: no real answer is this long, and difflib is
# quadratic, so a pasted novel must not freeze the review screen.
MAX_ANSWER_CHARS = 500
NUMBER_REL_TOL = 1e-9  # float noise only: exact counts are exact (1,685,500 ≠ 1,685,667)


_SUPER_DIGITS = str.maketrans("⁰¹²³⁴⁵⁶⁷⁸⁹⁻⁺", "0123456789-+")
_SUPERSCRIPT = re.compile(r"[⁻⁺]?[⁰¹²³⁴⁵⁶⁷⁸⁹]+")


def clean(text: object) -> str:
    """NFKC-normalise, drop control and format characters (incl. bidi marks), cap the length."""
    if not isinstance(text, str):
        text = "" if text is None else str(text)
    text = _SUPERSCRIPT.sub(lambda m: "^" + m.group(0).translate(_SUPER_DIGITS),
                            text[: MAX_ANSWER_CHARS * 4])  # 10⁻⁴ → 10^-4, not NFKC's 10-4
    text = unicodedata.normalize("NFKC", text)
    kept = []
    for ch in text:
        category = unicodedata.category(ch)
        if category in ("Cc", "Cf", "Cs", "Co", "Cn"):
            kept.append(" " if ch in "\t\n\r\v\f" else "")
        else:
            kept.append(ch)
    return "".join(kept).strip()[:MAX_ANSWER_CHARS]


# Symbols a keyboard types differently: '84x84' means '84×84', '-21' means '−21'.
_KEYBOARD = str.maketrans({"×": "x", "−": "-", "’": "'", "‘": "'", "“": '"', "”": '"'})


# A prime after a symbol is part of it: s′, s' and "s prime" are the next state, never s.
_PRIME = re.compile(r"(?<=\w)\s*(?:′|'|’)(?!\w)")


def normalise_text(text: object) -> str:
    """Case, spacing and punctuation do not count: 'Frame-skipping!' == 'frame skipping';
    primes do ("s′" == "s'" == "s prime" != "s")."""
    text = clean(text).casefold()
    text = _PRIME.sub(" prime ", text.replace("′", "'")).translate(_KEYBOARD)
    text = "".join(" " if unicodedata.category(ch).startswith("P") else ch for ch in text)
    return " ".join(text.split())


_FILLER = frozenset({"the", "an", "a", "its", "it", "is", "just", "only", "by", "using",
                     "called", "to", "of", "own", "his", "her", "their", "method", "function",
                     "from", "over"})
_GREEK = {"ε": "epsilon", "γ": "gamma", "θ": "theta", "δ": "delta", "α": "alpha"}
_SUFFIXES = ("ing", "ly", "ed", "es", "s", "e")


def _stem(word: str) -> str:
    """A crude stem, the same for both sides: chasing/chase, targets/target, plotting/plot."""
    for suffix in _SUFFIXES:
        if word.endswith(suffix) and len(word) - len(suffix) >= 3 and not word.endswith("ss"):
            word = word[: -len(suffix)]
            break
    if len(word) > 3 and word[-1] == word[-2]:
        word = word[:-1]
    return word


# A few words people use for the same idea here, by stem: each is read as the last.
# Showing frames is plotting them; estimating, evaluating, calculating, making or producing
# a target is computing it (what a network's output is used for: 'making the targets y').
_SAME_STEM = {"visualis": "plot", "visualiz": "plot", "display": "plot", "show": "plot",
              "averag": "mean", "estimat": "comput", "evaluat": "comput", "calculat": "comput",
              "mak": "comput", "produc": "comput"}
_SAME_PHRASE = ((re.compile(r"\b(?:run|runs|running|ran|go|goes|going|went)\s+after\b"),
                 "chasing"),
                (re.compile(r"\b(?:de|un)correlat\w*"), "break correlation"))


def key_words(text: object) -> str:
    """normalise_text without filler words, symbols and word endings: 'the targets' ==
    'target', 'chase its own tail' == 'chasing its tail', 'ε-greedy' == 'epsilon greedy',
    'running after' == 'chasing', 'visualising' == 'plotting', 'average' == 'mean';
    what recall answers are compared by after the exact normalised text."""
    text = normalise_text(text)
    for letter, name in _GREEK.items():
        text = text.replace(letter, f" {name} ")
    for pattern, replacement in _SAME_PHRASE:
        text = pattern.sub(replacement, text)
    words = [w for w in re.findall(r"\w+", text) if w not in _FILLER]
    return " ".join(_SAME_STEM.get(stem, stem) for stem in map(_stem, words))


def spelling_slip(given: str, expected: str) -> bool:
    """Whether `given` is `expected` misspelled (a letter or two wrong, missing or swapped in
    a word), not a different word, number or symbol: 'epsilon_decy' for 'epsilon_decay' is,
    'min' for 'max', 'dim=0' for 'dim=1', '0.95' for '0.995' are not."""
    if not given or not expected or given == expected:
        return False
    if similarity(given, expected) < CLOSE_RATIO:
        return False
    words_g = re.findall(r"[^\W\d_]+|\d+|\S", given)
    words_e = re.findall(r"[^\W\d_]+|\d+|\S", expected)
    matcher = difflib.SequenceMatcher(None, words_g, words_e, autojunk=False)
    for tag, i1, i2, j1, j2 in matcher.get_opcodes():
        if tag == "equal":
            continue
        a, b = "".join(words_g[i1:i2]), "".join(words_e[j1:j2])
        if not (a.isalpha() and b.isalpha()):
            return False  # a digit or a symbol differs: a different value, not a typo
        if min(len(a), len(b)) < 4 or similarity(a, b) < 0.75:
            return False  # a different (short) word
        if min(len(a), len(b)) < SHORT_WORD and not _one_edit(a, b):
            return False  # two letters of a short word: 'median' is no slip of 'mean'
    return True


SHORT_WORD = 6  # letters: a slip in a word shorter than this is one edit, not two
LONG_WORD = 7  # letters: a one-letter typo in a word this long is still that word


def _one_edit(a: str, b: str) -> bool:
    """One letter inserted, dropped, changed, or two neighbours swapped (Damerau distance 1)."""
    if a == b or abs(len(a) - len(b)) > 1:
        return False
    if len(a) == len(b):
        diffs = [i for i in range(len(a)) if a[i] != b[i]]
        return len(diffs) == 1 or (len(diffs) == 2 and diffs[1] == diffs[0] + 1 and
                                   a[diffs[0]] == b[diffs[1]] and a[diffs[1]] == b[diffs[0]])
    short, long_ = (a, b) if len(a) < len(b) else (b, a)
    return any(long_[:i] + long_[i + 1:] == short for i in range(len(long_)))


def one_letter_typo(given: str, expected: str) -> bool:
    """`given` is `expected` with one letter wrong in one long word ('the Belman equation',
    'space invaderz'): every other word the same, the word at least LONG_WORD letters, no digit
    or symbol changed. Such an answer names the word; a bigger slip is only close."""
    words_g, words_e = given.split(), expected.split()
    if len(words_g) != len(words_e) or given == expected:
        return False
    differ = [(g, e) for g, e in zip(words_g, words_e, strict=True) if g != e]
    if len(differ) != 1:
        return False
    g, e = differ[0]
    return g.isalpha() and e.isalpha() and len(e) >= LONG_WORD and _one_edit(g, e)


def parse_number(text: object) -> float | None:
    """A number as a learner may type it (see palace.review.numbers): '0.99', '99 %', '1e-4',
    '1,000', '1/4', '50k', '65 episodes', 'eighty-four', '210x160x3'."""
    number = read_number(clean(text))
    return None if number is None else number.value


def compare_numbers(given: float, expected: float, tolerance: float = 0.0) -> Verdict:
    """Exact (up to float noise) unless the prompt states a relative tolerance for a
    measured or rounded value. A miss is wrong: a different number is a different answer."""
    rel = max(tolerance, NUMBER_REL_TOL)
    if math.isclose(given, expected, rel_tol=rel, abs_tol=1e-12):
        return "right"
    return "wrong"


CLOSE_RATIO = 0.8  # text similarity (difflib ratio) a spelling slip must reach


def similarity(a: str, b: str) -> float:
    if not a or not b:
        return 0.0
    return difflib.SequenceMatcher(None, a, b, autojunk=False).ratio()


def char_diff(given: str, expected: str) -> tuple[tuple[str, str], ...]:
    """Segments that turn `given` into `expected`: '=' same, '-' missing, '+' extra."""
    ops: list[tuple[str, str]] = []
    matcher = difflib.SequenceMatcher(None, given, expected, autojunk=False)
    for tag, i1, i2, j1, j2 in matcher.get_opcodes():
        if tag == "equal":
            ops.append(("=", expected[j1:j2]))
            continue
        if i2 > i1:
            ops.append(("+", given[i1:i2]))
        if j2 > j1:
            ops.append(("-", expected[j1:j2]))
    return tuple(ops)


_SHAPE_PREFIX = re.compile(r"^(?:torch\.)?size\s*", re.IGNORECASE)
_SHAPE = re.compile(r"^[\[\(]*\s*\d+(?:\s*(?:,|x|×|\*|by|\s)\s*\d+)*\s*,?\s*[\]\)]*$", re.IGNORECASE)


def parse_shape(text: object) -> tuple[int, ...] | None:
    """'(6, 3)', '6x3', '6 × 3', '[6,3]', 'torch.Size([6, 3])', '6 by 3', '6 3' → (6, 3)."""
    s = _SHAPE_PREFIX.sub("", clean(text)).strip()
    if not s or len(s) > 100 or not _SHAPE.match(s):
        return None
    return tuple(int(tok) for tok in re.findall(r"\d+", s))


def is_shape(value: Any) -> bool:
    return isinstance(value, tuple | list) and all(
        isinstance(v, int) and not isinstance(v, bool) for v in value
    )


def format_value(value: Any) -> str:
    """How an expected value is shown: shapes as '(6, 3)', floats without noise."""
    if is_shape(value):
        return "(" + ", ".join(str(v) for v in value) + (",)" if len(value) == 1 else ")")
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)
