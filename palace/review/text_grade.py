"""Grading typed text against accepted answers: recall prompts and predict prompts.

Numbers are compared by value (palace/review/numbers.py), text normalised and by its key
words, a trap by name; a restatement in brackets or a worked sum is graded by its answer part,
a clause that rules out the answer is wrong.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any

from palace.review.answers import (
    char_diff,
    clean,
    compare_numbers,
    format_value,
    is_shape,
    key_words,
    normalise_text,
    one_letter_typo,
    parse_shape,
    spelling_slip,
)
from palace.review.numbers import Number, numbers_in, read_number
from palace.review.shape_forms import mapped_tuple, shape_with_note
from palace.review.text_forms import (
    answer_before_reason,
    asked_again_if_imprecise,
    coarser_figure,
    rounded_hedge,
    same_compound,
    without_spread,
)
from palace.review.verdicts import TRAP_NOTE, AskAgain, Grade
from palace.review.worked_forms import (
    NAMED_FORMULA,
    PAREN_TAIL,
    equation_value,
    worked_each,
    working_disagrees,
)

_ARTICLE = re.compile(r"^(?:the|a|an)\s+")


def _is_trap(given: str, traps: Sequence[str]) -> bool:
    typed, number = normalise_text(given), read_number(clean(given))
    for trap in traps:
        if typed == normalise_text(trap):
            return True
        trap_number = read_number(clean(trap))
        if number is not None and trap_number is not None and \
                compare_numbers(number.value, trap_number.value) == "right":
            return True
    return False


def _same(a: float, b: float, tolerance: float) -> bool:
    return compare_numbers(a, b, tolerance) == "right"


def _numbers_match(given: str, answer: str, tolerance: float,
                   bare_percent: bool = False) -> bool | None:
    """None when the answer is not a number (or the typed text holds none); else whether they
    are the same number. An expected '79 %' also takes '0.79', and '79' (a percentage without
    its sign) where the prompt asks for a percentage (`bare_percent`: '5' is not ε = 0.05);
    'every 65 episodes' is 65; '7,056 and 28,224' needs both, in order."""
    typed, expected = read_number(clean(given)), read_number(clean(answer))
    if expected is None:
        wanted = numbers_in(clean(answer))
        if wanted is None or len(wanted) < 2:
            return None
        got = worked_each(given, len(wanted)) or numbers_in(clean(given))
        if got is None:
            return None if not re.search(r"\d", given) else False
        return len(got) == len(wanted) and all(_same(g, w, tolerance)
                                               for g, w in zip(got, wanted, strict=True))
    if typed is None:
        lone = numbers_in(clean(given))
        if lone is None:
            return None if not re.search(r"\d", given) else False
        if len(lone) != 1:
            return False
        typed = Number(lone[0])
    candidates = [typed.value]
    if expected.percent and not typed.percent and bare_percent:
        candidates.append(typed.value / 100)
    return any(_same(v, expected.value, tolerance) for v in candidates)


_NEGATION = re.compile(r"\b(?:not|no|never|isn't|aren't|without|except|rather|instead|nor)\b")


def _names(given_key: str, answer_key: str, trap_keys: Sequence[str], given: str,
           accepted_keys: Sequence[str], answer: str = "") -> bool:
    """The accepted answer said with a few more words ('computing the Bellman targets' for
    'the Bellman target', 'off-policy learning'): never with a negation, or a trap in the
    words left once the accepted answers are taken out ("next state s'" is fine, "s" alone
    is the trap). A one-word answer must be there as that word, or its plural, not by its stem
    alone: 'binning the states' names 'binning', 'bin packing' is another idea."""
    words, wanted = given_key.split(), answer_key.split()
    extra = len(words) - len(wanted)
    if len(answer_key) < 3 or not 1 <= extra <= 3:
        return False
    own = [word for word in normalise_text(answer).split() if word not in ("the", "a", "an")]
    if len(wanted) == 1 and len(own) == 1 and not {own[0], own[0] + "s", own[0] + "es",
                                                   re.sub(r"e?s$", "", own[0])} & set(
            normalise_text(given).split()):
        return False
    # A negation the accepted answer has itself is fine ('no pooling at all' for 'no pooling').
    if len(_NEGATION.findall(given_key)) > len(_NEGATION.findall(answer_key)):
        return False
    if not any(words[i:i + len(wanted)] == wanted for i in range(extra + 1)) and not (
            len(wanted) >= 2 and _in_order(wanted, words)):
        return False  # 'chasing after its own tail' for 'chasing its own tail' is in order
    rest = f" {given_key} "
    for key in sorted(accepted_keys, key=len, reverse=True):
        if key:
            rest = rest.replace(f" {key} ", " ")
    return not any(trap and f" {trap} " in rest for trap in trap_keys)


def _in_order(wanted: Sequence[str], words: Sequence[str]) -> bool:
    """Every wanted word appears in `words`, in the same order (other words between)."""
    it = iter(words)
    return all(any(word == want for word in it) for want in wanted)


# A clause that rules an answer out: 'q_online, not q_target', 'the online net (not the
# target)', 'not q_target but q_online', 'q_online rather than q_target'.
_NOT_WORDS = r"(?:not|never|rather\s+than|instead\s+of)"
_NOT_CLAUSE = re.compile(
    rf"\(\s*(?:but\s+|and\s+)?{_NOT_WORDS}\s+([^()]*?)\s*\)"
    rf"|(?:^|(?<=[,;\s]))(?:and\s+|but\s+)?{_NOT_WORDS}\s+(.+?)\s*(?=[,;()]|\s+but\s|$)",
    re.IGNORECASE)


def _split_negated(given: str) -> tuple[str, list[str]] | None:
    """(what the learner asserts, what they rule out), or None when nothing is ruled out."""
    negated = [m.group(1) or m.group(2) for m in _NOT_CLAUSE.finditer(given)]
    negated = [part.strip(" ,;.") for part in negated if part and part.strip(" ,;.")]
    if not negated:
        return None
    positive = _NOT_CLAUSE.sub(" ", given)
    positive = re.sub(r"^\s*(?:but|and)\b|\b(?:but|and)\s*$", " ", positive.strip(" ,;.:-"),
                      flags=re.IGNORECASE)
    return positive.strip(" ,;.:-()"), negated


def _text_grade(given: str, accepted: Sequence[str], shown: str, *,
                traps: Sequence[str] = (), tolerance: float = 0.0,
                bare_percent: bool = False) -> Grade:
    """Grade against accepted texts (numbers numerically, the rest normalised)."""
    if not clean(given):
        return Grade("wrong", shown, "no answer")
    if _is_trap(given, traps):
        return Grade("wrong", shown, TRAP_NOTE)
    given_text, given_key = normalise_text(given), key_words(given)
    split = None if any(given_text == normalise_text(a) for a in accepted) else \
        _split_negated(clean(given))
    if split is not None:  # 'q_online, not q_target': right answer asserted, a wrong one ruled out
        positive, negated = split
        for part in negated:
            if _text_grade(part, accepted, shown, tolerance=tolerance,
                           bare_percent=bare_percent).right:
                return Grade("wrong", shown, f"you ruled out the answer: {part[:40]}")
        if not positive:
            return Grade("wrong", shown, "say what it is, not only what it is not")
        return _text_grade(positive, accepted, shown, traps=traps, tolerance=tolerance,
                           bare_percent=bare_percent)
    trap_keys = [key_words(trap) for trap in traps]
    any_number = False
    for answer in accepted:
        match = _numbers_match(given, answer, tolerance, bare_percent)
        if match:
            return Grade("right", shown, credit=1.0)
        if match is not None:  # both numbers, not the same: '1' is not '-1' in any spelling
            any_number = True
            continue
        expected_text, expected_key = normalise_text(answer), key_words(answer)
        if not expected_text:
            continue
        if given_text == expected_text or (given_key and given_key == expected_key):
            return Grade("right", shown, credit=1.0)
        if not re.search(r"\d", expected_text) and (
                given_key.replace(" ", "") == expected_key.replace(" ", "") or
                given_text.replace(" ", "") == expected_text.replace(" ", "")):
            return Grade("right", shown, credit=1.0)  # 'RMS prop', 'SpaceInvaders'
    accepted_keys = [key_words(answer) for answer in accepted]
    for answer in accepted:
        if _names(given_key, key_words(answer), trap_keys, given, accepted_keys, answer) and \
                read_number(clean(answer)) is None:
            return Grade("right", shown, credit=1.0)
    for answer in accepted:  # 'one transfer to the GPU' for 'GPU transfer' (text_forms.py)
        if read_number(clean(answer)) is not None:
            continue
        for typed_form, answer_form in same_compound(given, answer):
            if typed_form and (typed_form == answer_form or _names(
                    typed_form, answer_form, trap_keys, given, accepted_keys, answer)):
                return Grade("right", shown, credit=1.0)
    # '0.00025 (2.5e-4)', "s′ (the next state)": the answer with a restatement after it;
    # '210*160 = 33600': a worked answer. Each is graded by its own answer part.
    for part in _alternate_parts(clean(given), traps):
        if _text_grade(part, accepted, shown, traps=traps, tolerance=tolerance,
                       bare_percent=bare_percent).right:
            return Grade("right", shown, credit=1.0)
    if (m := _ABSENT_TAIL.match(clean(given))) is not None and not _text_grade(
            m.group(2), accepted, shown, tolerance=tolerance).right and _text_grade(
            m.group(1), accepted, shown, traps=traps, tolerance=tolerance,
            bare_percent=bare_percent).right:
        return Grade("right", shown, credit=1.0)  # what it lacks is not the answer itself
    if any_number:
        if rounded_hedge(given, accepted):
            raise AskAgain("that is the figure rounded: give the figure itself")
        return Grade("wrong", shown, "a different number")
    trap_texts = {normalise_text(trap) for trap in traps}
    for answer in accepted:
        expected_text = normalise_text(answer)
        if read_number(clean(answer)) is not None:
            continue
        if (one_letter_typo(given_text, expected_text) or one_letter_typo(
                _ARTICLE.sub("", given_text), _ARTICLE.sub("", expected_text))) and not any(
                trap == given_text or one_letter_typo(given_text, trap) for trap in trap_texts):
            return Grade("right", shown, f"spelled {expected_text}", 1.0,
                         char_diff(given_text, expected_text))
    for answer in accepted:
        expected_text = normalise_text(answer)
        if read_number(clean(answer)) is None and spelling_slip(given_text, expected_text):
            return Grade("close", shown, "a spelling slip", 0.5,
                         char_diff(given_text, expected_text))
    return Grade("wrong", shown)


def _alternate_parts(given: str, traps: Sequence[str] = ()) -> list[str]:
    parts = []
    for part in (without_spread(given), answer_before_reason(given, traps)):
        if part:
            parts.append(part)  # '18.9 ± 1.3'; 'a mean, as nn.MSELoss does by default'
    # 'y = r (no bootstrap)' restates; '0.99 (or 0.995)' hedges between two answers
    if (m := PAREN_TAIL.match(given)) and not re.match(r"\s*(?:(?:or|nor)\b|no\s*[,;:])",
                                                         m.group(2), re.IGNORECASE) and \
            not working_disagrees(m.group(1), m.group(2)):
        parts.append(m.group(1))
    if (value := equation_value(given)) is not None:
        parts.append(value)
    if (m := NAMED_FORMULA.match(given)) is not None:
        parts.append(m.group(1))  # 'the targets y = r + γ max Q(s′, a′)': named, then written out
    return parts


# 'the reward r, no future term': the answer, then what it lacks
_ABSENT_TAIL = re.compile(r"^(.*?\w.*?)\s*[,;]\s*(?:no|without)\s+([^,;]+)$", re.IGNORECASE)


# ---------------------------------------------------------------- one grader per kind


_OF_TOTAL = re.compile(r"^\s*(\S+)\s+(?:of|out\s+of)\s+(?:the\s+)?(\S+)\b(.*)$", re.IGNORECASE)


def _of_the_question(given: str, question: str) -> str:
    """'2 of 6' (or '2 out of the 6 actions') answers 'how many of the 6 …?' with 2, when 6 is
    the question's own total; any other total is the learner's and stays in the answer."""
    m = _OF_TOTAL.match(clean(given))
    if not m or not question or "=" in m.group(3):
        return given  # '20% of 200 = 40' is a worked sum, graded by its result
    count, total = read_number(m.group(1)), read_number(m.group(2))
    in_question = [float(n) for n in re.findall(r"(?<![\w.])\d+(?:\.\d+)?(?![\w])", question)]
    if count is None or total is None or not any(
            compare_numbers(total.value, q) == "right" for q in in_question):
        return given
    return f"{m.group(1)} {m.group(3).strip()}".strip()


_LABEL = re.compile(r"\b[A-Za-z_]+\d+\w*")  # uint8, float32: names a figure is given for


def _labels_swapped(given: str, question: str) -> bool:
    """'7056 as float32 and 28224 as uint8' for 'how many bytes as uint8, and as float32?':
    the question's labels named in another order than the question's (the figures are
    compared in the question's order)."""
    asked = list(dict.fromkeys(m.casefold() for m in _LABEL.findall(question)))
    named = [m.casefold() for m in _LABEL.findall(clean(given)) if m.casefold() in asked]
    named = list(dict.fromkeys(named))
    return len(named) >= 2 and named != [label for label in asked if label in named]


def grade_recall(answers: Sequence[str], given: str, *, traps: Sequence[str] = (),
                 tolerance: float = 0.0, question: str = "") -> Grade:
    shown = answers[0] if answers else ""
    if _labels_swapped(given, question):
        return Grade("wrong", shown, "the figures go in the question's order")
    percent = _asks_percent(answers, question)
    grade = _text_grade(_of_the_question(given, question), answers, shown, traps=traps,
                        tolerance=tolerance, bare_percent=percent)
    if grade.detail == "a different number" and (why := coarser_figure(given, answers, percent)):
        raise AskAgain(why)  # '19' for 18.9, '80 %' for 79 %
    values = [n.value for a in answers if (n := read_number(clean(a))) is not None]
    return asked_again_if_imprecise(grade, given, values, question)


def _asks_percent(answers: Sequence[str], question: str) -> bool:
    """The prompt asks for a percentage: its shown answer is one, or its question says so."""
    shown = read_number(clean(answers[0])) if answers else None
    return bool(shown is not None and shown.percent or
                re.search(r"%|\bper\s*cent|\bpercentage", question, re.IGNORECASE))



_YES = {"yes", "true", "y", "1", "yep", "yeah", "correct", "it does", "they do"}
_NO = {"no", "false", "n", "0", "nope", "it does not", "they do not", "not"}


def grade_predict(expected: Any, given: str, *, traps: Sequence[str] = (),
                  tolerance: float = 0.0, question: str = "") -> Grade:
    """Against the value computed by running project code (a shape, a number, text or bool)."""
    if hasattr(expected, "item") and getattr(expected, "ndim", 0) == 0:
        expected = expected.item()  # a 0-d tensor or numpy scalar
    if is_shape(expected):
        shape = tuple(int(v) for v in expected)
        shown = format_value(shape)
        typed = parse_shape(given)
        if typed is None:  # '(6, 3): 6 states', '6 values: torch.Size([6])', '0→0, 1→3, 2→2'
            typed = shape_with_note(given) or mapped_tuple(given)
        if typed is None:
            return Grade("wrong", shown, "not a shape" if clean(given) else "no answer")
        if typed == shape:
            return Grade("right", shown, credit=1.0)
        if len(typed) == len(shape) and sorted(typed) == sorted(shape):
            return Grade("wrong", shown, "the right sizes in the wrong order: the order of the "
                         "axes is the point")
        if len(typed) != len(shape):
            return Grade("wrong", shown, f"{len(typed)} axes; it has {len(shape)}")
        return Grade("wrong", shown)
    if isinstance(expected, bool):
        shown = "yes" if expected else "no"
        typed = normalise_text(given)
        if not typed:
            return Grade("wrong", shown, "no answer")
        right = typed in (_YES if expected else _NO)
        return Grade("right", shown, credit=1.0) if right else Grade("wrong", shown)
    shown = format_value(expected)
    if isinstance(expected, int | float):
        return asked_again_if_imprecise(_text_grade(
            _of_the_question(given, question), [repr(expected)], shown, traps=traps,
            tolerance=tolerance), given, [float(expected)], question)
    return _text_grade(given, [shown], shown, traps=traps, tolerance=tolerance)
