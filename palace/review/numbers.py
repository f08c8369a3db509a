"""Reading a number the way a person writes one.

'0.99', '.99', '99 %', '1e-4', '10^-4', '2.5 × 10^-4', '1,000', '100 800', '1/4', '50k',
'65 episodes', 'about 79 %', 'eighty-four', 'minus one', 'negative 1', 'fifty thousand',
'a hundred and twenty-eight', 'zero point nine nine', 'point nine nine', 'one tenth',
'a tenth', 'half', 'a quarter', 'three quarters', 'two and a half', 'none' (0),
'210x160x3', '64 × 7 × 7'. Arithmetic is evaluated by walking its syntax tree, allowing only
numbers and + - * / (never eval). Nothing here raises on any text.

A comma between digits: followed by exactly three digits (in every group) it separates
thousands ('50,000' is fifty thousand, '1,685,667'); otherwise it is a decimal comma ('0,99',
'2,5', '0,00025'). A comma followed by a space separates two numbers ('7056, 28224'). '0,904' is a decimal (no
number's first group of thousands is 0).
"""

from __future__ import annotations

import ast
import math
import re
from dataclasses import dataclass

MAX_NUMBER_CHARS = 60

_UNITS = {w: i for i, w in enumerate(
    "zero one two three four five six seven eight nine ten eleven twelve thirteen fourteen "
    "fifteen sixteen seventeen eighteen nineteen".split())}
_UNITS["oh"] = 0
_TENS = {w: 10 * (i + 2) for i, w in enumerate(
    "twenty thirty forty fifty sixty seventy eighty ninety".split())}
_SCALES = {"hundred": 100, "thousand": 1_000, "million": 1_000_000, "billion": 1_000_000_000}
_SIGN_WORDS = {"minus": -1, "negative": -1, "plus": 1, "positive": 1}
# Fractions said in words: 'a tenth', 'one half', 'three quarters', 'two and a half'.
_DENOMINATORS = {"half": 2, "halve": 2, "third": 3, "quarter": 4, "fourth": 4, "fifth": 5,
                 "sixth": 6, "seventh": 7, "eighth": 8, "ninth": 9, "tenth": 10,
                 "hundredth": 100, "thousandth": 1000}
_DIGIT_WORDS = {w: str(n) for w, n in _UNITS.items() if n < 10}
_QUALIFIERS = re.compile(
    r"^(?:about|around|roughly|approximately|approx\.?|circa|ca\.?|nearly|almost|exactly|"
    r"just|only|~|≈|=|is)\s*", re.IGNORECASE)
_SUFFIX = re.compile(r"^([-+]?(?:\d+\.?\d*|\.\d+))\s*([km])$", re.IGNORECASE)
_SCI = re.compile(r"^([-+]?(?:\d+\.?\d*|\.\d+))\s*[x×*·]\s*10\s*(?:\^|\*\*)\s*([-+]?\d+)$")
_POW = re.compile(r"^10\s*(?:\^|\*\*)\s*([-+]?\d+)$")
_THOUSANDS = re.compile(r"^[-+]?[1-9]\d{0,2}(?:[, ]\d{3})+(?:\.\d+)?$")
_DECIMAL_COMMA = re.compile(r"^[-+]?\d*,\d+$")
_ARITHMETIC = re.compile(r"^[\d.,\s+\-*/×x·()^]+$")  # a comma only as thousands (below)
_TRAILING_WORD = re.compile(r"^(.*?\S)\s+[a-z][a-z\-']*$", re.IGNORECASE)
_PERCENT = re.compile(r"\s*(?:%|percent|per\s*cent|pct)$", re.IGNORECASE)


@dataclass(frozen=True)
class Number:
    value: float
    percent: bool = False  # written with a % sign (value already divided by 100)


