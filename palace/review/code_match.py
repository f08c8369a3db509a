"""Cloze code compared as Python's own parser reads it, not as text.

The learner's line and the expected line are parsed with `ast` and each turned into a
canonical tree, where what does not change the value is normalised away:

- keyword or positional arguments, bound to the real signature of the called function where
  it can be found safely: `nn.Conv2d(c, 32, 8, 4)` is `nn.Conv2d(c, 32, kernel_size=8,
  stride=4)`, `max(1)` on a tensor is `max(dim=1)`, an argument equal to its default is the
  same call as none (`torch.cat(x)` is `torch.cat(x, dim=0)`);
- the order of the operands of `+`/`-` chains, `*` chains, `==`/`!=`/`is`, `a > b` vs
  `b < a`, and the arguments of the builtin `max`/`min` of two values;
- names that reach the same object (`torch.float` is `torch.float32`, `torch.nn.Conv2d` is
  `nn.Conv2d`, a documented torch alias `torch.concat` is `torch.cat`), a size parameter
  typed `int | tuple[int, int]` given as `(8, 8)` or `8`, a string annotation `"bool"`, `Optional[X]` and `X | None` in an annotation, a tuple shape `(n,)` or `n`
  where torch takes either (`torch.zeros(*size)`), redundant parentheses, quote style, a
  whole float `255.0` as `255`, a leading `return` the learner left out.

Never normalised: an operator, an operand, a constant, a dim, a method call (`detach()`), the
order of a shape. Those stay different, so every trap stays wrong.

Safety: nothing the learner typed is imported, evaluated or called. A dotted name is looked up
only from a fixed table of modules the project itself imports (torch, torch.nn, torch.optim,
numpy, math, builtins), one attribute at a time with `inspect.getattr_static` (no property,
no module `__getattr__` runs), and only the signature of what is found is read
(`inspect.signature`, or the first line of a torch builtin's own docstring).
"""

from __future__ import annotations

import ast
import re
from collections.abc import Sequence
from typing import Any

from palace.review.code_context import dotted as _dotted
from palace.review.code_context import qualify, unalias
from palace.review.code_rewrites import rewrite
from palace.review.code_signatures import (
    _PARAM,
    _ROOTS,
    Signature,
    _identity,
    _resolve,
    _signatures,
)

MAX_CODE_CHARS = 400
# A var-positional parameter torch also takes as one sequence: zeros(*size) == zeros((n, m)).
_SHAPE_VARARGS = frozenset({"size", "shape", "dims"})


# ------------------------------------------------------------------ canonical trees


def _key(canon: Any) -> str:
    return repr(canon)


