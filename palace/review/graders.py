"""Graders: one per prompt kind, each turns a typed answer into right / close / wrong.

"Close" is for a spelling slip only (a letter or two wrong in a word); a different number,
symbol, word or shape is wrong, with a note why. Where a prompt exists to catch a confusion,
its `traps` are graded wrong by name. An answer that is not an answer at all (a letter that
is not one of the options) raises AskAgain: the screen asks again and nothing is graded.

A grader never raises on what a learner can type (empty, 10,000 characters, control
characters, emoji, right-to-left text): input is cleaned and capped before it is compared.
Everything a grader needs beyond the prompt (a computed value, the shown order of items or
options, the major-system decoder) is passed in, so the graders stay pure and fast.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from palace.review import choice_words
from palace.review.answers import (  # noqa: F401 - re-exported: graders.clean etc.
    CLOSE_RATIO,
    MAX_ANSWER_CHARS,
    Verdict,
    char_diff,
    clean,
    compare_numbers,
    format_value,
    is_shape,
    key_words,
    normalise_text,
    one_letter_typo,
    parse_number,
    parse_shape,
    similarity,
    spelling_slip,
)
from palace.review.choice_words import option_by_meaning
from palace.review.code_match import canonical, same_code
from palace.review.numbers import Number, digit_words, numbers_in, read_number

# A near miss must not preselect a passing rating: wrong and close ⇒ Again, right ⇒ Good.
SUGGESTED_RATING: dict[str, int] = {"wrong": 1, "close": 1, "right": 3}
TRAP_NOTE = "that is the confusion this prompt tests: see the story"


class AskAgain(ValueError):
    """What was typed is not an answer to this prompt (a letter that is not an option, an
    ambiguous start of two options): ask again, grade nothing."""


@dataclass(frozen=True)
class Grade:
    """The outcome of grading one answer.

    `diff` is a sequence of (op, text) with op "=" (same), "-" (expected but missing), "+"
    (typed but not expected), set for near misses so the screen can show what differed.
    """

    verdict: Verdict
    expected: str
    detail: str = ""
    credit: float = 0.0
    diff: tuple[tuple[str, str], ...] = field(default=())
    overridden: bool = False  # the learner pressed "I was right"

    @property
    def right(self) -> bool:
        return self.verdict == "right"

    @property
    def suggested_rating(self) -> int:
        """The fsrs rating the screen preselects: right ⇒ Good, anything else ⇒ Again."""
        return SUGGESTED_RATING[self.verdict]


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


def _numbers_match(given: str, answer: str, tolerance: float) -> bool | None:
    """None when the answer is not a number (or the typed text holds none); else whether they
    are the same number. An expected '79 %' also takes '79' (a percentage without its sign)
    and '0.79'; 'every 65 episodes' is 65; '7,056 and 28,224' needs both, in order."""
    typed, expected = read_number(clean(given)), read_number(clean(answer))
    if expected is None:
        wanted = numbers_in(clean(answer))
        if wanted is None or len(wanted) < 2:
            return None
        got = numbers_in(clean(given))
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
    if expected.percent and not typed.percent:
        candidates.append(typed.value / 100)
    return any(_same(v, expected.value, tolerance) for v in candidates)


_NEGATION = re.compile(r"\b(?:not|no|never|isn't|aren't|without|except|rather|instead|nor)\b")


def _names(given_key: str, answer_key: str, trap_keys: Sequence[str], given: str,
           accepted_keys: Sequence[str]) -> bool:
    """The accepted answer said with a few more words ('computing the Bellman targets' for
    'the Bellman target', 'off-policy learning'): never with a negation, or a trap in the
    words left once the accepted answers are taken out ("next state s'" is fine, "s" alone
    is the trap)."""
    words, wanted = given_key.split(), answer_key.split()
    extra = len(words) - len(wanted)
    if len(answer_key) < 3 or not 1 <= extra <= 3:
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


_PAREN_TAIL = re.compile(r"^(.*\S)\s*\(([^()]*)\)\s*\.?$")


def _equation_value(given: str) -> str | None:
    """'210*160 = 33600', '0.99^10 = 0.904': one number when every side agrees."""
    sides = [side.strip() for side in given.split("=")]
    if len(sides) < 2 or not all(sides):
        return None
    values = [read_number(side) for side in sides]
    if any(v is None for v in values):
        return None
    last = values[-1].value  # type: ignore[union-attr]
    if all(abs(v.value - last) <= 0.006 * abs(last) + 1e-12 for v in values):  # type: ignore
        return sides[-1]
    return None


def _text_grade(given: str, accepted: Sequence[str], shown: str, *,
                traps: Sequence[str] = (), tolerance: float = 0.0) -> Grade:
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
            if _text_grade(part, accepted, shown, tolerance=tolerance).right:
                return Grade("wrong", shown, f"you ruled out the answer: {part[:40]}")
        if not positive:
            return Grade("wrong", shown, "say what it is, not only what it is not")
        return _text_grade(positive, accepted, shown, traps=traps, tolerance=tolerance)
    trap_keys = [key_words(trap) for trap in traps]
    any_number = False
    for answer in accepted:
        match = _numbers_match(given, answer, tolerance)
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
        if _names(given_key, key_words(answer), trap_keys, given, accepted_keys) and \
                read_number(clean(answer)) is None:
            return Grade("right", shown, credit=1.0)
    # '0.00025 (2.5e-4)', "s′ (the next state)": the answer with a restatement after it;
    # '210*160 = 33600': a worked answer. Each is graded by its own answer part.
    for part in _alternate_parts(clean(given)):
        if _text_grade(part, accepted, shown, traps=traps, tolerance=tolerance).right:
            return Grade("right", shown, credit=1.0)
    if any_number:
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


def _alternate_parts(given: str) -> list[str]:
    parts = []
    # 'y = r (no bootstrap)' restates; '0.99 (or 0.995)' hedges between two answers
    if (m := _PAREN_TAIL.match(given)) and not re.match(r"\s*(?:(?:or|nor)\b|no\s*[,;:])",
                                                         m.group(2), re.IGNORECASE):
        parts.append(m.group(1))
    if (value := _equation_value(given)) is not None:
        parts.append(value)
    return parts


# ---------------------------------------------------------------- one grader per kind


_OF_TOTAL = re.compile(r"^\s*(\S+)\s+(?:of|out\s+of)\s+(?:the\s+)?(\S+)\b(.*)$", re.IGNORECASE)


def _of_the_question(given: str, question: str) -> str:
    """'2 of 6' (or '2 out of the 6 actions') answers 'how many of the 6 …?' with 2, when 6 is
    the question's own total; any other total is the learner's and stays in the answer."""
    m = _OF_TOTAL.match(clean(given))
    if not m or not question:
        return given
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
    return _text_grade(_of_the_question(given, question), answers, shown, traps=traps,
                       tolerance=tolerance)


def option_letter(index: int) -> str:
    return chr(ord("a") + index)


_LETTER = re.compile(r"^\(?([a-z])\s*[).:]?$")
_ARTICLE = re.compile(r"^(?:the|a|an)\s+")
_LETTER_PREFIX = re.compile(r"^\(?([a-z])\s*[).:]\s+")


def grade_choice(options: Sequence[str], answer: str, given: str,
                 option_order: Sequence[int] | None = None) -> Grade:
    """The shown letter of the right option, or the option's text, or the unique start of it.

    `option_order[k]` is the index (in `options`) of the option shown with letter k; the
    expected answer is shown as 'c) text' in the shown letters. A letter that is not shown,
    or text that names no option or several, raises AskAgain.
    """
    order = list(option_order) if option_order is not None else list(range(len(options)))
    right_index = ord(answer.strip().lower()[:1] or "?") - ord("a")
    right_text = options[right_index] if 0 <= right_index < len(options) else ""
    right_shown = order.index(right_index) if right_index in order else right_index
    shown = f"{option_letter(right_shown)}) {right_text}"
    typed = clean(given).casefold().rstrip(".!")
    letters = f"a–{option_letter(len(order) - 1)}"
    if not typed:
        return Grade("wrong", shown, "no answer")

    def chosen(index: int) -> Grade:
        if index == right_index:
            return Grade("right", shown, credit=1.0)
        return Grade("wrong", shown, f"you chose {option_letter(order.index(index))}) "
                     f"{options[index]}")

    texts = [normalise_text(option) for option in options]
    typed_text = normalise_text(typed)
    if typed_text in texts:  # an option's whole text (also a one-letter option)
        return chosen(texts.index(typed_text))
    compact = [text.replace(" ", "") for text in texts]  # 'requires_grad=False' spaced or not
    if typed_text.replace(" ", "") in compact and len(typed_text) > 1:
        return chosen(compact.index(typed_text.replace(" ", "")))
    if m := _LETTER.match(typed):
        k = ord(m.group(1)) - ord("a")
        if 0 <= k < len(order):
            return chosen(order[k])
        raise AskAgain(f"{m.group(1)} is not one of the options: type {letters} or the start "
                       "of an option")
    if m := _LETTER_PREFIX.match(typed):  # 'b) the reward': the letter decides
        k = ord(m.group(1)) - ord("a")
        if 0 <= k < len(order):
            return chosen(order[k])
    bare = [_ARTICLE.sub("", text) for text in texts]  # 'reward' starts 'The reward'
    typed_bare = _ARTICLE.sub("", typed_text)
    starts = [i for i, text in enumerate(texts) if typed_text and text.startswith(typed_text)]
    if not starts and typed_bare:
        starts = [i for i, text in enumerate(bare) if text.startswith(typed_bare)]
    if len(starts) == 1:
        return chosen(starts[0])
    if len(starts) > 1:
        raise AskAgain(f"'{typed[:30]}' starts {len(starts)} options: type more, or {letters}")
    slips = [i for i, text in enumerate(texts) if spelling_slip(typed_text, text)]
    if len(slips) == 1:
        if slips[0] == right_index and one_letter_typo(typed_text, texts[right_index]):
            return Grade("right", shown, f"spelled {texts[right_index]}", 1.0,
                         char_diff(typed_text, texts[right_index]))
        if slips[0] == right_index:
            return Grade("close", shown, "a spelling slip", 0.5,
                         char_diff(typed_text, texts[right_index]))
        return chosen(slips[0])
    if (index := _option_by_words(typed, options)) is not None:
        return chosen(index)
    if (index := option_by_meaning(typed, options)) is not None:
        return chosen(index)  # the learner's own words for one option (choice_words.py)
    raise AskAgain(f"that names no option: type {letters} or the start of an option")


def _option_by_words(typed: str, options: Sequence[str]) -> int | None:
    """The one option a learner's own shortening of it names ('nobody labels the right
    action, only a delayed reward'): at least 3/4 of the typed key words (two or more) are
    that option's, a quarter more than of any other option's; a negation the option does
    not have never names it."""
    words = set(key_words(typed).split())
    if len(words) < 2:
        return None
    negations = len(_NEGATION.findall(normalise_text(typed)))
    scores = []
    for option in options:
        own = set(key_words(option).split())
        fair = negations <= len(_NEGATION.findall(normalise_text(option))) and not (
            choice_words.words(typed).negated & choice_words.words(option).positive)
        scores.append(sum(word in own for word in words) / len(words) if fair else 0.0)
    best = max(range(len(options)), key=scores.__getitem__)
    rest = max((score for i, score in enumerate(scores) if i != best), default=0.0)
    if scores[best] >= 0.75 and scores[best] - rest >= 0.25:
        return best
    # a short option said with one word more ('the done flag' for 'done'), inside no other
    inside = [i for i, option in enumerate(options) if (own := set(key_words(option).split()))
              and own <= words and len(words - own) <= 1 and scores[i] > 0]
    return inside[0] if len(inside) == 1 else None


# Separators a learner may type between item names, strongest first: items themselves may
# contain commas or arrows, so only the strongest one present splits.
_ORDER_SEPARATORS = ("\n", ";", "|", "→", "->", "=>", ">", ",", " - ", " then ")
_ORDER_NUMBERS = re.compile(r"^[\d\s,;|>→\-–—=.:/+)(\[\]]+$")


def _name_score(part: str, name: str) -> float:
    """How well a typed part names an item: similar text, or its words all in the item
    (compared by their stems: 'observe' names 'The agent observes the current state')."""
    words = key_words(part).split() or part.split()  # 'a' is a filler word, and an item
    name_words = set(key_words(name).split()) | set(name.split())
    cover = sum(1 for w in words if w in name_words) / len(words) if words else 0.0
    return max(similarity(part, name), cover * 0.95)


def _items_by_name(typed: str, items: Sequence[str]) -> list[int | None]:
    names = [normalise_text(item) for item in items]
    text = normalise_text(typed)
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
    parts = typed.split(separator) if separator else [typed]
    sequence: list[int | None] = []
    for part in parts[: len(names) * 2]:
        part_text = normalise_text(part)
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
        sequence = _items_by_name(typed, items)
    in_place = sum(1 for i, item in enumerate(sequence[:n]) if item == i)
    credit = in_place / n if n else 0.0
    detail = f"{in_place} of {n} in place"
    if len(sequence) != n:
        detail += f" (you gave {len(sequence)} items, there are {n})"
    if in_place == n and len(sequence) == n:
        return Grade("right", shown, detail, 1.0)
    return Grade("wrong", shown, detail, credit)


def _code(text: str) -> str:
    """Code compared without whitespace, with one kind of quote, `dim=` and `index=` optional
    (torch takes `max(1)` as `max(dim=1)`, `gather(1, i)` as `gather(dim=1, index=i)`) and a
    leading '.' optional (the dot is in view before the blank)."""
    code = "".join(text.split()).replace('"', "'")
    code = re.sub(r"(?<=[(,])(?:dim|index)=", "", code)  # gather(1, idx) is gather(dim=1, index=idx)
    code = _WHOLE_FLOAT.sub(r"\1", code).rstrip(",")  # div_(255.) is div_(255.0), 'x=1,' 'x=1'
    return code[1:] if code.startswith(".") else code


# A whole number written as a float literal (255.0, 255.): the same divisor or factor in a
# float expression, so the cloze compares it as the integer.
_WHOLE_FLOAT = re.compile(r"(?<![\w.])(\d+)\.0*(?![\w.])")


# Words a learner may put before the code ('with replace=False', 'use optim.RMSprop'); only
# stripped when the whole answer does not parse as code.
_PROSE_BEFORE_CODE = re.compile(r"^(?:with|using|use|pass|passing|set|setting|via|by)\s+(?=\S)",
                                re.IGNORECASE)


def grade_cloze(fragment: str, given: str, *, traps: Sequence[str] = (),
                accept: Sequence[str] = ()) -> Grade:
    """The hidden fragment of the live source (or one of the prompt's `accept` writings),
    compared as code where both parse (palace/review/code_match.py: keyword or positional
    arguments, commuted operands, torch.float for torch.float32 and the like are the same
    code), else as text; whitespace and quote style never count, case does (a near miss in
    case or spelling is close, a different symbol or number wrong)."""
    text = clean(given)
    if canonical(text) is None and (m := _PROSE_BEFORE_CODE.match(text)):
        text = text[m.end():]  # 'with replace=False': the code, said in a sentence
    typed = _code(text)
    expected = _code(fragment)
    if not typed:
        return Grade("wrong", fragment, "no answer")

    def same(other: str) -> bool:
        return typed == _code(other) or bool(same_code(text, other))

    if same(fragment) or any(same(other) for other in accept):
        return Grade("right", fragment, credit=1.0)
    if any(same(trap) for trap in traps):
        return Grade("wrong", fragment, TRAP_NOTE)
    if typed.casefold() == expected.casefold():
        return Grade("close", fragment, "check the case", 0.5, char_diff(typed, expected))
    if spelling_slip(typed, expected):
        return Grade("close", fragment, "a spelling slip", 0.5, char_diff(typed, expected))
    return Grade("wrong", fragment)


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
        return _text_grade(_of_the_question(given, question), [repr(expected)], shown,
                           traps=traps, tolerance=tolerance)
    return _text_grade(given, [shown], shown, traps=traps, tolerance=tolerance)


_ARTICLES = {"the", "a", "an", "some", "two", "big", "my"}
_VOWELS = set("aeiouy")


def _peg_words(text: str) -> list[str]:
    words = re.findall(r"[^\W\d_]+", clean(text).casefold())
    return [w for w in words if w not in _ARTICLES] or words


def grade_peg(
    number: str,
    direction: str,
    palace_word: str,
    given: str,
    word_to_number: Callable[[str], str],
    story_words: frozenset[str] = frozenset(),
) -> Grade:
    """Major-system pegs. to_word: any real word whose consonants spell the number is right
    ('the fire', 'fire.'), and so are the story's own words for it (`story_words`: "two MOONS
    (32)" makes 'moons' right for 32, though its s spells a 0); any other plural spells its s
    ('shoes' is 60, not 6). Bare consonants such as 'fr' are not words. to_number: the digits
    of the palace's word, exactly ('01' ≠ '1')."""
    if direction == "to_number":
        typed = "".join(clean(given).split()).rstrip(".!%")  # '20 %' for the fill percentage
        typed = digit_words(clean(given)) or typed  # 'zero zero', 'double zero' for 00
        if not typed:
            return Grade("wrong", number, "no answer")
        if typed == number:
            return Grade("right", number, credit=1.0)
        spelled = read_number(clean(given))
        if typed.isdigit() and len(typed) < 6 and int(typed) == int(number):
            return Grade("wrong", number, f"{typed} and {number} are different pegs")
        if spelled is not None and not typed.isdigit() and spelled.value == int(number) \
                and (len(number) == 1 or not number.startswith("0")):
            return Grade("right", number, credit=1.0)  # 'four' for 4, 'eighty-four' for 84
        return Grade("wrong", number, f"{palace_word} spells {number}")
    shown = palace_word
    words = _peg_words(given)
    if not words:
        return Grade("wrong", shown, "no answer")
    phrase = " ".join(words)
    if phrase == normalise_text(palace_word):
        return Grade("right", shown, credit=1.0)

    def spells(word: str) -> bool:
        if len(word) < 2 and word not in ("a", "i") or not _VOWELS & set(word):
            return False  # 'fr', 'kt', 't': consonants are not a word
        try:
            decoded = word_to_number(word)
        except ValueError:
            return False
        return decoded == number or word in story_words

    if len(words) > 1 and (palace_word.casefold() in words or story_words & set(words)):
        return Grade("right", shown, credit=1.0)  # 'popeye the sailor': the peg, and more
    if all(_VOWELS & set(w) for w in words) and (spells(phrase.replace(" ", "")) or
                                                 spells(words[-1])):
        note = "" if words[-1] == palace_word.casefold() else \
            f"your peg spells {number}; the palace uses {palace_word}"
        return Grade("right", shown, note, 1.0)
    try:
        spelled = word_to_number(phrase)
    except ValueError:
        spelled = ""
    # 'chain' for 'chair' is another peg (62), not a slip: close only when it spells nothing
    if not spelled and spelling_slip(phrase, normalise_text(palace_word)):
        return Grade("close", shown, "a spelling slip", 0.5, char_diff(phrase, palace_word))
    if not any(_VOWELS & set(w) for w in words):
        return Grade("wrong", shown, f"{phrase[:40]} is not a word: a peg is a word you can "
                     "picture")
    detail = f"{phrase[:40]} spells {spelled}" if spelled else f"{phrase[:40]} spells no number"
    return Grade("wrong", shown, detail)


# ---------------------------------------------------------------- dispatch


def grade(
    prompt: Any,
    given: str,
    *,
    expected_value: Any = None,
    shown_order: Sequence[int] | None = None,
    option_order: Sequence[int] | None = None,
    palace_word: str | None = None,
    word_to_number: Callable[[str], str] | None = None,
    **context: Any,
) -> Grade:
    """Grade `given` for `prompt` (any object with the Prompt fields of docs/CONTENT.md) by
    its kind's grader (palace/review/kinds/), with what `prepare` left in the view's
    grade_context (a kind of its own may add keys); ValueError for an unknown kind.

    Raises AskAgain when `given` is not an answer to this prompt (the screen asks again)."""
    from palace.review import kinds

    context.update(expected_value=expected_value, shown_order=shown_order,
                   option_order=option_order, palace_word=palace_word,
                   word_to_number=word_to_number)
    return kinds.of(prompt).grade(prompt, given, context)