def _words(text: str) -> float | None:
    """English number words: 'eighty-four', 'one hundred and five', 'fifty thousand',
    'zero point nine nine', 'a tenth', 'two and a half', 'none'."""
    words = text.lower().replace("-", " ").replace(",", " ").split()
    if not words:
        return None
    sign = 1
    if words[0] in _SIGN_WORDS:
        sign = _SIGN_WORDS[words.pop(0)]
        if not words:
            return None
    if words == ["none"]:
        return 0.0
    if len(words) == 1 and (n := _plain(words[0])) is not None:
        return sign * n
    if "point" in words:  # 'zero point nine nine', 'point nine nine'
        at = words.index("point")
        digits = [_DIGIT_WORDS.get(w, w if w.isdigit() else "") for w in words[at + 1:]]
        whole = _integer_words(words[:at]) if at else 0.0
        if whole is None or not digits or not all(digits):
            return None
        return sign * (whole + float("0." + "".join(digits)))
    if (fraction := _fraction_words(words)) is not None:
        return sign * fraction
    value = _integer_words(words)
    return None if value is None else sign * value


def _fraction_words(words: list[str]) -> float | None:
    """'half', 'a half', 'a tenth', 'one tenth', 'three quarters', 'two and a half'."""
    last = words[-1]
    denominator = _DENOMINATORS.get(last) or (
        _DENOMINATORS.get(last[:-1]) if last.endswith("s") else None)
    if denominator is None:
        return None
    rest = words[:-1]
    whole = 0.0
    if "and" in rest:  # 'two and a half', 'one and three quarters'
        at = len(rest) - 1 - rest[::-1].index("and")
        whole_value = _integer_words(rest[:at])
        if whole_value is None:
            return None
        whole, rest = whole_value, rest[at + 1:]
    if not rest or rest in (["a"], ["an"]):
        numerator = 1.0
    elif (value := _integer_words(rest)) is not None:
        numerator = value
    else:
        return None
    return whole + numerator / denominator


def _integer_words(words: list[str]) -> float | None:
    """'eighty four', 'a hundred and twenty eight', 'fifty thousand' (words already split)."""
    if not words:
        return None
    if words[0] in ("a", "an") and len(words) > 1 and words[1] in _SCALES:
        words = ["one", *words[1:]]  # 'a hundred and twenty-eight', 'a thousand'
    if len(words) == 1 and (n := _plain(words[0])) is not None:
        return n
    total, current, seen = 0, 0, False
    for word in words:
        if word == "and" and seen:
            continue
        if word in _UNITS:
            current += _UNITS[word]
        elif word in _TENS:
            current += _TENS[word]
        elif word in _SCALES and (seen or word != "hundred"):
            scale = _SCALES[word]
            if scale == 100:
                current = (current or 1) * 100
            else:
                total += (current or 1) * scale
                current = 0
        elif (n := _plain(word)) is not None and not seen:
            current += n
        else:
            return None
        seen = True
    return float(total + current) if seen else None


def _plain(s: str) -> float | None:
    try:
        value = float(s)
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def _power(base: float, exponent: float) -> float:
    # Every operand is a float (_evaluate), so a power is one float operation that overflows
    # rather than freezes ('9^9^9'); the bounds only keep the figures of a sane size:
    # '0.99^100', '0.9995^1000' are the palace's own discounts and decays.
    if abs(exponent) > 10_000 or abs(base) > 1e6:
        raise ValueError("too large a power")
    return base ** exponent


_ALLOWED_OPS = {ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b,
                ast.Mult: lambda a, b: a * b, ast.Div: lambda a, b: a / b, ast.Pow: _power}


def _evaluate(node: ast.AST) -> float:
    if isinstance(node, ast.Expression):
        return _evaluate(node.body)
    if isinstance(node, ast.Constant) and type(node.value) in (int, float):
        return float(node.value)
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
        value = _evaluate(node.operand)
        return -value if isinstance(node.op, ast.USub) else value
    if isinstance(node, ast.BinOp) and type(node.op) in _ALLOWED_OPS:
        return _ALLOWED_OPS[type(node.op)](_evaluate(node.left), _evaluate(node.right))
    raise ValueError("not plain arithmetic")