class _Canon:
    def __init__(self, rank: int | None = None) -> None:
        self.annotation = 0
        self.rank = rank  # the prompt's: a negative dim -k is the dim rank - k

    def __call__(self, node: Any) -> Any:
        if isinstance(node, list):
            return tuple(self(n) for n in node)
        if not isinstance(node, ast.AST):
            return node
        method = getattr(self, f"_{type(node).__name__}", None)
        if method is not None:
            return method(node)
        return self._generic(node)

    def _generic(self, node: ast.AST) -> Any:
        fields = tuple((name, self(value)) for name, value in ast.iter_fields(node)
                       if name not in ("ctx", "type_comment", "kind"))
        return (type(node).__name__, fields)

    # -- leaves
    def _Constant(self, node: ast.Constant) -> Any:
        value = node.value
        if isinstance(value, bool) or value is None or value is Ellipsis:
            return ("const", repr(value))
        if isinstance(value, float) and value.is_integer():
            return ("num", int(value))  # 255.0 in a float expression is 255
        if isinstance(value, int | float):
            return ("num", value)
        return ("const", type(value).__name__, value)  # 'a' and "a" alike

    def _Name(self, node: ast.Name) -> Any:
        if node.id in _ROOTS and (ident := _identity(_resolve((node.id,)))) is not None:
            return ident
        return ("name", node.id)

    def _Attribute(self, node: ast.Attribute) -> Any:
        path = _dotted(node)
        if path is not None and path[0] in _ROOTS:
            if (ident := _identity(_resolve(path))) is not None:
                return ident
        return ("attr", self(node.value), node.attr)

    # -- operators
    def _UnaryOp(self, node: ast.UnaryOp) -> Any:
        if isinstance(node.op, ast.USub) and isinstance(node.operand, ast.Constant) and \
                type(node.operand.value) in (int, float):
            return self._Constant(ast.Constant(-node.operand.value))
        if isinstance(node.op, ast.USub | ast.UAdd) and self._is_sum(node.operand):
            return self._sum(node)
        return ("unary", type(node.op).__name__, self(node.operand))

    @staticmethod
    def _is_sum(node: ast.AST) -> bool:
        return isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add | ast.Sub)

    def _terms(self, node: ast.AST, sign: int, out: list) -> None:
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add | ast.Sub):
            self._terms(node.left, sign, out)
            self._terms(node.right, sign if isinstance(node.op, ast.Add) else -sign, out)
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub) and not (
                isinstance(node.operand, ast.Constant)):
            self._terms(node.operand, -sign, out)
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.UAdd):
            self._terms(node.operand, sign, out)
        else:
            out.append((sign, self(node)))

    @staticmethod
    def _concatenates(node: ast.AST) -> bool:
        """'+' on strings, lists or tuples joins them in order: never reordered."""
        return any(isinstance(n, ast.List | ast.Tuple | ast.JoinedStr | ast.ListComp) or
                   isinstance(n, ast.Constant) and isinstance(n.value, str | bytes)
                   for n in ast.walk(node) if not isinstance(n, ast.Call | ast.Subscript))

    def _sum(self, node: ast.AST) -> Any:
        terms: list = []
        self._terms(node, 1, terms)
        return ("sum", tuple(sorted(terms, key=_key)))

    def _factors(self, node: ast.AST, out: list, over: list) -> None:
        """A chain of * and / as numerator and denominator factors: a / b * c is a * c / b."""
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Mult):
            self._factors(node.left, out, over)
            self._factors(node.right, out, over)
        elif isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div):
            self._factors(node.left, out, over)
            self._factors(node.right, over, out)
        else:
            out.append(self(node))

    def _union(self, node: ast.AST, out: list) -> None:
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.BitOr):
            self._union(node.left, out)
            self._union(node.right, out)
        else:
            out.append(self(node))

    def _BinOp(self, node: ast.BinOp) -> Any:
        if isinstance(node.op, ast.Add | ast.Sub) and not self._concatenates(node):
            return self._sum(node)
        if isinstance(node.op, ast.Mult | ast.Div):
            # True division commutes with * over the reals: percent / 100 * size is
            # size * percent / 100. In floats the last bit may differ, and int() of it by one
            # in rare cases (29 / 100 * 100 is 28.999…); that is not the idea a cloze tests
            # (where the percent goes), so the two are one answer. // and % stay themselves.
            factors: list = []
            over: list = []
            self._factors(node, factors, over)
            if not over:
                return ("product", tuple(sorted(factors, key=_key)))
            return ("fraction", tuple(sorted(factors, key=_key)), tuple(sorted(over, key=_key)))
        if isinstance(node.op, ast.BitOr) and self.annotation:
            members: list = []
            self._union(node, members)
            return ("union", tuple(sorted(set(members), key=_key)))
        return ("binop", type(node.op).__name__, self(node.left), self(node.right))

    def _Compare(self, node: ast.Compare) -> Any:
        if len(node.ops) == 1:
            op, left, right = type(node.ops[0]).__name__, node.left, node.comparators[0]
            if op in ("Gt", "GtE"):  # a > b is b < a
                op, left, right = {"Gt": "Lt", "GtE": "LtE"}[op], right, left
            sides = (self(left), self(right))
            if op in ("Eq", "NotEq", "Is", "IsNot"):
                sides = tuple(sorted(sides, key=_key))
            return ("compare", op, sides)
        return self._generic(node)

    # -- annotations: Optional[X] is X | None
    def _annotate(self, node: ast.AST | None) -> Any:
        if node is None:
            return None
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and \
                len(node.value) <= MAX_CODE_CHARS:
            try:  # done: "bool" is done: bool (a forward reference, PEP 563's string form)
                node = ast.parse(node.value.strip(), mode="eval").body
            except (SyntaxError, ValueError, RecursionError, MemoryError):
                pass
        self.annotation += 1
        try:
            return self(node)
        finally:
            self.annotation -= 1

    def _AnnAssign(self, node: ast.AnnAssign) -> Any:
        return ("annassign", self(node.target), self._annotate(node.annotation),
                self(node.value))

    def _arg(self, node: ast.arg) -> Any:
        return ("arg", node.arg, self._annotate(node.annotation))

    def _Subscript(self, node: ast.Subscript) -> Any:
        path = _dotted(node.value)
        name = path[-1] if path and (len(path) == 1 or path[0] == "typing") else None
        if name in ("Optional", "Union"):
            members = node.slice.elts if isinstance(node.slice, ast.Tuple) else [node.slice]
            if name == "Optional":
                members = [*members, ast.Constant(None)]
            self.annotation += 1
            try:
                canon = tuple(sorted({self(m) for m in members}, key=_key))
            finally:
                self.annotation -= 1
            return ("union", canon) if len(canon) > 1 else canon[0]
        return ("subscript", self(node.value), self(node.slice))

    # -- calls
    def _Call(self, node: ast.Call) -> Any:
        func = self(node.func)
        path = _dotted(node.func)
        method = node.func.attr if isinstance(node.func, ast.Attribute) else None
        if isinstance(node.func, ast.Name) and node.func.id not in _ROOTS:
            method = node.func.id  # '.gather(…)' typed without its receiver
        resolvable = path if path is not None and (path[0] in _ROOTS or len(path) == 1) else None
        if method is not None and resolvable is not None and len(resolvable) > 1 and \
                _resolve(resolvable) is not None:
            method = None  # torch.zeros is torch's, not a method
        args = tuple(self(a) for a in node.args)
        if path in (("max",), ("min",)) and not node.keywords and len(args) >= 2 and not any(
                isinstance(a, ast.Starred | ast.Constant) for a in node.args):
            # max(a, b) is max(b, a); a tensor's .max(dim, keepdim) has a constant dim
            return ("call", func, tuple(sorted(args, key=_key)), ())
        for number, (signature, torchy) in enumerate(_signatures(resolvable, method)):
            bound = self._bind(signature, torchy, node)
            if bound is not None:
                return ("call", func, number, bound)
        keywords = tuple(sorted(((k.arg, self._dim(k.arg, self(k.value)))
                                 for k in node.keywords), key=_key))
        return ("call", func, args, keywords)

    def _dim(self, name: str | None, value: Any) -> Any:
        """A negative dim counted from the front: dim=-1 of a [B, 3] tensor is dim=1."""
        if name == "dim" and self.rank and isinstance(value, tuple) and value[:1] == ("num",) \
                and isinstance(value[1], int) and -self.rank <= value[1] < 0:
            return ("num", value[1] + self.rank)
        return value

    def _bind(self, signature: Signature, torchy: bool, node: ast.Call) -> tuple | None:
        """The call's arguments by parameter name, explicit defaults left out; None when
        they do not fit this signature."""
        if any(k.arg is None for k in node.keywords):
            return None  # **kwargs: not bindable
        names = [name for name, *_ in signature]
        kinds = {name: kind for name, kind, *_ in signature}
        defaults = {name: default for name, _, default, _ in signature}
        repeats = {name: n for name, *_, n in signature}
        positional = [name for name, kind, *_ in signature
                      if kind in (_PARAM.POSITIONAL_ONLY, _PARAM.POSITIONAL_OR_KEYWORD)]
        varargs = next((name for name, kind, *_ in signature if kind == _PARAM.VAR_POSITIONAL),
                       None)
        varkw = next((name for name, kind, *_ in signature if kind == _PARAM.VAR_KEYWORD), None)
        bound: dict[str, Any] = {}
        extra: list[ast.AST] = []
        args = list(node.args)
        for i, arg in enumerate(args):
            if i < len(positional) and not isinstance(arg, ast.Starred):
                bound[positional[i]] = arg
            elif varargs is not None and i >= len(positional):
                extra.append(arg)
            else:
                return None
        keywords: dict[str, Any] = {}
        for keyword in node.keywords:
            name = keyword.arg
            if name == "axis" and torchy and "axis" not in kinds and "dim" in kinds:
                name = "dim"  # torch takes numpy's axis= for dim= (x.mean(axis=2))
            if name == varargs and varargs in _SHAPE_VARARGS and torchy and not extra:
                extra = [keyword.value]  # zeros(size=(n, m)) is zeros(n, m)
                continue
            if name in bound or name in keywords:
                return None
            if name in kinds and kinds[name] in (_PARAM.POSITIONAL_OR_KEYWORD,
                                                 _PARAM.KEYWORD_ONLY):
                bound[name] = keyword.value
            elif varkw is not None:
                keywords[name] = keyword.value  # type: ignore[index]
            else:
                return None
        if any(kinds[name] != _PARAM.VAR_POSITIONAL and name not in bound and
               defaults[name] is None and kinds[name] not in (_PARAM.VAR_KEYWORD,)
               for name in names):
            return None  # a required parameter is missing
        if varargs in _SHAPE_VARARGS and torchy and len(extra) == 1 and \
                isinstance(extra[0], ast.Tuple | ast.List):
            extra = list(extra[0].elts)  # zeros((n,)) is zeros(n)
        out = []
        for name in names:
            if name == varargs:
                if extra:
                    out.append((name, tuple(self(a) for a in extra)))
                continue
            if name not in bound:
                continue
            value = self._dim(name, self(self._one_size(bound[name], repeats[name])))
            if defaults.get(name) is not None and value == self(defaults[name]):
                continue  # the default said out loud is the same call
            out.append((name, value))
        out.extend(sorted(((name, self(v)) for name, v in keywords.items()), key=_key))
        return tuple(out)

    @staticmethod
    def _one_size(node: ast.AST, repeats: int) -> ast.AST:
        """`(8, 8)` for a parameter that takes `int | tuple[int, int]` is `8`."""
        if repeats and isinstance(node, ast.Tuple) and len(node.elts) == repeats and \
                len({ast.dump(e) for e in node.elts}) == 1:
            return node.elts[0]
        return node

    # -- statements
    def _Expr(self, node: ast.Expr) -> Any:
        return ("expr", self(node.value))

    def _If(self, node: ast.If) -> Any:
        return ("if", self(node.test))  # a header: the body is not the learner's

    def _While(self, node: ast.While) -> Any:
        return ("while", self(node.test))


