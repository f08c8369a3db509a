"""What the code around a cloze's blank says about the learner's line (code_match.py uses it).

A cloze hides a piece of the live source; the learner types it without seeing the imports or
the lines above it. Three things follow from that, and each is decided here, from the source
and the two pieces of code only (nothing typed is imported, evaluated or called):

- **a module prefix left out** is the same name: `cudnn.deterministic` for
  `torch.backends.cudnn.deterministic`, `ceil(log(x))` for `math.ceil(math.log(x))`, as after
  `from torch.backends import cudnn` or `from math import ceil, log`. Only where the other
  side spells the whole path and the part left out is a module of code_signatures.py's fixed
  table; `Linear` is still not `LazyLinear`, `cudnn.benchmark` not `cudnn.deterministic`,
  and a bare name assigned (`deterministic = True`) is a local variable, no module's flag;
- **a local alias** of the source is its value: after `pos = self.pos` (and nothing assigns
  either, or calls a method of `self`, before the blank) `self.pos + 1` is `pos + 1`;
- **another real name** is another idea, not a spelling slip: `nn.Linear(512)` names a real
  class that is not `nn.LazyLinear` (graded wrong, never close).

And one thing the surrounding code decides against the learner: an expression that is the
fragment on its own but reads differently in its place (`1.0 - done.float()` for
`(1.0 - done.float())` after `next_q *`) is asked again, to add its brackets
(`reads_differently`).
"""

from __future__ import annotations

import ast
import copy
import inspect
import re
from collections.abc import Iterable, Mapping
from functools import cache

from palace.review.code_signatures import _ROOTS, _identity, _resolve


def dotted(node: ast.AST) -> tuple[str, ...] | None:
    """('torch', 'nn', 'Linear') for torch.nn.Linear; None for what is not a dotted name."""
    parts: list[str] = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if isinstance(node, ast.Name):
        return (node.id, *reversed(parts))
    return None


def _build(path: tuple[str, ...], ctx: ast.expr_context) -> ast.expr:
    node: ast.expr = ast.Name(path[0], ast.Load())
    for part in path[1:]:
        node = ast.Attribute(node, part, ast.Load())
    node.ctx = ctx  # type: ignore[attr-defined]
    return node


def module_paths(tree: ast.AST) -> frozenset[tuple[str, ...]]:
    """Every dotted path of the tree rooted at one of the fixed modules (and its prefixes)."""
    found: set[tuple[str, ...]] = set()
    for node in ast.walk(tree):
        path = dotted(node) if isinstance(node, ast.Attribute | ast.Name) else None
        if path and path[0] in _ROOTS:
            found.update(path[:n] for n in range(2, len(path) + 1))
    return frozenset(found)


def _module_prefix(prefix: tuple[str, ...]) -> bool:
    return bool(prefix) and prefix[0] in _ROOTS and inspect.ismodule(_resolve(prefix))


class _Qualify(ast.NodeTransformer):
    """Each dotted path not rooted at a fixed module that the other side spells with a
    module in front (`cudnn.deterministic`, `ceil`) gets that module put back."""

    def __init__(self, paths: frozenset[tuple[str, ...]]) -> None:
        self.paths = paths

    def _full(self, path: tuple[str, ...]) -> tuple[str, ...] | None:
        if path[0] in _ROOTS:
            return None
        fits = {full for full in self.paths
                if len(full) > len(path) and full[-len(path):] == path and
                _module_prefix(full[:-len(path)])}
        return fits.pop() if len(fits) == 1 else None

    def visit_Attribute(self, node: ast.Attribute) -> ast.AST:
        path = dotted(node)
        if path is not None and (full := self._full(path)) is not None:
            return _build(full, node.ctx)
        return self.generic_visit(node)

    def visit_Name(self, node: ast.Name) -> ast.AST:
        # a bare name assigned is a local (`deterministic = True` sets no flag)
        if isinstance(node.ctx, ast.Load) and (full := self._full((node.id,))) is not None:
            return _build(full, node.ctx)
        return node


def qualify(tree: ast.Module, other: ast.Module) -> ast.Module:
    """`tree` with the module prefixes `other` spells and it leaves out put back (in place)."""
    paths = module_paths(other)
    return _Qualify(paths).visit(tree) if paths else tree


