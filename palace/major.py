"""The major system: numbers as consonant sounds, so 84 becomes "fire" and 95 "ball".

`word_to_number` decodes an English word by its *sounds*, spelled out with a handful of rules
that are good enough for concrete peg words (not a full phonetic dictionary):

    0 s z soft-c   1 t d th   2 n   3 m   4 r   5 l   6 j sh ch tch dg soft-g
    7 k ck q hard-c hard-g    8 f v ph   9 p b        (vowels and w, h, y carry no number)

Double letters are one sound ("ball" → 95), x is the two sounds k+s (→ 70), and common silent
letters are dropped: the k of "kn", the g of "gn", the b of "mb", the gh of "light", the t of
"watch", the d of "judge", the l of "chalk".
"""

from __future__ import annotations

import functools
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

# Spellings replaced by a marker for their sound before single letters are read. Order matters:
# longer and more specific patterns first. Markers: S=sh-sound (6), K=hard k (7), T=t-sound (1).
_SPELLINGS: list[tuple[str, str]] = [
    (r"^kn", "n"), (r"^gn", "n"), (r"^wr", "r"), (r"^ps", "s"), (r"^pn", "n"),
    (r"mb$", "m"), (r"mn$", "m"),
    (r"ght", "T"), (r"^gh", "K"), (r"gh", ""),
    (r"tch", "S"), (r"dge", "S"), (r"dg", "S"),
    (r"ti(?=on)", "S"), (r"si(?=on)", "S"),
    (r"sch", "sK"), (r"^chr", "Kr"), (r"ch", "S"), (r"sh", "S"),
    (r"th", "T"), (r"ph", "f"),
    (r"(?<=[aeiou])lk", "K"),
    (r"ck", "K"), (r"qu", "K"), (r"q", "K"), (r"x", "Ks"),
    (r"c(?=[eiy])", "s"), (r"c", "K"),
    (r"g(?=[eiy])", "j"), (r"g", "K"),
]
# A peg written into a card's text as `word (NN)` ("binoculars of fire (84)", "two MOONS (32)").
PEG_IN_TEXT = re.compile(r"([A-Za-z]+)\s*\((\d{1,2})\)")

_SOUNDS = {"s": "0", "z": "0", "t": "1", "d": "1", "T": "1", "n": "2", "m": "3", "r": "4",
           "l": "5", "j": "6", "S": "6", "K": "7", "k": "7", "f": "8", "v": "8", "p": "9", "b": "9"}
# Words whose g is hard before e/i/y (the rule above would make it soft), and other
# spellings the rules get wrong, decoded as they sound.
_EXCEPTIONS = {"get": "71", "give": "78", "girl": "745", "gift": "781", "tiger": "174",
               "geese": "70", "finger": "8274", "anger": "274",
               # gh that sounds f, and s or c that sounds sh
               "laugh": "58", "cough": "78", "rough": "48", "tough": "18", "enough": "28",
               "sugar": "674", "sure": "64", "ocean": "62"}


class MajorError(ValueError):
    """A malformed major.toml (the checker reports these as content errors)."""


def word_to_number(word: str) -> str:
    """The digits a word encodes by its consonant sounds ("fire" → "84", "Popeye" → "99").

    Several words are decoded one after another ("big toes" → "9710"); non-letters are skipped.
    """
    return "".join(_decode_one(part) for part in re.findall(r"[a-z]+", word.lower()))


def _decode_one(word: str) -> str:
    if word in _EXCEPTIONS:
        return _EXCEPTIONS[word]
    word = re.sub(r"([a-z])\1", r"\1", word)  # a doubled letter is one sound: ball, lasso
    for pattern, sound in _SPELLINGS:
        word = re.sub(pattern, sound, word)
    # A spelling can leave the same sound twice in a row ("sc" in "scene"): still one sound.
    word = re.sub(r"([a-zA-Z])\1", r"\1", word)
    return "".join(_SOUNDS[ch] for ch in word if ch in _SOUNDS)


@dataclass(frozen=True)
class Major:
    rules: dict[str, str]  # digit → its consonant sounds, as text for the learner
    pegs: dict[str, str]  # number as written ("0".."9", "00".."99") → peg word

    def peg(self, number: str) -> str:
        return self.pegs[str(number)]


ALL_NUMBERS: tuple[str, ...] = tuple(str(d) for d in range(10)) + tuple(f"{n:02d}" for n in range(100))


def major_path() -> Path:
    from palace.content import content_root

    return content_root() / "major.toml"


@functools.cache
def load_major(path: str | None = None) -> Major:
    """Rules and pegs from content/major.toml (or `path`); MajorError on a malformed file."""
    file = Path(path) if path is not None else major_path()
    try:
        data = tomllib.loads(file.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise MajorError(f"{file}: {exc}") from None
    rules, pegs = data.get("rules"), data.get("pegs")
    if not isinstance(rules, dict) or not isinstance(pegs, dict):
        raise MajorError(f"{file}: needs a [rules] and a [pegs] table")
    return Major(rules={str(k): str(v) for k, v in rules.items()},
                 pegs={str(k): str(v) for k, v in pegs.items()})
