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

Verdict = Literal["right", "close", "wrong"]

# Longer answers are cut before comparing: no real answer is this long, and difflib is
# quadratic, so a pasted novel must not freeze the review screen.
MAX_ANSWER_CHARS = 500
NUMBER_REL_TOL = 1e-4  # equal numbers: 0.99 vs 0.9900001
NUMBER_CLOSE_REL = 0.05  # near miss for numbers: within 5 %


def clean(text: object) -> str:
    """NFKC-normalise, drop control and format characters (incl. bidi marks), cap the length."""
    if not isinstance(text, str):
        text = "" if text is None else str(text)
    text = unicodedata.normalize("NFKC", text[: MAX_ANSWER_CHARS * 4])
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


def normalise_text(text: object) -> str:
    """Case, spacing and punctuation do not count: 'Frame-skipping!' == 'frame skipping'."""
    text = clean(text).casefold().translate(_KEYBOARD)
    text = "".join(" " if unicodedata.category(ch).startswith("P") else ch for ch in text)
    return " ".join(text.split())


_SCI = re.compile(r"^([-+]?(?:\d+\.?\d*|\.\d+))\s*(?:[x×*·]\s*10\s*(?:\^|\*\*)\s*([-+]?\d+))$")
_POW = re.compile(r"^10\s*(?:\^|\*\*)\s*([-+]?\d+)$")
_THOUSANDS = re.compile(r"^[-+]?\d{1,3}(,\d{3})+(\.\d+)?$")
_FRACTION = re.compile(r"^([-+]?\d+)\s*/\s*(\d+)$")


def parse_number(text: object) -> float | None:
    """A number as a learner may type it: '0.99', '.99', '99 %', '1e-4', '10^-4', '1,000', '1/4'."""
    s = clean(text).replace("−", "-").replace("_", "").strip()
    if not s or len(s) > 40:
        return None
    scale = 1.0
    if s.endswith("%"):
        s, scale = s[:-1].strip(), 0.01
    if _THOUSANDS.match(s) or _THOUSANDS.match(s.replace(" ", ",")):
        s = s.replace(",", "").replace(" ", "")  # '1,000' and '100 800' are one number
    s = re.sub(r"(?<=[\d.])\s+(?=[eE]|$)|(?<=[eE^*])\s+|^([-+])\s+", r"\1", s)
    value: float | None = None
    try:
        value = float(s)
    except ValueError:
        if m := _SCI.match(s):
            value = float(m.group(1)) * 10.0 ** int(m.group(2))
        elif m := _POW.match(s):
            value = 10.0 ** int(m.group(1))
        elif (m := _FRACTION.match(s)) and int(m.group(2)) != 0:
            value = int(m.group(1)) / int(m.group(2))
    if value is None or not math.isfinite(value):
        return None
    return value * scale


def compare_numbers(given: float, expected: float) -> Verdict:
    if math.isclose(given, expected, rel_tol=NUMBER_REL_TOL, abs_tol=1e-12):
        return "right"
    if expected != 0 and abs(given - expected) / abs(expected) <= NUMBER_CLOSE_REL:
        return "close"
    return "wrong"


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
_SHAPE = re.compile(r"^[\[\(]*\s*\d+(?:\s*(?:,|x|×|\*|by)\s*\d+)*\s*,?\s*[\]\)]*$", re.IGNORECASE)


def parse_shape(text: object) -> tuple[int, ...] | None:
    """'(6, 3)', '6x3', '6 × 3', '[6,3]', 'torch.Size([6, 3])', '6 by 3' → (6, 3)."""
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
