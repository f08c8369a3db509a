"""Spellings of the same torch code, rewritten to one form before a cloze is compared.

code_match.py compares canonical `ast` trees; this pass runs first and turns each spelling
below into the one the other side may use. Each rewrite keeps the value the code computes, and
each has a trap beside it that stays different (tests/answer_corpus/forms.toml):

- `range(0, n)` is `range(n)` (`range(1, n)` stays itself);
- `x.to(torch.float32)`, `x.to(dtype=torch.float)`, `x.type(torch.float32)` are `x.float()`
  (another dtype stays itself);
- `x.max(d).values`, `x.max(dim=d)[0]`, `x.amax(d)` are `x.amax(dim=d)` (and min/amin), and so
  are `torch.max(x, d).values` and `torch.max(x, dim=d)[0]`; a different dim, `argmax`,
  `.indices` or `[1]` stay themselves;
- `(~x).float()` is `1 - x.float()`: in this project's clozes `~` only ever negates a bool
  mask (`done`), where the two are the same numbers; `x.float()` without the `1 -` stays wrong;
  `torch.logical_not(x)` and `x.logical_not()` are `~x` (the same on a bool tensor);
- `p.requires_grad = v` is `p.requires_grad_(v)`;
- `x * (1.0 / c)` and `(1 / c) * x` are `x / c` for a number c (`x * (2 / c)` stays itself);
- trailing full slices are left out (`x[-1, :, :]` and `x[-1, ...]` are `x[-1]`; `x[-1, 0]`
  and `x[:, -1]` stay themselves), and an index of full slices and one `None` is
  `unsqueeze` at that place (`x[:, None]` is `x.unsqueeze(1)`, `x[None, :]` `x.unsqueeze(0)`);
- a tuple built by `+` is the tuple with a starred part: `(n,) + shape` is `(n, *shape)`,
  `shape + (n,)` is `(*shape, n)` (so the two orders stay different);
- `float(x)` as an operand of a comparison is `x` (a number compares the same as a float;
  `int(x)` truncates, so it stays itself);
- an activation said three ways is one: `torch.relu(x)`, `F.relu(x)` and `nn.ReLU()(x)` are
  `torch.nn.functional.relu(x)`, for each function of torch.nn.functional that takes its input
  and at most `inplace` (relu, sigmoid, tanh, selu, …; not elu with its alpha, not softmax
  with its dim);
- `x[len(x) - k]` is `x[-k]` (code_index.py: `x[len(x)]`, another sequence's len stay);
- `x.__getitem__(i)` is `x[i]`, `getattr(x, 'a')` is `x.a` and the statement
  `setattr(x, 'a', v)` is `x.a = v` (a string that is no identifier, a third argument of
  getattr, or another attribute stays different);
- a bare class name of torch.nn or torch.optim (`LazyLinear`, `RMSprop`) is `nn.LazyLinear`,
  `optim.RMSprop`, as after `from torch.nn import LazyLinear`.

Decided and left different: `nn.LazyLinear(512)` is not `nn.Linear(3136, 512)`. They end as
the same layer after the first forward pass, but before it the lazy one has no weights (a
state_dict cannot load into it, the optimizer cannot be built on it): a different module.
`f(*batch)` is `f(batch[0], batch[1], batch[2])` only where the package's `f` takes three
(code_package.py, with the source's context); this pass alone does not know how long batch is.
`x.div_(y)` is not `x / y` nor `x.div(y)`: on a fresh tensor they give the same numbers, but
a prompt may ask for the in-place call itself (plumb-line.underscore-tail.cloze-div); where
`/` is as good, the prompt says so in its `accept`.

Nothing here imports or runs what the learner typed: names are looked up only through
code_signatures.py's fixed table.
"""

from __future__ import annotations

import ast
import copy
import inspect
from functools import cache

from palace.review.code_index import from_end
from palace.review.code_signatures import _identity, _resolve

_FLOAT32 = ("dtype", "torch.float32")