class _Alias(ast.NodeTransformer):
    def __init__(self, aliases: Mapping[str, ast.expr]) -> None:
        self.aliases = aliases
        self.depth = 0

    def _read(self, key: str, node: ast.AST) -> ast.AST:
        if self.depth > 4:  # an alias of an alias, and no further
            return node
        self.depth += 1
        try:
            return self.visit(copy.deepcopy(self.aliases[key]))
        finally:
            self.depth -= 1

    def visit_Name(self, node: ast.Name) -> ast.AST:
        if isinstance(node.ctx, ast.Load) and node.id in self.aliases:
            return self._read(node.id, node)
        return node

    def visit_Attribute(self, node: ast.Attribute) -> ast.AST:
        path = dotted(node)
        if isinstance(node.ctx, ast.Load) and path is not None and len(path) > 1 and \
                (key := ".".join(path)) in self.aliases:
            return self._read(key, node)
        return self.generic_visit(node)


def unalias(tree: ast.Module, aliases: Iterable[tuple[str, str]]) -> ast.Module:
    """`tree` with each local alias read (`pos` is `self.pos`, `self.relu1` is F.relu), in
    place."""
    parsed = {}
    for name, value in aliases:
        try:
            parsed[name] = ast.parse(value, mode="eval").body
        except SyntaxError:
            continue
    return _Alias(parsed).visit(tree) if parsed else tree


def _squeeze(text: str) -> str:
    return " ".join(text.split())


def _stores(statement: ast.stmt) -> set[tuple[str, ...]]:
    """The names and dotted paths a statement assigns (or may change by a method call)."""
    out: set[tuple[str, ...]] = set()
    for node in ast.walk(statement):
        if isinstance(node, ast.Name | ast.Attribute) and isinstance(node.ctx, ast.Store | ast.Del):
            if (path := dotted(node)) is not None:
                out.add(path)
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
            if (path := dotted(node.func.value)) is not None:
                out.add(path[:1])  # self.reset() may change any self.x
    return out


def _rebound(class_source: str) -> frozenset[str] | None:
    """The attributes of `self` that a method other than `__init__` assigns (a call of a
    method may change those); None when the class is not known (any may change)."""
    try:
        tree = ast.parse(class_source) if class_source else None
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        tree = None
    if tree is None:
        return None
    found = set()
    for function in ast.walk(tree):
        if isinstance(function, ast.FunctionDef | ast.AsyncFunctionDef) and \
                function.name != "__init__":
            for node in ast.walk(function):
                if isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store | ast.Del) \
                        and isinstance(node.value, ast.Name) and node.value.id == "self":
                    found.add(node.attr)
    return frozenset(found)


def _kept(path: tuple[str, ...], stores: set[tuple[str, ...]], rebound: frozenset[str] | None,
          called: set[str]) -> bool:
    """Whether a statement leaves `path` bound to the same object: nothing assigns it or its
    root, and no method called on its root may reassign it (a call on a local name never
    rebinds that name)."""
    if path in stores or path[:1] in stores:
        return False
    if len(path) > 1 and path[0] in called:
        return rebound is not None and len(path) == 2 and path[0] == "self" and \
            path[1] not in rebound
    return True


@cache
def source_aliases(source: str, fragment: str,
                   class_source: str = "") -> tuple[tuple[str, str], ...]:
    """`(name, path)` for each `name = path` (a name or dotted path, no call) among the
    statements before the blank's, in straight-line code of the same block, that nothing
    between reassigns or changes: the two are one value at the blank. `self.x = name` reads
    the other way (`self.x` is `name` after it). A method called on `self` between may change
    an attribute of it, unless `class_source` shows that only `__init__` assigns that one."""
    try:
        tree = ast.parse(source)
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return ()
    rebound = _rebound(class_source)
    squeeze = _squeeze(fragment)
    for block in ast.walk(tree):
        body = getattr(block, "body", None)
        if not isinstance(body, list):
            continue
        for index, statement in enumerate(body):
            segment = _squeeze(ast.get_source_segment(source, statement) or "")
            if squeeze not in segment or isinstance(statement, ast.FunctionDef | ast.ClassDef |
                                                    ast.If | ast.For | ast.While | ast.With |
                                                    ast.Try):
                continue
            aliases: dict[tuple[str, ...], tuple[str, ...]] = {}
            for before in body[:index]:
                stores = {path for path in _stores(before)
                          if len(path) > 1 or _assigns_name(before, path[0])}
                called = {path[0] for path in _stores(before) - stores}
                aliases = {key: path for key, path in aliases.items()
                           if _kept(key, stores, rebound, called) and
                           _kept(path, stores, rebound, called)}
                if isinstance(before, ast.Assign) and len(before.targets) == 1 and \
                        (key := dotted(before.targets[0])) is not None and \
                        (path := dotted(before.value)) is not None and \
                        len(key) + len(path) > 2 and (len(key) == 1 or len(path) == 1):
                    aliases[key] = path
            return tuple((".".join(key), ".".join(path)) for key, path in aliases.items())
    return ()


