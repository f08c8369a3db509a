"""Grading a cloze: the hidden fragment compared as code (code_match.py), else as text."""

from __future__ import annotations

import ast
import io
import re
import tokenize
from collections.abc import Sequence
from functools import cache

from palace.review.answers import LONG_WORD, char_diff, clean, spelling_slip
from palace.review.code_context import reads_differently, real_names
from palace.review.code_index import without_int_casts
from palace.review.code_match import canonical, canonical_pair, same_code
from palace.review.code_package import starred_back
from palace.review.code_rewrites import rewrite
from palace.review.verdicts import TRAP_NOTE, AskAgain, Grade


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


def _field_name(fragment: str) -> str | None:
    """The name of a class-body field the fragment declares (`done: bool`), else None."""
    try:
        body = ast.parse(fragment.strip()).body
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return None
    if len(body) == 1 and isinstance(body[0], ast.AnnAssign) and body[0].value is None and \
            isinstance(body[0].target, ast.Name):
        return body[0].target.id
    return None


def _another_real_name(text: str, fragment: str) -> bool:
    """The typed code names a real object of torch, numpy or math that the fragment does not
    (`nn.Linear` for `nn.LazyLinear`), and lacks one the fragment names: another idea."""
    try:
        typed, expected = ast.parse(text.strip().lstrip(".")), ast.parse(fragment.strip().lstrip("."))
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return False
    mine, theirs = real_names(typed), real_names(expected)
    return bool(mine - theirs) and bool(theirs - mine)


def _keyword_said_by_value(text: str, fragment: str) -> str | None:
    """The keyword of a fragment that is one keyword argument (`replace=False`), when the
    answer is its value alone (`False`): right in meaning, not as the code reads; else None."""
    try:
        call = ast.parse(f"f({fragment.strip()})", mode="eval").body
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return None
    if not isinstance(call, ast.Call) or call.args or len(call.keywords) != 1 or \
            call.keywords[0].arg is None:
        return None
    value = ast.get_source_segment(f"f({fragment.strip()})", call.keywords[0].value) or ""
    return call.keywords[0].arg if value and same_code(text, value) else None


@cache
def _name_values(source: str) -> dict[str, object]:
    """The numbers the source itself gives its names: a parameter's default
    (`input_size: int = 4`) or a plain `NAME = 4`."""
    try:
        tree = ast.parse(source)
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return {}
    values: dict[str, object] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.arguments):
            positional = [*node.posonlyargs, *node.args]
            pairs = [*zip(positional[len(positional) - len(node.defaults):], node.defaults,
                          strict=True), *zip(node.kwonlyargs, node.kw_defaults, strict=True)]
            for arg, default in pairs:
                if isinstance(default, ast.Constant):
                    values[arg.arg] = default.value
        elif isinstance(node, ast.Assign) and len(node.targets) == 1 and \
                isinstance(node.targets[0], ast.Name) and isinstance(node.value, ast.Constant):
            values[node.targets[0].id] = node.value.value
    return {name: value for name, value in values.items()
            if type(value) in (int, float)}


def _number_for_a_name(text: str, expected: str, rank: int | None,
                       aliases: Sequence[tuple[str, str]], source: str) -> bool:
    """The answer is the expected code with a number where the code has a name, the number
    the source gives that name (`nn.Conv2d(4, 32, …)` for `nn.Conv2d(input_size, 32, …)`
    after `input_size: int = 4`): its value, but the code reads the name; everything else
    the same. Another number (`> 0` for `> self.delta`) is another idea: not asked."""
    pair = canonical_pair(text, expected, rank=rank, aliases=aliases)
    values = _name_values(source)
    if pair is None or not values:
        return False
    found = [False]

    def match(given: object, wanted: object) -> bool:
        if given == wanted:
            return True
        if isinstance(given, tuple) and given[:1] == ("num",) and isinstance(wanted, tuple) \
                and wanted[:1] == ("name",) and wanted[1] in values and \
                values[wanted[1]] == given[1]:
            found[0] = True
            return True
        return isinstance(given, tuple) and isinstance(wanted, tuple) and \
            len(given) == len(wanted) and all(map(match, given, wanted))

    return match(*pair) and found[0]


def _case_slip(text: str, right: Sequence[str]) -> str | None:
    """The right code the answer spells with another case in one long name of a library's
    (`optim.RMSProp` for `optim.RMSprop`): the same name to a reader, when the typed
    spelling names nothing real itself; else None. A short name or one that is another
    real object (`torch.Tensor` for `torch.tensor`) stays as it is."""
    typed = _code(text)
    for other in right:
        code = _code(other)
        if typed == code or typed.casefold() != code.casefold():
            continue
        typed_words, code_words = re.findall(r"\w+", typed), re.findall(r"\w+", code)
        differ = [(t, c) for t, c in zip(typed_words, code_words, strict=False) if t != c]
        if len(typed_words) != len(code_words) or len(differ) != 1 or \
                len(differ[0][1]) < LONG_WORD:
            continue
        try:
            named = real_names(rewrite(ast.parse(code.lstrip("."))))
            if real_names(rewrite(ast.parse(typed.lstrip(".")))) < named:
                return other  # the typed spelling names less: nothing real of its own
        except (SyntaxError, ValueError, RecursionError, MemoryError):
            continue
    return None