def _dtype(node: ast.AST) -> tuple | None:
    path = []
    while isinstance(node, ast.Attribute):
        path.append(node.attr)
        node = node.value
    if not isinstance(node, ast.Name):
        return None
    return _identity(_resolve((node.id, *reversed(path))))


def _number(node: ast.AST) -> float | None:
    """The value of a literal int or float (not a bool), else None."""
    if isinstance(node, ast.Constant) and type(node.value) in (int, float):
        return float(node.value)
    return None


def _method(node: ast.AST, *names: str) -> bool:
    return isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and \
        node.func.attr in names


def _call(receiver: ast.expr, name: str, args: list, keywords: list | None = None) -> ast.Call:
    return ast.Call(ast.Attribute(receiver, name, ast.Load()), args, keywords or [])


def _reduce_dim(node: ast.Call) -> ast.expr | None:
    """The dim of `x.max(d)` / `x.max(dim=d)` when that is all it is given (an explicit
    `keepdim=False` is the default)."""
    keywords = [k for k in node.keywords if not (
        k.arg == "keepdim" and isinstance(k.value, ast.Constant) and k.value.value is False)]
    if len(node.args) == 1 and not keywords:
        return node.args[0]
    if not node.args and len(keywords) == 1 and keywords[0].arg in ("dim", "axis"):
        return keywords[0].value
    return None


@cache
def activation(name: str) -> bool:
    """Whether F.name is an activation that takes its input and at most `inplace`, and is
    the same function of one tensor as torch.name (where torch has one)."""
    found = _resolve(("F", name))
    if not inspect.isfunction(found):
        return False
    try:
        params = list(inspect.signature(found).parameters.values())
    except (TypeError, ValueError):
        return False
    return bool(params) and params[0].default is inspect.Parameter.empty and all(
        p.name == "inplace" and p.default is False for p in params[1:])


def _path(node: ast.AST) -> tuple[str, ...] | None:
    parts: list[str] = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    return (node.id, *reversed(parts)) if isinstance(node, ast.Name) else None


def _functional(func: ast.AST) -> str | None:
    """'relu' for torch.relu, F.relu, torch.nn.functional.relu and nn.ReLU() (no arguments
    but inplace=): the activation this callee is; None for anything else."""
    if isinstance(func, ast.Call) and not func.args and all(
            k.arg == "inplace" for k in func.keywords):
        path = _path(func.func)
        if path and isinstance(_resolve(path), type) and _identity(_resolve(path)) == \
                _identity(_resolve(("nn", path[-1]))) and activation(path[-1].lower()):
            return path[-1].lower()
        return None
    path = _path(func)
    if not path or len(path) < 2 or not activation(path[-1]):
        return None
    found = _resolve(path)
    if found is not None and found in (_resolve(("F", path[-1])), _resolve(("torch", path[-1]))):
        return path[-1]
    return None


def _functional_call(name: str, args: list) -> ast.Call:
    func = ast.Attribute(ast.Attribute(ast.Attribute(ast.Name("torch", ast.Load()), "nn",
                                                     ast.Load()), "functional", ast.Load()),
                         name, ast.Load())
    return ast.Call(func, args, [])


def _full(node: ast.AST) -> bool:
    return isinstance(node, ast.Slice) and node.lower is None and node.upper is None and \
        node.step is None


def _ellipsis(node: ast.AST) -> bool:
    return isinstance(node, ast.Constant) and node.value is Ellipsis


def _none(node: ast.AST) -> bool:
    return isinstance(node, ast.Constant) and node.value is None


