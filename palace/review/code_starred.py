"""`f(*batch)` written out: `f(batch[0], batch[1], batch[2])`.

The two calls are the same exactly when `batch` has as many items as the call passes. The code
does not say how long `batch` is, but the function it is passed to does: where every function
of that name in the fragment's own package takes the same fixed number of positional
parameters (no defaults, no `*args`), a working `f(*batch)` passes that many, so the call
written out with `batch[0]` … `batch[n - 1]`, in order, is the same call. Another count, an
index out of order or another name stays different. The package is read as source text
(`ast`), nothing in it is run, and nothing the learner typed is imported or called.
"""

from __future__ import annotations

import ast
import importlib.util
from functools import cache
from pathlib import Path


@cache
def package_arities(package: str) -> tuple[tuple[str, int], ...]:
    """(function name, positional parameter count) for each function or method name of the
    package's modules whose every definition takes the same fixed count (`self` and `cls`
    not counted)."""
    try:
        spec = importlib.util.find_spec(package)
    except (ImportError, ValueError):
        return ()
    if spec is None or not spec.submodule_search_locations:
        return ()
    counts: dict[str, set[int | None]] = {}
    for folder in spec.submodule_search_locations:
        for path in sorted(Path(folder).rglob("*.py")):
            try:
                tree = ast.parse(path.read_text(encoding="utf-8"))
            except (OSError, SyntaxError, ValueError, UnicodeDecodeError):
                continue
            for node in ast.walk(tree):
                if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                    counts.setdefault(node.name, set()).add(_fixed_count(node.args))
    return tuple(sorted((name, next(iter(found))) for name, found in counts.items()
                        if len(found) == 1 and None not in found))


def _fixed_count(args: ast.arguments) -> int | None:
    if args.vararg or args.defaults or args.kwonlyargs:
        return None
    names = [a.arg for a in (*args.posonlyargs, *args.args)]
    return len(names) - (1 if names[:1] in (["self"], ["cls"]) else 0)


def _called(func: ast.expr) -> str | None:
    if isinstance(func, ast.Attribute):
        return func.attr
    return func.id if isinstance(func, ast.Name) else None


def _tail_spread(call: ast.Call, k: int, n: int) -> str | None:
    """The name `x` when the call's arguments after the first k are exactly x[0] … x[n - 1]."""
    tail = call.args[k:]
    if call.keywords or len(tail) != n or n <= 0:
        return None
    names = set()
    for index, arg in enumerate(tail):
        if not (isinstance(arg, ast.Subscript) and isinstance(arg.value, ast.Name) and
                isinstance(arg.slice, ast.Constant) and type(arg.slice.value) is int and
                arg.slice.value == index):
            return None
        names.add(arg.value.id)
    return names.pop() if len(names) == 1 else None


def _needed(call: ast.Call, known: dict[str, int]) -> int | None:
    """How many items the call's last argument `*x` must spread: the called function's count
    less the arguments before it, or, for a call that hands a function and its arguments on
    (`executor.submit(f, *x)`), that function's count less the arguments between."""
    k = len(call.args) - 1
    if (name := _called(call.func)) in known:
        return known[name] - k
    if k >= 1 and (first := _called(call.args[0])) in known:
        return known[first] - (k - 1)
    return None


def starred_back(typed: str, fragment: str, arities: tuple[tuple[str, int], ...]) -> str | None:
    """The typed code with `g(…, x[0], …, x[n - 1])` put back as `g(…, *x)`, where the
    fragment calls `g(…, *x)` with as many arguments before it and n is fixed by the
    package's functions (`_needed`); None when there is nothing to put back (or either side
    does not parse)."""
    known = dict(arities)
    try:
        typed_tree, fragment_tree = ast.parse(typed), ast.parse(fragment)
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return None
    wanted = {}  # (called name, arguments before the *x) -> (x, n)
    for node in ast.walk(fragment_tree):
        if isinstance(node, ast.Call) and node.args and not node.keywords and \
                isinstance(node.args[-1], ast.Starred) and \
                isinstance(node.args[-1].value, ast.Name) and \
                not any(isinstance(a, ast.Starred) for a in node.args[:-1]) and \
                (n := _needed(node, known)) is not None:
            wanted[(_called(node.func), len(node.args) - 1)] = (node.args[-1].value.id, n)
    changed = False
    for node in ast.walk(typed_tree):
        if not isinstance(node, ast.Call):
            continue
        for (name, k), (x, n) in wanted.items():
            if _called(node.func) == name and len(node.args) == k + n and \
                    _tail_spread(node, k, n) == x:
                node.args = [*node.args[:k], ast.Starred(ast.Name(x, ast.Load()), ast.Load())]
                changed = True
                break
    return ast.unparse(typed_tree) if changed else None