def _assigns_name(statement: ast.stmt, name: str) -> bool:
    return any(isinstance(node, ast.Name) and node.id == name and
               isinstance(node.ctx, ast.Store | ast.Del) for node in ast.walk(statement))


@cache
def self_attributes(source: str) -> tuple[tuple[str, str], ...]:
    """`(name, 'self.name')` for each attribute of `self` the source reads whose name is no
    bare name of the source (no local, parameter, import or global): a learner who types
    `optimizer.step()` for `self.optimizer.step()` left out `self.`, nothing else."""
    try:
        tree = ast.parse(source)
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return ()
    bare: set[str] = set()
    attributes: dict[str, None] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Name):
            bare.add(node.id)
        elif isinstance(node, ast.arg):
            bare.add(node.arg)
        elif isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            bare.add(node.name)
        elif isinstance(node, ast.alias):
            bare.add((node.asname or node.name).split(".")[0])
        elif isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and \
                node.value.id == "self":
            attributes[node.attr] = None
    return tuple((name, f"self.{name}") for name in attributes
                 if name not in bare and name not in _ROOTS)


@cache
def module_functions(class_source: str) -> tuple[tuple[str, str], ...]:
    """`('self.relu1', 'torch.nn.functional.relu')` for each `self.relu1 = nn.ReLU()` of the
    class's source (an activation module built with no arguments but `inplace`): calling it
    is calling that function (code_rewrites.activation). The cloze reads that function, typed,
    as the one module of it that its fragment calls (kinds/cloze.py)."""
    from palace.review.code_rewrites import activation

    try:
        tree = ast.parse(class_source)
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return ()
    found = []
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Assign) and len(node.targets) == 1 and
                isinstance(node.value, ast.Call) and not node.value.args and
                all(k.arg == "inplace" for k in node.value.keywords)):
            continue
        target, path = dotted(node.targets[0]), dotted(node.value.func)
        if target is None or len(target) != 2 or target[0] != "self" or path is None:
            continue
        cls = _resolve(path) if path[0] in _ROOTS else None
        name = path[-1].lower()
        if isinstance(cls, type) and cls is _resolve(("nn", path[-1])) and activation(name):
            found.append((".".join(target), f"torch.nn.functional.{name}"))
    return tuple(found)


def real_names(tree: ast.AST) -> frozenset[tuple]:
    """The identities of the fixed modules' objects a tree names (`nn.Linear`)."""
    found = set()
    for node in ast.walk(tree):
        path = dotted(node) if isinstance(node, ast.Attribute | ast.Name) else None
        if path and path[0] in _ROOTS and len(path) > 1:
            ident = _identity(_resolve(path))
            if ident is not None:
                found.add(ident)
    return frozenset(found)


def reads_differently(source: str, fragment: str, typed: str) -> bool:
    """Whether the fragment is one whole expression of the source but `typed`, put in its
    place, is not (an operator around the blank binds part of it: the brackets are missing)."""
    if not source or fragment not in source or typed.strip() == fragment.strip():
        return False
    typed = typed.strip()
    try:
        ast.parse(typed, mode="eval")  # a statement typed for an expression is compared as
    except (SyntaxError, ValueError, RecursionError, MemoryError):  # code, not read in place
        return False
    before, after = _expressions(source), _expressions(source.replace(fragment, typed, 1))
    if before is None or after is None:
        return False

    def whole(expressions: frozenset[str], code: str) -> bool:
        want = _squeeze(re.sub(r"^\((.*)\)$", r"\1", _squeeze(code)))
        return want in expressions or _squeeze(code) in expressions

    return whole(before, fragment) and not whole(after, typed)


@cache
def _expressions(text: str) -> frozenset[str] | None:
    """The text of every expression of the code, whitespace squeezed; None if it does not
    parse. (ast.get_source_segment splits the whole text again for each node: the line
    offsets are found once here instead.)"""
    try:
        tree = ast.parse(text)
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return None
    lines = text.splitlines(keepends=True)
    starts = [0]
    for line in lines:
        starts.append(starts[-1] + len(line))
    encoded = [line.encode() for line in lines]

    def offset(line: int, column: int) -> int:  # ast columns count UTF-8 bytes
        return starts[line - 1] + len(encoded[line - 1][:column].decode(errors="replace"))

    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.expr) and getattr(node, "end_lineno", None) is not None:
            found.add(_squeeze(text[offset(node.lineno, node.col_offset):
                                    offset(node.end_lineno, node.end_col_offset)]))
    return frozenset(found)
