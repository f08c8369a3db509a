"""Grading a choice answer: the shown letter, the option's text or its unique start, a
spelling slip of it, or the learner's own words for one option (choice_words.py)."""

from __future__ import annotations

import re
from collections.abc import Sequence

from palace.review import choice_polarity, choice_ranges, choice_words
from palace.review.answers import (
    char_diff,
    clean,
    key_words,
    normalise_text,
    one_letter_typo,
    spelling_slip,
)
from palace.review.choice_words import option_by_meaning
from palace.review.text_grade import _ARTICLE, _NEGATION
from palace.review.verdicts import AskAgain, Grade


def option_letter(index: int) -> str:
    return chr(ord("a") + index)


# "can't", "cannot" and "can not" are one spelling, so "it can't" starts "It cannot: …".
_CONTRACTION = re.compile(r"\b(can)(?:'t|not)\b|\b(won)'t\b|\b(\w+)n't\b", re.IGNORECASE)


def _expanded(text: str) -> str:
    def one(m: re.Match) -> str:
        if m.group(1):
            return f"{m.group(1)} not"
        return "will not" if m.group(2) else f"{m.group(3)} not"

    return _CONTRACTION.sub(one, text.replace("’", "'"))


_LETTER = re.compile(r"^\(?([a-z])\s*[).:]?$")
_LETTER_PREFIX = re.compile(r"^\(?([a-z])\s*[).:]\s+")


def grade_choice(options: Sequence[str], answer: str, given: str,
                 option_order: Sequence[int] | None = None,
                 accept: Sequence[str] = ()) -> Grade:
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

    texts = [normalise_text(_expanded(option)) for option in options]
    typed_text = normalise_text(_expanded(typed))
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
    if len(starts) > 1 and len(whole := _whole_phrase(typed_text, [options[i] for i in starts])) == 1:
        return chosen(starts[whole[0]])  # 'after update k' ends a phrase of one, not 'k − 1'
    if len(starts) > 1:
        raise AskAgain(f"'{typed[:30]}' starts {len(starts)} options: type more, or {letters}")
    opposite = Grade("wrong", shown, "that says the opposite of the right option")

    def said(index: int) -> Grade:  # in the learner's own words: they must not contradict it
        if index == right_index and (choice_polarity.denies(clean(given), right_text) or
                                     choice_polarity.contradicts(given, right_text) or
                                     choice_ranges.contradicts(given, right_text)):
            return opposite
        return chosen(index)

    slips = [i for i, text in enumerate(texts) if spelling_slip(typed_text, text)]
    if len(slips) == 1:
        if slips[0] == right_index and one_letter_typo(typed_text, texts[right_index]):
            return Grade("right", shown, f"spelled {texts[right_index]}", 1.0,
                         char_diff(typed_text, texts[right_index]))
        if slips[0] == right_index:  # 'subtracting a bool tensor' for 'subtraction with a …':
            if _option_by_words(typed, options) == right_index and not choice_words.crossed(
                    clean(given), right_text) and said(right_index).right:
                return said(right_index)  # the option in other words, not misspelled
            return Grade("close", shown, "a spelling slip", 0.5,
                         char_diff(typed_text, texts[right_index]))
        return chosen(slips[0])

    if (index := option_by_key(typed, accept, len(options))) is not None:
        return said(index)  # a phrase the prompt's `accept` gives for one option
    swapped = Grade("wrong", shown, "the words of an option, paired the other way round")
    if (index := _option_by_words(typed, options)) is not None:
        return swapped if choice_words.crossed(clean(given), options[index]) else said(index)
    if (index := option_by_meaning(clean(given), options)) is not None:
        return said(index)  # the learner's own words for one option (choice_words.py)
    if choice_words.swapped_option(clean(given), options) is not None:
        return swapped
    if choice_ranges.contradicts(given, right_text):
        return opposite  # 'never negative and never above 1' names no option, and bounds
    raise AskAgain(f"that names no option: type {letters} or the start of an option")