def _without_comments(text: str) -> str:
    """The code with its `# comments` taken out (the text as it is where it is no Python)."""
    if "#" not in text:
        return text
    try:
        tokens = list(tokenize.generate_tokens(io.StringIO(text).readline))
    except (tokenize.TokenError, SyntaxError, ValueError):
        return text
    lines = text.splitlines(keepends=True)
    for token in reversed(tokens):  # from the end, so the earlier columns stay right
        if token.type == tokenize.COMMENT:
            row, column = token.start
            lines[row - 1] = lines[row - 1][:column].rstrip() + (
                "\n" if lines[row - 1].endswith("\n") else "")
    return "".join(lines).strip()


def grade_cloze(fragment: str, given: str, *, traps: Sequence[str] = (),
                accept: Sequence[str] = (), around: Sequence[str] = (),
                aliases: Sequence[tuple[str, str]] = (), rank: int | None = None,
                source: str = "", arities: tuple[tuple[str, int], ...] = (),
                ints: frozenset[str] = frozenset()) -> Grade:
    """The hidden fragment of the live source (or one of the prompt's `accept` writings),
    compared as code where both parse (palace/review/code_match.py: keyword or positional
    arguments, commuted operands, torch.float for torch.float32, a module prefix left out,
    the source's local aliases, a negative dim of a prompt's `rank`, and the like are the
    same code), else as text; whitespace and quote style never count, case does (a near miss
    in case or spelling is close, a different symbol, number or real name wrong). A class
    field (`done: bool`) is named by its name alone; its type, if typed, must be right.

    Raises AskAgain when the answer is the fragment on its own but reads differently in its
    place (`1.0 - done.float()` after `next_q *`): the brackets are asked for. `arities`:
    the package's functions by their fixed positional parameter count (code_package.py);
    `ints`: the names the source holds an int in (`x[int(n)]` is `x[n]`, code_index.py)."""
    text = _without_comments(clean(given))  # a comment is never part of the code's meaning
    if canonical(text) is None and (m := _PROSE_BEFORE_CODE.match(text)):
        text = text[m.end():]  # 'with replace=False': the code, said in a sentence
    if arities and (back := starred_back(text, fragment, arities)) is not None:
        text = back  # f(batch[0], batch[1], batch[2]) for f(*batch), f taking three
    if (plain := without_int_casts(text, ints)) is not None:
        text = plain  # MODEL_ACTIONS[int(index)] where index is an int
    typed = _code(text)
    expected = _code(fragment)
    if not typed:
        return Grade("wrong", fragment, "no answer")

    def same(other: str) -> bool:
        return typed == _code(other) or bool(same_code(text, other, rank=rank, aliases=aliases))

    if same(fragment) or any(same(other) for other in accept):
        if reads_differently(source, fragment, text):
            raise AskAgain("right on its own, but in the line it reads differently: type it "
                           "as it stands there (with its brackets)")
        return Grade("right", fragment, credit=1.0)
    if canonical(text) is not None and any(same_code(text, piece, rank=rank, aliases=aliases)
                                           for piece in around):
        return Grade("right", fragment, "the blank, with the code around it", 1.0)
    if any(same(trap) for trap in traps):
        return Grade("wrong", fragment, TRAP_NOTE)
    if (field := _field_name(fragment)) is not None and typed == field:
        return Grade("right", fragment, "the field, by its name", 1.0)
    if (name := _keyword_said_by_value(text, fragment)) is not None:
        raise AskAgain(f"the value is right: type the whole argument, {name}=…")
    if any(_number_for_a_name(text, other, rank, aliases, source) for other in (fragment, *accept)):
        raise AskAgain("the code names that number: type the name it uses there")
    if (spelled := _case_slip(text, (fragment, *accept))) is not None:
        return Grade("right", fragment, f"spelled {spelled}", 1.0, char_diff(typed, _code(spelled)))
    if _another_real_name(text, fragment):
        return Grade("wrong", fragment, "that names another real function or class")
    if typed.casefold() == expected.casefold():
        return Grade("close", fragment, "check the case", 0.5, char_diff(typed, expected))
    if spelling_slip(typed, expected):
        return Grade("close", fragment, "a spelling slip", 0.5, char_diff(typed, expected))
    return Grade("wrong", fragment)
