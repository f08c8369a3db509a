"""Grading a major-system peg: a word for a number, or the number of the palace's word."""

from __future__ import annotations

import re
from collections.abc import Callable

from palace.review.answers import char_diff, clean, normalise_text, spelling_slip
from palace.review.numbers import digit_words, read_number
from palace.review.verdicts import Grade

# '32 (moon)', '95 (b, l)', '84 (f = 8, r = 4)', '84 — f is 8, r is 4': a note after the
# number, in brackets or after a dash, colon or comma, with no digit in it or with the
# number's own digits in order (its working; '84 — no, 48' states another number and is kept
# whole, so it is wrong); "it's 84", 'the number 4', 'the number is 84': words before it.
_NOTE_TAIL = re.compile(r"^(.*?\S)\s*\(([^()]*)\)\s*\.?$")
_NOTE_AFTER = re.compile(r"^(.*?\S)\s*(?:[—–:;,=→]|->|--|\s-\s|\.\s|"
                         r"\s(?:because|since|as|so)\b)\s*(.*)$", re.IGNORECASE)
# the working first, then the number: 'f=8, r=4 so 84', 'f is 8 and r is 4 → 84'
_NOTE_BEFORE = re.compile(r"^(.*\S)\s*(?:\bso\b|→|->|=|:|,|\bgives\b|\bmakes\b|\bthat'?s\b)"
                          r"\s*(\S[^=→:,]*?)\s*[.!]?$", re.IGNORECASE)
_SAID_BEFORE = re.compile(r"^(?:(?:it\s*'?s|it\s+is|that\s*'?s|that\s+is|the\s+answer\s+is)"
                          r"\s+)?(?:the\s+)?(?:number|peg)\s*(?:is\s+|:\s*)?(?=\S)|"
                          r"^(?:it\s*'?s|it\s+is|that\s*'?s|that\s+is|the\s+answer\s+is)\s+",
                          re.IGNORECASE)
_DIGIT_BY_DIGIT = re.compile(r"\d(?:\s*[,\-–—]\s*\d)+")  # '8, 4', '8-4': 84 digit by digit
_DIGIT_NAMES = {"zero": "0", "one": "1", "two": "2", "three": "3", "four": "4", "five": "5",
                "six": "6", "seven": "7", "eight": "8", "nine": "9"}


def _digits_of(text: str) -> str:
    """The digits a note states, in order, digit words too ('f is eight' has 8)."""
    return "".join(_DIGIT_NAMES.get(token, token) for token in
                   re.findall(r"\d+|[^\W\d_]+", text.casefold())
                   if token.isdigit() or token in _DIGIT_NAMES)


def _number_said(given: str) -> str:
    """The number part of a to_number answer: a note after it that decodes or restates it
    and 'it's' or 'the number' before it are not digits of the peg."""
    text = _SAID_BEFORE.sub("", clean(given).replace("’", "'").strip())
    if digit_words(text) or read_number(text) is not None or _DIGIT_BY_DIGIT.fullmatch(text):
        return text  # 'zero, zero' and '0, 0' are 00 itself, no number and its note
    for pattern, number_at in ((_NOTE_TAIL, 1), (_NOTE_AFTER, 1), (_NOTE_BEFORE, 2)):
        if (m := pattern.match(text)) is not None:
            head = _SAID_BEFORE.sub("", m.group(number_at))
            note = _digits_of(m.group(3 - number_at))
            value = read_number(head)
            if not (head.isdigit() or value is not None or digit_words(head)):
                continue  # the note's other side must be the number alone
            own = "".join(re.findall(r"\d", head)) or digit_words(head) or ""
            if note in ("", own) or (value is not None and note == f"{value.value:g}"):
                return head
    return text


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
        given = _number_said(given)
        typed = "".join(clean(given).split()).rstrip(".!%")  # '20 %' for the fill percentage
        typed = digit_words(clean(given)) or typed  # 'zero zero', 'double zero' for 00
        if _DIGIT_BY_DIGIT.fullmatch(clean(given).strip()):
            typed = "".join(re.findall(r"\d", given))  # '8, 4' and '8-4': its digits one by one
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
