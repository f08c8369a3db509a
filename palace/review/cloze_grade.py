"""Grading a cloze: the hidden fragment compared as code (code_match.py), else as text."""

from __future__ import annotations

import ast
import re
from collections.abc import Sequence
from functools import cache

from palace.review.answers import char_diff, clean, spelling_slip
from palace.review.code_match import canonical, same_code
from palace.review.verdicts import TRAP_NOTE, Grade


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


@cache
def code_around(source: str, fragment: str) -> tuple[str, ...]:
    """The pieces of `source` that hold the whole fragment and more, on one line: a learner
    who types the code around the blank too ('int(action_space.sample())', the whole
    'return …' line) gave the fragment, in its place. Each is an expression or a simple
    statement of the source's own tree, so only the real surrounding code counts."""
    try:
        tree = ast.parse(source)
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return ()
    squeeze = " ".join(fragment.split())
    found: list[str] = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.expr | ast.Return | ast.Assign | ast.AugAssign |
                          ast.AnnAssign | ast.Expr):
            continue
        segment = ast.get_source_segment(source, node) or ""
        if "\n" in segment or len(segment) > 200:
            continue
        compact = " ".join(segment.split())
        if compact != squeeze and re.search(rf"(?<!\w){re.escape(squeeze)}(?!\w)", compact):
            found.append(segment)  # whole tokens: 'max(dim=1)' is not inside 'argmax(dim=1)'
    return tuple(dict.fromkeys(found))


def grade_cloze(fragment: str, given: str, *, traps: Sequence[str] = (),
                accept: Sequence[str] = (), around: Sequence[str] = ()) -> Grade:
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
    if canonical(text) is not None and any(same_code(text, piece) for piece in around):
        return Grade("right", fragment, "the blank, with the code around it", 1.0)
    if any(same(trap) for trap in traps):
        return Grade("wrong", fragment, TRAP_NOTE)
    if typed.casefold() == expected.casefold():
        return Grade("close", fragment, "check the case", 0.5, char_diff(typed, expected))
    if spelling_slip(typed, expected):
        return Grade("close", fragment, "a spelling slip", 0.5, char_diff(typed, expected))
    return Grade("wrong", fragment)
