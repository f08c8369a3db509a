"""What the fragment's own package says about a cloze answer: `f(*batch)` written out as
`f(batch[0], batch[1], batch[2])`, a NamedTuple's field by its place.

The two calls are the same exactly when `batch` has as many items as the call passes. The code
does not say how long `batch` is, but the function it is passed to does: where every function
of that name in the fragment's own package takes the same fixed number of positional
parameters (no defaults, no `*args`), a working `f(*batch)` passes that many, so the call
written out with `batch[0]` … `batch[n - 1]`, in order, is the same call. Another count, an
index out of order or another name stays different. The package is read as source text
(`ast`), nothing in it is run, and nothing the learner typed is imported or called.

The same package source says where a NamedTuple's fields are: in `def store(self, experience:
Experience)`, with `class Experience(NamedTuple)` of the package listing state, action,
reward, …, `experience[2]` is `experience.reward` (`field_aliases`; `experience[3]` is
another field).
"""

from __future__ import annotations

import ast
import importlib.util
from functools import cache
from pathlib import Path


@cache  # both tables below are read from the same parse (read only: nobody edits the trees)
def _package_trees(package: str) -> tuple[ast.Module, ...]:
    try:
        spec = importlib.util.find_spec(package)
    except (ImportError, ValueError):
        return ()
    if spec is None or not spec.submodule_search_locations:
        return ()
    trees = []
    for folder in spec.submodule_search_locations:
        for path in sorted(Path(folder).rglob("*.py")):
            try:
                trees.append(ast.parse(path.read_text(encoding="utf-8")))
            except (OSError, SyntaxError, ValueError, UnicodeDecodeError):
                continue
    return tuple(trees)


@cache
def package_namedtuples(package: str) -> tuple[tuple[str, tuple[str, ...]], ...]:
    """(class name, its fields in order) for each `class X(NamedTuple)` of the package whose
    name is defined once."""
    found: dict[str, list[tuple[str, ...]]] = {}
    for tree in _package_trees(package):
        for node in ast.walk(tree):
            if isinstance(node, ast.ClassDef) and any(
                    (isinstance(b, ast.Name) and b.id == "NamedTuple") or
                    (isinstance(b, ast.Attribute) and b.attr == "NamedTuple") for b in node.bases):
                fields = tuple(item.target.id for item in node.body
                               if isinstance(item, ast.AnnAssign) and
                               isinstance(item.target, ast.Name))
                found.setdefault(node.name, []).append(fields)
    return tuple((name, kinds[0]) for name, kinds in sorted(found.items()) if len(kinds) == 1)


@cache
def field_aliases(source: str, package: str) -> tuple[tuple[str, str], ...]:
    """('experience.reward', 'experience[2]') for each field of each parameter of the source's
    functions annotated with one of the package's NamedTuples (and not reassigned in it)."""
    tuples = dict(package_namedtuples(package)) if package else {}
    try:
        tree = ast.parse(source) if tuples else None
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return ()
    out: list[tuple[str, str]] = []
    for function in ast.walk(tree) if tree is not None else ():
        if not isinstance(function, ast.FunctionDef | ast.AsyncFunctionDef):
            continue
        stored = {n.id for n in ast.walk(function) if isinstance(n, ast.Name) and
                  isinstance(n.ctx, ast.Store)}
        for arg in (*function.args.posonlyargs, *function.args.args, *function.args.kwonlyargs):
            note = arg.annotation
            name = note.id if isinstance(note, ast.Name) else note.value if isinstance(
                note, ast.Constant) and isinstance(note.value, str) else None
            if name in tuples and arg.arg not in stored:
                out.extend((f"{arg.arg}.{field}", f"{arg.arg}[{k}]")
                           for k, field in enumerate(tuples[name]))
    return tuple(out)


@cache
def package_arities(package: str) -> tuple[tuple[str, int], ...]:
    """(function name, positional parameter count) for each function or method name of the
    package's modules whose every definition takes the same fixed count (`self` and `cls`
    not counted)."""
    counts: dict[str, set[int | None]] = {}
    for tree in _package_trees(package):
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


@cache
def package_int_functions(package: str) -> frozenset[str]:
    """The names of the package's functions whose every definition is annotated `-> int`
    (`_as_int`): what a call of one of them returns is an int."""
    returns: dict[str, set[bool]] = {}
    for tree in _package_trees(package):
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                returns.setdefault(node.name, set()).add(
                    isinstance(node.returns, ast.Name) and node.returns.id == "int")
    return frozenset(name for name, found in returns.items() if found == {True})