_PHRASE_END = re.compile(r"[,;:.!?()—–]|\s[-–—]\s")  # not '−' or '-' in 'k − 1', 'Q-value'


def _whole_phrase(typed_text: str, options: Sequence[str]) -> list[int]:
    """The options (of those the answer starts) in which the answer is a whole phrase: it
    stops where the option's text has a comma, a colon, a bracket or its end, not inside a
    term ('the weights after update k' is the whole start of 'The weights after update k,
    read while …', a cut-off 'The weights after update k − 1, …')."""
    found = []
    for i, option in enumerate(options):
        text = _expanded(clean(option))
        ends = [m.start() for m in _PHRASE_END.finditer(text)] + [len(text)]
        heads = {normalise_text(text[:end]) for end in ends}
        if typed_text in heads or _ARTICLE.sub("", typed_text) in {_ARTICLE.sub("", h) for h in heads}:
            found.append(i)
    return found


_KEY = re.compile(r"^\s*([a-z])\s*:\s*(\S.*)$")


def option_keys(accept: Sequence[str]) -> list[tuple[int, str]]:
    """A choice prompt's `accept` entries, 'c: linear time': (option index, phrase)."""
    keys = []
    for entry in accept:
        if isinstance(entry, str) and (m := _KEY.match(entry.casefold())):
            keys.append((ord(m.group(1)) - ord("a"), m.group(2)))
    return keys


def option_by_key(typed: str, accept: Sequence[str], n: int) -> int | None:
    """The one option whose key phrase the answer says, word for word by key words, with no
    negation the phrase lacks ('not linear time' names nothing; a leading 'no,' that replies
    to a yes/no question is no negation of the phrase)."""
    words = f" {key_words(typed)} "
    reply = re.sub(r"^\s*(?:no|yes)\s*[,:;]", " ", clean(typed).casefold())
    negations = len(_NEGATION.findall(normalise_text(reply)))
    named = set()
    for index, phrase in option_keys(accept):
        key = key_words(phrase)
        if 0 <= index < n and key and f" {key} " in words and \
                negations <= len(_NEGATION.findall(normalise_text(phrase))):
            named.add(index)
    return named.pop() if len(named) == 1 else None


_FUNCTION = frozenset({"at", "every", "each", "after", "before", "when", "while", "per", "all"})


def _option_by_words(typed: str, options: Sequence[str]) -> int | None:
    """The one option a learner's own shortening of it names ('nobody labels the right
    action, only a delayed reward'): at least 3/4 of the typed key words (two or more) are
    that option's, a quarter more than of any other option's; a negation the option does
    not have never names it."""
    # function words ('at', 'every', 'after') say which option only with content words: 'at
    # the end of every episode' shares 'at every … episode' with 'Every 65 episodes, at the
    # target sync', and its one content word of its own, 'end', with the right option
    words = set(key_words(typed).split()) - _FUNCTION
    if len(words) < 2:
        return None
    negations = len(_NEGATION.findall(normalise_text(typed)))
    scores = []
    for option in options:
        own = set(key_words(option).split()) - _FUNCTION
        fair = negations <= len(_NEGATION.findall(normalise_text(option))) and not (
            choice_words.words(typed).negated & choice_words.words(option).positive)
        scores.append(sum(word in own for word in words) / len(words) if fair else 0.0)
    best = max(range(len(options)), key=scores.__getitem__)
    rest = max((score for i, score in enumerate(scores) if i != best), default=0.0)
    if scores[best] >= 0.75 and scores[best] - rest >= 0.25:
        return best
    # a short option said with one word more ('the done flag' for 'done'), inside no other
    inside = [i for i, option in enumerate(options) if (own := set(key_words(option).split())
                                                        - _FUNCTION)
              and own <= words and len(words - own) <= 1 and scores[i] > 0]
    return inside[0] if len(inside) == 1 else None