def arithmetic(text: str) -> float | None:
    """'210x160x3', '64 × 7 × 7', '10,000 / 156', '1 - 0.21': numbers and + - * / only;
    Python's '0.99**10' is '0.99^10'."""
    text = re.sub(r"\*\s*\*", "^", text)
    if not _ARITHMETIC.match(text) or not re.search(r"\d\s*[+\-*/×x·^]\s*[\d(.]", text):
        return None
    expression = re.sub(r"[×x·]", "*", text).replace("^", "**")
    # '10,000 / 156': a number grouped in thousands is one operand, not a tuple
    expression = re.sub(r"(?<![\d.,])\d{1,3}(?:,\d{3})+(?![\d,])",
                        lambda m: m.group(0).replace(",", ""), expression)
    if "***" in expression or len(expression) > MAX_NUMBER_CHARS:
        return None
    try:
        value = _evaluate(ast.parse(expression, mode="eval"))
    except (SyntaxError, ValueError, TypeError, ZeroDivisionError, OverflowError,
            RecursionError, MemoryError):
        return None
    return value if math.isfinite(value) else None


_CALL = re.compile(r"^\s*(max|min|abs)\s*\(([^()]*)\)\s*$", re.IGNORECASE)
_CALLS = {"max": max, "min": min, "abs": lambda *v: abs(v[0]) if len(v) == 1 else None}


def call_value(text: str) -> float | None:
    """'max(0, −0.7)' is 0, 'min(1, 3)' 1, 'abs(-2)' 2: the working of a ReLU or a clip, a
    call of max, min or abs on plain numbers; None for anything else."""
    m = _CALL.match(text.replace("−", "-"))
    if m is None:
        return None
    args = [read_number(arg) for arg in m.group(2).split(",")]
    if not args or any(arg is None or arg.percent for arg in args):
        return None
    value = _CALLS[m.group(1).lower()](*(arg.value for arg in args))  # type: ignore[union-attr]
    return None if value is None else float(value)


def _bare(s: str) -> float | None:
    """One number without words around it (no percent, no units)."""
    s = s.strip()
    if not s:
        return None
    if _THOUSANDS.match(s):
        s = s.replace(",", "").replace(" ", "")  # '1,000' and '100 800' are one number
    elif _DECIMAL_COMMA.match(s):
        s = s.replace(",", ".")  # '0,99', '2,5': not three digits after it, so a decimal
    s = re.sub(r"^([-+])\s+", r"\1", s)
    s = re.sub(r"(?<=\d)\s*[eE]\s*([-+]?)\s*(?=\d)", r"e\1", s)
    if (value := _plain(s)) is not None:
        return value
    if m := _SUFFIX.match(s):
        return float(m.group(1)) * (1_000 if m.group(2).lower() == "k" else 1_000_000)
    if m := _SCI.match(s):
        return float(m.group(1)) * 10.0 ** int(m.group(2))
    if m := _POW.match(s):
        return 10.0 ** int(m.group(1))
    if (value := arithmetic(s)) is not None:
        return value
    return _words(s)


_REPEAT = {"double": 2, "triple": 3}


def digit_words(text: str) -> str | None:
    """Digits said one by one, as a peg's number is read aloud: 'zero zero' and 'double zero'
    are '00', 'oh one' is '01', 'nine nine' is '99'; None unless every word is a digit word
    (two at least, or 'double'/'triple' and one)."""
    words = re.sub(r"[-,;/]", " ", text.lower()).split()
    if not 1 < len(words) <= 12:
        return None
    digits, repeat = [], 1
    for word in words:
        if word in _REPEAT and repeat == 1:
            repeat = _REPEAT[word]
        elif word in _DIGIT_WORDS:
            digits.append(_DIGIT_WORDS[word] * repeat)
            repeat = 1
        else:
            return None
    return "".join(digits) if repeat == 1 else None


# 'three Q-values, one per action', '3, one for each action': the count, then a clause that
# shares it out (its 'one' is no second figure).
_DISTRIBUTIVE = re.compile(r"\s*[,;:(]?\s*\b(?:one|1)\s+(?:[a-z-]+\s+)?(?:per|for\s+each|"
                           r"for\s+every|each)\b[^,;()]*\)?\s*$", re.IGNORECASE)


