"""The major system: the consonant rules decode words, and every peg in major.toml is right."""

from __future__ import annotations

import pytest

from palace.major import ALL_NUMBERS, load_major, word_to_number


def is_valid_peg(word: str, number: str) -> bool:
    """Whether `word` encodes exactly `number` under the consonant rules ("ball", "95")."""
    return bool(word.strip()) and word_to_number(word) == str(number).strip()

ARTICLE_PEGS = {"0": "sea", "1": "tea", "3": "aim", "4": "ear", "00": "SOS", "01": "seat",
                "10": "toes", "84": "fire", "95": "ball", "99": "Popeye"}


@pytest.mark.parametrize("number,word", sorted(ARTICLE_PEGS.items()))
def test_article_pegs_decode(number: str, word: str) -> None:
    assert word_to_number(word) == number


@pytest.mark.parametrize("word,number", [
    ("knife", "28"),    # silent k of kn
    ("light", "51"),    # silent gh
    ("comb", "73"),     # silent b after m
    ("watch", "6"),     # tch is one ch sound (w is free)
    ("judge", "66"),    # dge is one j sound
    ("chalk", "67"),    # silent l of alk
    ("box", "970"),     # x is k + s
    ("ball", "95"),     # a double letter is one sound
    ("cage", "76"),     # hard c, soft g
    ("city", "01"),     # soft c
    ("phone", "82"),    # ph is f
    ("thumb", "13"),    # th is t-like, mb silent b
    ("nation", "262"),  # ti before on sounds sh
    ("get", "71"),      # a hard g before e (listed exception)
    ("laugh", "58"),    # gh that sounds f (listed exception)
    ("dough", "1"),     # gh that is silent
    ("sugar", "674"),   # s that sounds sh (listed exception)
    ("ghost", "701"),   # gh at the start is a hard g
    ("big toes", "9710"),
    ("", ""),
])
def test_rules(word: str, number: str) -> None:
    assert word_to_number(word) == number


def test_is_valid_peg() -> None:
    assert is_valid_peg("fire", "84")
    assert is_valid_peg("Fire!", "84")
    assert is_valid_peg("fairy", "84")  # any word with the right sounds counts
    assert not is_valid_peg("fire", "85")
    assert not is_valid_peg("", "")
    assert not is_valid_peg("fires", "84")


def test_major_toml_is_complete_and_consistent() -> None:
    major = load_major()
    assert set(major.pegs) == set(ALL_NUMBERS)
    assert set(major.rules) == {str(d) for d in range(10)}
    wrong = {n: (w, word_to_number(w)) for n, w in major.pegs.items() if not is_valid_peg(w, n)}
    assert wrong == {}
    for number, word in ARTICLE_PEGS.items():
        assert major.peg(number) == word