def _parse(text: str) -> ast.Module | None:
    source = text.strip()
    if not source or len(source) > MAX_CODE_CHARS:
        return None
    source = source[1:] if source.startswith(".") else source  # the dot is in view
    candidates = [source]
    if re.match(r"^(?:if|elif|while|for|with)\b", source):
        header = re.sub(r"^elif\b", "if", source.rstrip(":").rstrip())
        candidates = [header + ": pass"]
    for candidate in candidates:
        try:
            return ast.parse(candidate, mode="exec")
        except (SyntaxError, ValueError, RecursionError, MemoryError):
            continue
    return None


def canonical(text: str, rank: int | None = None) -> Any:
    """The canonical tree of a line of code, or None when it does not parse."""
    tree = _parse(text)
    if tree is None:
        return None
    try:
        return _Canon(rank)(rewrite(tree).body)
    except RecursionError:
        return None


def canonical_pair(given: str, expected: str, *, rank: int | None = None,
                   aliases: Sequence[tuple[str, str]] = ()) -> tuple[Any, Any] | None:
    """The canonical trees of both sides, each read with the other's module prefixes and the
    source's aliases; None when one of them does not parse."""
    trees = _parse(given), _parse(expected)
    if trees[0] is None or trees[1] is None:
        return None
    try:
        left_tree, right_tree = rewrite(trees[0]), rewrite(trees[1])
        left_tree = unalias(qualify(left_tree, right_tree), aliases)
        right_tree = unalias(qualify(right_tree, left_tree), aliases)
        return _Canon(rank)(left_tree.body), _Canon(rank)(right_tree.body)
    except RecursionError:
        return None


def same_code(given: str, expected: str, *, rank: int | None = None,
              aliases: Sequence[tuple[str, str]] = ()) -> bool | None:
    """Whether two pieces of code are the same by their canonical trees; None when one of
    them does not parse (the caller compares the text). A bare expression where `return
    expression` was expected is the same: the learner left out the keyword, not the idea.
    Each side is read with the other's module prefixes and the source's local `aliases`
    (code_context.py); `rank` is the rank of the tensors the code's dims count."""
    pair = canonical_pair(given, expected, rank=rank, aliases=aliases)
    if pair is None:
        return None
    left, right = pair
    if left == right:
        return True
    if len(right) == 1 and len(left) == 1 and right[0][0] == "Return" and \
            left[0][0] == "expr":
        value = dict(right[0][1]).get("value")
        return value is not None and left[0][1] == value
    return False