def without_distributive(text: str) -> str:
    """`text` without a closing 'one per …' clause, when something is left before it."""
    stripped = _DISTRIBUTIVE.sub("", text)
    return stripped if stripped.strip() and stripped != text else text


def read_number(text: str) -> Number | None:
    """The number in what a learner typed, or None when it is not one number."""
    s = text.replace("−", "-").replace("_", "").replace("’", "'").strip()
    s = without_distributive(s)
    if not s or len(s) > MAX_NUMBER_CHARS:
        return None
    s = s.rstrip(".!").strip()
    for _ in range(3):
        stripped = _QUALIFIERS.sub("", s).strip()
        if stripped == s:
            break
        s = stripped
    percent = False
    if m := _PERCENT.search(s):
        s, percent = s[: m.start()].strip(), True
    # '65 episodes', '4 frames', '50,000 transitions', 'eighty-four pixels': drop trailing words
    for _ in range(4):
        if (value := _bare(s)) is not None:
            if not math.isfinite(value) or abs(value) > 1e30:
                return None
            return Number(value / 100 if percent else value, percent)
        m = _TRAILING_WORD.match(s)
        if m is None:
            return None
        s = m.group(1).strip()
        if not percent and (pm := _PERCENT.search(s)):
            s, percent = s[: pm.start()].strip(), True
    return None


# One number inside a short phrase: 'every 65 episodes', 'a batch of 32', 'env action 3',
# '3 (LEFT)'. Not when a negation or a second number is there ('not 32', '64 or 65').
_NUMBER_TOKEN = re.compile(r"(?<![\w.])[-+−]?\d[\d,]*(?:\.\d+)?(?:\s*%)?(?![\w.])")
_NEGATION = re.compile(r"\b(?:not|no|never|isn't|aren't|without|except|rather than|instead)\b",
                       re.IGNORECASE)


_IDENTIFIER = re.compile(r"\b[A-Za-z_]+\d+\w*")
_ORDINAL = re.compile(r"(?<=\d)(?:st|nd|rd|th)\b")  # '65th' is 65 in 'every 65th episode'
_REPEATS = re.compile(r"\b(?:\d+|one|two|three|four|five|six|seven|eight|nine|ten|twice|once)"
                      r"\s+times\b|\b(?:twice|once)\b", re.IGNORECASE)


def numbers_in(text: str) -> list[float] | None:
    """The numbers written as digits in a short phrase, in order ('7,056 bytes and 28,224
    bytes' → [7056, 28224]); None when the phrase negates or holds no number."""
    if len(text) > MAX_NUMBER_CHARS * 2 or _NEGATION.search(text):
        return None
    text = _ORDINAL.sub("", without_distributive(text))  # 'every 65th episode'
    text = _IDENTIFIER.sub(" ", text)  # 'as uint8', 'as float32': a name, not a figure
    if (fewer := _REPEATS.sub(" ", text)) != text and (
            _NUMBER_TOKEN.search(fewer) or re.search(r"\b(?:single|one)\b", fewer, re.I)):
        text = fewer  # 'a single frame, repeated four times': the figure is the one
    tokens = _NUMBER_TOKEN.findall(text)
    rest = _NUMBER_TOKEN.sub(" ", text)
    if not tokens and not re.search(r"\d", text):  # 'by one update', 'a single frame'
        all_words = re.findall(r"[a-z]+", text.lower())
        words = [(i, w) for i, w in enumerate(all_words)
                 if w in _UNITS or w in ("single", "none")]
        if len(words) != 1:
            return None
        i, word = words[0]
        sign = _SIGN_WORDS.get(all_words[i - 1], 1) if i else 1  # 'a reward of minus one'
        return [sign * float(_UNITS.get(word, 0 if word == "none" else 1))]
    if not tokens or re.search(r"\d", rest):
        return None
    values = []
    for token in tokens:
        number = read_number(token)
        if number is None:
            return None
        values.append(number.value)
    return values
