"""The three texts of an exercise, all made from the live source of the function it stands for.

- the reference: the real function, read with `inspect` from the running `dqn` package;
- the starting file: for a *build*, its signature and docstring, the card's formula and a
  `raise NotImplementedError`; for a *repair*, the real function with the exercise's one bug;
- the header both share: what to do, how to check, and the imports the real module uses.

Because every text is rebuilt from the code, an exercise cannot drift from it: when the code
changes so that a repair's `find` text is gone, `palace check` says so (`SourceDrift`).
"""

from __future__ import annotations

import ast
import builtins
import dis
import textwrap
import types

from palace.workshop.model import Exercise

# What the real modules import; the learner's function may use any of these names.
STANDARD_IMPORTS = (
    "from __future__ import annotations",
    "",
    "import math",
    "import random",
    "from typing import Any",
    "",
    "import numpy as np",
    "import torch",
    "from torch import Tensor, nn",
    "from torch.nn import functional",
)


class SourceDrift(ValueError):
    """The live source no longer fits the exercise (a repair's `find` text is gone or repeated)."""


def function_source(exercise: Exercise) -> str:
    """The real function's dedented source (imports the module: torch may load)."""
    from palace.live_code import live_source

    return live_source(exercise.function)


def _bound_names(lines: list[str] | tuple[str, ...]) -> set[str]:
    """The names a block of import lines binds."""
    names: set[str] = set()
    for node in ast.walk(ast.parse("\n".join(lines))):
        if isinstance(node, ast.Import | ast.ImportFrom):
            names |= {(alias.asname or alias.name).partition(".")[0] for alias in node.names}
    return names


def module_imports(exercise: Exercise) -> list[str]:
    """Import lines for the real module's globals the function uses that the standard imports
    and the exercise's own `imports` do not give (`build_learner`, `optim`, `weakref`…), so a
    file made from the live source runs when the code grows a new helper. Made from the project's
    code, never from exercise data."""
    from palace.workshop.families import real_function

    fn = real_function(exercise.function)
    code = getattr(fn, "__code__", None)
    if code is None:
        return []
    used: set[str] = set()
    stack = [code]
    while stack:  # the function and the lambdas, comprehensions and inner functions inside it
        current = stack.pop()
        used |= {ins.argval for ins in dis.get_instructions(current)
                 if ins.opname in ("LOAD_GLOBAL", "LOAD_NAME")}
        stack += [c for c in current.co_consts if isinstance(c, types.CodeType)]
    given = _bound_names(STANDARD_IMPORTS) | _bound_names(exercise.imports) | set(dir(builtins))
    module = fn.__module__
    lines = []
    for name in sorted(used - given):
        if name not in fn.__globals__:
            continue
        value = fn.__globals__[name]
        if isinstance(value, types.ModuleType):
            real = value.__name__
            lines.append(f"import {real}" if real == name else f"import {real} as {name}")
        else:
            lines.append(f"from {module} import {name}")
    return lines


def header(exercise: Exercise, what: str) -> str:
    lines = [
        f'"""Workshop {exercise.id} ({exercise.kind}): {exercise.title}',
        "",
        *textwrap.wrap(exercise.task, 92),
        "",
        f"Stands for {exercise.function} (card {exercise.card}).",
        f"Check it: palace workshop check {exercise.id}    hints: palace workshop hint {exercise.id}",
        f"{what}",
        '"""',
        "",
        *STANDARD_IMPORTS,
        *exercise.imports,
        *module_imports(exercise),
        "",
        "",
        "",
    ]
    return "\n".join(lines)


def reference_code(exercise: Exercise, source: str | None = None) -> str:
    """The solution file: the header and the real function, unchanged."""
    source = function_source(exercise) if source is None else source
    return header(exercise, "This is the project's own code: the solution.") + source


def _body_removed(source: str, formula: str, name: str) -> str:
    """Signature, docstring and the formula as comments; the body is the learner's to write."""
    tree = ast.parse(source)
    node = tree.body[0]
    if not isinstance(node, ast.FunctionDef):
        raise SourceDrift(f"{name}: the live source is not a function")
    lines = source.splitlines()
    first = node.body[0]
    has_doc = isinstance(first, ast.Expr) and isinstance(getattr(first, "value", None), ast.Constant) \
        and isinstance(first.value.value, str)
    keep_until = first.end_lineno if has_doc else node.body[0].lineno - 1
    kept = lines[:keep_until]
    indent = " " * (first.col_offset)
    body = [f"{indent}# {line}" if line else f"{indent}#" for line in formula.splitlines()]
    body.append(f'{indent}raise NotImplementedError("write the body of {name}")')
    return "\n".join(kept + body) + "\n"


def start_code(exercise: Exercise, source: str | None = None) -> str:
    """The file the learner starts from."""
    source = function_source(exercise) if source is None else source
    if exercise.kind == "build":
        formula = exercise.formula or ""
        return header(exercise, "Write the body; the check compares it with the real one.") + \
            _body_removed(source, formula, exercise.name)
    bug = exercise.bug
    assert bug is not None
    count = source.count(bug.find)
    if count != 1:
        raise SourceDrift(f"{exercise.function}: the bug's find text occurs {count} times in the "
                          "live source (expected once): the code changed, update the exercise")
    return header(exercise, "One realistic bug hides in this function: find it and repair it.") + \
        source.replace(bug.find, bug.replace)


def check_source(exercise: Exercise) -> list[str]:
    """Problems making the exercise's texts from the live code (empty when all is well)."""
    problems: list[str] = []
    try:
        source = function_source(exercise)
    except Exception as exc:  # PalaceError for a missing attribute, any import error
        return [f"function {exercise.function!r}: {str(exc).splitlines()[0]}"]
    try:
        node = ast.parse(source).body[0]
    except SyntaxError as exc:
        return [f"function {exercise.function!r}: its source does not parse ({exc.msg})"]
    if not isinstance(node, ast.FunctionDef) or node.name != exercise.name:
        problems.append(f"function {exercise.function!r} is not a plain function called {exercise.name!r}")
        return problems
    for what, make in (("reference", reference_code), ("starting file", start_code)):
        try:
            text = make(exercise, source)
        except SourceDrift as exc:
            problems.append(str(exc))
            continue
        try:
            compile(text, f"<{exercise.id} {what}>", "exec")
        except SyntaxError as exc:
            problems.append(f"the {what} does not compile (line {exc.lineno}: {exc.msg})")
    return problems
