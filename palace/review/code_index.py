"""An index into a sequence written another way in a cloze answer: the same element.

- `x[len(x) - k]` is `x[-k]` for a whole number k ≥ 1 (the k-th from the end, `len` counting
  the first axis the index runs along; `x.shape[0]` and `x.size(0)` are that length too);
  `x[len(x)]` (one past the end), `x[len(y) - 1]` (another sequence's length), `x.shape[1] - 1`
  and `x[len(x) - 1 - i]` stay themselves. A rewrite (code_rewrites.py).
- `x[int(n)]` is `x[n]` where the source holds an int in `n` (`int_names`): a parameter
  annotated `int`, a name it assigns only from `int(…)` or from a call of one of the package's
  functions annotated `-> int` (code_package.py), never reassigned otherwise. `int(n)` of an
  int is n; of anything else (a float, a one-element tensor indexing a tensor) it may not be,
  so a name the source does not show to be an int keeps its cast, and `x[int(n) + 1]` is
  another element.

The source is read as text (`ast`); nothing in it or in the answer is run.
"""

from __future__ import annotations

import ast
from functools import cache


def _is_call(node: ast.AST, name: str, args: int = 1) -> bool:
    return isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and \
        node.func.id == name and len(node.args) == args and not node.keywords and \
        not isinstance(node.args[0], ast.Starred)


def _length_of(node: ast.AST) -> ast.expr | None:
    """x for `len(x)`, `x.shape[0]` or `x.size(0)` (the length of x's first axis), else None."""
    if _is_call(node, "len"):
        return node.args[0]  # type: ignore[attr-defined]
    if isinstance(node, ast.Subscript) and isinstance(node.value, ast.Attribute) and \
            node.value.attr == "shape" and isinstance(node.slice, ast.Constant) and \
            node.slice.value == 0 and type(node.slice.value) is int:
        return node.value.value
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and \
            node.func.attr == "size" and len(node.args) == 1 and not node.keywords and \
            isinstance(node.args[0], ast.Constant) and type(node.args[0].value) is int and \
            node.args[0].value == 0:
        return node.func.value
    return None


def from_end(value: ast.expr, index: ast.expr) -> ast.expr | None:
    """`-k` for the index `len(value) - k` (or `value.shape[0] - k`, `value.size(0) - k`; k a
    whole number ≥ 1), else None."""
    if not (isinstance(index, ast.BinOp) and isinstance(index.op, ast.Sub) and
            isinstance(index.right, ast.Constant)):
        return None
    k, of = index.right.value, _length_of(index.left)
    if type(k) is not int or k < 1 or of is None or ast.dump(of) != ast.dump(value):
        return None
    return ast.UnaryOp(ast.USub(), ast.Constant(k))


@cache
def int_names(source: str, package: str = "") -> frozenset[str]:
    """The names the source's functions hold an int in (see the module's doc)."""
    from palace.review.code_package import package_int_functions

    int_calls = {"int", *(package_int_functions(package) if package else ())}
    try:
        tree = ast.parse(source)
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return frozenset()
    found: set[str] = set()
    for function in ast.walk(tree):
        if not isinstance(function, ast.FunctionDef | ast.AsyncFunctionDef):
            continue
        sure: dict[str, bool] = {}  # name -> every store of it is an int
        for arg in (*function.args.posonlyargs, *function.args.args, *function.args.kwonlyargs):
            sure[arg.arg] = isinstance(arg.annotation, ast.Name) and arg.annotation.id == "int"
        for node in ast.walk(function):
            if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
                sure.setdefault(node.id, True)
        for node in ast.walk(function):
            if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
                sure[node.id] = sure[node.id] and _assigned_an_int(function, node, int_calls)
        found |= {name for name, is_int in sure.items() if is_int}
    return frozenset(found)


def _assigned_an_int(function: ast.AST, target: ast.Name, int_calls: set[str]) -> bool:
    for node in ast.walk(function):
        if isinstance(node, ast.Assign) and node.targets == [target] and \
                isinstance(node.value, ast.Call) and isinstance(node.value.func, ast.Name):
            return node.value.func.id in int_calls
    return False  # a loop variable, a tuple unpacked, an augmented assignment: not known


def without_int_casts(typed: str, names: frozenset[str]) -> str | None:
    """The typed code with each `x[int(n)]` written `x[n]` for n in `names`; None when there
    is none (or it does not parse)."""
    if not names or "int" not in typed:
        return None
    try:
        tree = ast.parse(typed.strip().lstrip("."))
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return None
    changed = False
    for node in ast.walk(tree):
        if isinstance(node, ast.Subscript) and _is_call(node.slice, "int") and \
                isinstance(arg := node.slice.args[0], ast.Name) and arg.id in names:  # type: ignore[attr-defined]
            node.slice, changed = arg, True
    return ast.unparse(tree) if changed else None