def _attribute_name(node: ast.AST) -> str | None:
    """The attribute a constant string names in getattr/setattr ('deterministic'), if it is
    an identifier (getattr(x, 'not a name') is no attribute access to write with a dot)."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str) and \
            node.value.isidentifier():
        return node.value
    return None


class _Rewrite(ast.NodeTransformer):
    def visit_Call(self, node: ast.Call) -> ast.AST:
        self.generic_visit(node)
        func = node.func
        if len(node.args) == 1 and not isinstance(node.args[0], ast.Starred) and all(
                k.arg == "inplace" for k in node.keywords) and (name := _functional(func)):
            return _functional_call(name, node.args)
        if isinstance(func, ast.Name) and func.id == "range" and len(node.args) == 2 and \
                not node.keywords and isinstance(node.args[0], ast.Constant) and \
                node.args[0].value == 0 and type(node.args[0].value) is int:
            return ast.Call(func, [node.args[1]], [])
        if isinstance(func, ast.Name) and func.id == "getattr" and len(node.args) == 2 and \
                not node.keywords and (attr := _attribute_name(node.args[1])):
            return ast.Attribute(node.args[0], attr, ast.Load())  # getattr(x, 'a') is x.a
        if not isinstance(func, ast.Attribute):
            return node
        receiver, name = func.value, func.attr
        if name == "__getitem__" and len(node.args) == 1 and not node.keywords and \
                not isinstance(node.args[0], ast.Starred):
            return ast.Subscript(receiver, node.args[0], ast.Load())  # x.__getitem__(i) is x[i]
        if name == "logical_not" and not node.keywords and (
                len(node.args) == 1 and _dtype(receiver) == ("module", "torch") or
                not node.args and _dtype(receiver) is None):
            return ast.UnaryOp(ast.Invert(), node.args[0] if node.args else receiver)
        if name in ("to", "type"):
            dtypes = [*node.args, *(k.value for k in node.keywords if k.arg == "dtype")]
            if len(dtypes) == 1 and len(node.args) + len(node.keywords) == 1 and \
                    _dtype(dtypes[0]) == _FLOAT32:
                return _call(receiver, "float", [])
        if name in ("amax", "amin") and (dim := _reduce_dim(node)) is not None:
            return _call(receiver, name, [], [ast.keyword("dim", dim)])
        if name == "float" and not node.args and not node.keywords and \
                isinstance(receiver, ast.UnaryOp) and isinstance(receiver.op, ast.Invert):
            return ast.BinOp(ast.Constant(1), ast.Sub(), _call(receiver.operand, "float", []))
        return node

    def _reduced(self, node: ast.AST) -> ast.AST | None:
        """`x.max(d)` (a values-and-indices pair) whose values are taken: `x.amax(dim=d)`."""
        if _method(node, "max", "min") and node.args and not isinstance(  # type: ignore[arg-type]
                node.args[0], ast.Starred) and _dtype(node.func.value) == ("module", "torch"):  # type: ignore
            # torch.max(x, dim=1) is x.max(dim=1): the function form of the same method
            node = _call(node.args[0], node.func.attr, node.args[1:], node.keywords)  # type: ignore
        if _method(node, "max", "min") and (dim := _reduce_dim(node)) is not None:  # type: ignore[arg-type]
            name = "amax" if node.func.attr == "max" else "amin"  # type: ignore[attr-defined]
            return _call(node.func.value, name, [], [ast.keyword("dim", dim)])  # type: ignore
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and \
                node.func.id in ("max", "min") and (dim := _reduce_dim(node)) is not None:
            # '.max(dim=1).values' typed after the dot in view: a method without its receiver
            name = "amax" if node.func.id == "max" else "amin"
            return ast.Call(ast.Name(name, ast.Load()), [], [ast.keyword("dim", dim)])
        return None

    def visit_Attribute(self, node: ast.Attribute) -> ast.AST:
        self.generic_visit(node)
        if node.attr == "values" and (reduced := self._reduced(node.value)) is not None:
            return reduced
        return node

    def visit_Subscript(self, node: ast.Subscript) -> ast.AST:
        self.generic_visit(node)
        first = node.slice.elts[0] if isinstance(node.slice, ast.Tuple) and node.slice.elts \
            else node.slice
        if (end := from_end(node.value, first)) is not None:  # x[len(x) - 1] is x[-1]
            node.slice = ast.Tuple([end, *node.slice.elts[1:]], ast.Load()) \
                if isinstance(node.slice, ast.Tuple) else end
        if isinstance(node.ctx, ast.Load) and isinstance(node.slice, ast.Tuple):
            items = list(node.slice.elts)
            while len(items) > 1 and (_full(items[-1]) or _ellipsis(items[-1])):
                items.pop()  # x[-1, :, :] and x[-1, ...] are x[-1]: the rest is all of it
            node.slice = items[0] if len(items) == 1 else ast.Tuple(items, ast.Load())
        if isinstance(node.ctx, ast.Load):
            items = node.slice.elts if isinstance(node.slice, ast.Tuple) else [node.slice]
            nones = [k for k, item in enumerate(items) if _none(item)]
            if len(nones) == 1 and all(_full(item) for item in items if not _none(item)):
                # x[:, None] is x.unsqueeze(1): a new axis of size 1 at that place
                return _call(node.value, "unsqueeze", [ast.Constant(nones[0])])
        if isinstance(node.slice, ast.Constant) and node.slice.value == 0 and \
                type(node.slice.value) is int and (reduced := self._reduced(node.value)):
            return reduced
        return node

    def visit_BinOp(self, node: ast.BinOp) -> ast.AST:
        self.generic_visit(node)
        if isinstance(node.op, ast.Mult):  # x * (1.0 / 255.0) is x / 255.0: one division
            for side, other in ((node.right, node.left), (node.left, node.right)):
                if isinstance(side, ast.BinOp) and isinstance(side.op, ast.Div) and \
                        _number(side.left) == 1 and _number(side.right) is not None:
                    return ast.BinOp(other, ast.Div(), side.right)
        if isinstance(node.op, ast.Add) and isinstance(node.left, ast.Tuple) != isinstance(
                node.right, ast.Tuple) and not any(isinstance(side, ast.Constant | ast.List)
                                                   for side in (node.left, node.right)):
            # (n,) + shape is (n, *shape), shape + (n,) is (*shape, n): one tuple, built
            def parts(side: ast.expr) -> list[ast.expr]:
                return list(side.elts) if isinstance(side, ast.Tuple) else \
                    [ast.Starred(side, ast.Load())]
            return ast.Tuple([*parts(node.left), *parts(node.right)], ast.Load())
        return node

    def visit_Expr(self, node: ast.Expr) -> ast.AST:
        self.generic_visit(node)
        call = node.value
        if isinstance(call, ast.Call) and isinstance(call.func, ast.Name) and \
                call.func.id == "setattr" and len(call.args) == 3 and not call.keywords and \
                (attr := _attribute_name(call.args[1])) and \
                not isinstance(call.args[2], ast.Starred):
            # setattr(x, 'a', v) as a statement is x.a = v
            target = ast.Attribute(call.args[0], attr, ast.Store())
            return self.visit_Assign(ast.Assign([target], call.args[2]))
        return node

    def visit_Assign(self, node: ast.Assign) -> ast.AST:
        self.generic_visit(node)
        target = node.targets[0] if len(node.targets) == 1 else None
        if isinstance(target, ast.Attribute) and target.attr == "requires_grad":
            return ast.Expr(_call(target.value, "requires_grad_", [node.value]))
        return node

    def visit_Compare(self, node: ast.Compare) -> ast.AST:
        self.generic_visit(node)

        def plain(operand: ast.expr) -> ast.expr:
            if isinstance(operand, ast.Call) and isinstance(operand.func, ast.Name) and \
                    operand.func.id == "float" and len(operand.args) == 1 and \
                    not operand.keywords and not isinstance(operand.args[0], ast.Starred):
                return operand.args[0]
            return operand

        node.left = plain(node.left)
        node.comparators = [plain(c) for c in node.comparators]
        return node

    def visit_Name(self, node: ast.Name) -> ast.AST:
        if isinstance(node.ctx, ast.Load) and node.id[:1].isupper():
            for root in ("nn", "optim"):
                found = _resolve((root, node.id))
                if isinstance(found, type):
                    return ast.Attribute(ast.Name(root, ast.Load()), node.id, ast.Load())
        return node


def rewrite(tree: ast.Module) -> ast.Module:
    """The tree with every spelling above in its one form (a copy: the input is kept)."""
    return ast.fix_missing_locations(_Rewrite().visit(copy.deepcopy(tree)))
