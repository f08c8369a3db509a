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
  `nn.Conv2d`), `Optional[X]` and `X | None` in an annotation, a tuple shape `(n,)` or `n`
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
import builtins
import importlib
import inspect
import re
from functools import cache
from typing import Any

MAX_CODE_CHARS = 400

# The names a cloze may start a dotted path with, and the module each stands for.
_ROOTS = {"torch": "torch", "nn": "torch.nn", "optim": "torch.optim", "F": "torch.nn.functional",
          "np": "numpy", "numpy": "numpy", "math": "math", "typing": "typing"}
# Where a method of an unknown receiver (`self.rng.choice`, `x.gather`) is looked up.
_METHOD_OWNERS = (("numpy.random", "Generator"), ("torch", "Tensor"), ("torch.nn", "Module"),
                  ("torch.optim", "Optimizer"))
# A var-positional parameter torch also takes as one sequence: zeros(*size) == zeros((n, m)).
_SHAPE_VARARGS = frozenset({"size", "shape", "dims"})
_IDENT = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


def _module(name: str) -> Any:
    try:
        return importlib.import_module(name)  # fixed names only, never the learner's
    except ImportError:
        return None


def _static(obj: Any, name: str) -> Any:
    if not _IDENT.match(name):
        return None  # no private or dunder names
    try:
        return inspect.getattr_static(obj, name)
    except AttributeError:
        return None


@cache
def _resolve(path: tuple[str, ...]) -> Any:
    """The object a dotted path names, from the fixed roots only; None when it names none."""
    root = _ROOTS.get(path[0])
    obj = _module(root) if root else None
    if obj is None and len(path) == 1 and path[0] in ("max", "min", "range", "int", "float",
                                                      "len", "sum", "abs", "round", "bool"):
        return getattr(builtins, path[0])
    for name in path[1:]:
        if obj is None:
            return None
        obj = _static(obj, name)
        if isinstance(obj, staticmethod | classmethod):
            obj = obj.__func__
    return obj


def _identity(obj: Any) -> tuple | None:
    """A canonical name for what two spellings may share: a module, class, routine or dtype."""
    if inspect.ismodule(obj):
        return ("module", obj.__name__)
    if type(obj).__name__ == "dtype" and type(obj).__module__ == "torch":
        return ("dtype", str(obj))
    if inspect.isclass(obj) or inspect.isroutine(obj):
        module = getattr(obj, "__module__", None) or ""
        return ("object", module, getattr(obj, "__qualname__", getattr(obj, "__name__", "")))
    return None


# ------------------------------------------------------------------ signatures

_PARAM = inspect.Parameter


def _literal(value: Any) -> ast.AST | None:
    if value is None or type(value) in (bool, int, float, str):
        return ast.Constant(value)
    if isinstance(value, tuple) and all(v is None or type(v) in (bool, int, float, str)
                                        for v in value):
        return ast.Tuple([ast.Constant(v) for v in value], ast.Load())
    return None


# A signature: ((name, kind, default AST or None), ...) with kind an inspect.Parameter kind.
Signature = tuple[tuple[str, Any, Any], ...]


def _from_inspect(obj: Any, method: bool) -> Signature | None:
    try:
        signature = inspect.signature(obj)
    except (TypeError, ValueError):
        return None
    params = list(signature.parameters.values())
    if method and params and params[0].name == "self":
        params = params[1:]
    return tuple((p.name, p.kind, None if p.default is _PARAM.empty else
                  (_literal(p.default) or ast.Name("<default>", ast.Load()))) for p in params)


def _from_doc(obj: Any, name: str) -> list[Signature]:
    """torch's builtins carry their signatures as the docstring's 'name(...) -> ...' lines."""
    doc = getattr(obj, "__doc__", None)
    if not isinstance(doc, str):
        return []
    found = []
    pattern = re.compile(rf"^\s*(?:\.\.\s+function::\s+)?{re.escape(name)}\((.*)\)\s*(?:->.*)?$")
    for line in doc.splitlines()[:200]:
        if not (m := pattern.match(line)):
            continue
        params = m.group(1)
        if re.search(r"\*\w", params):  # '*size, *, out=None': one star is enough
            params = re.sub(r",\s*\*\s*(?=,|$)", "", params)
        try:
            tree = ast.parse(f"def f({params}): pass")
        except SyntaxError:
            continue
        args = tree.body[0].args  # type: ignore[attr-defined]
        found.append(_from_arguments(args))
    return found


def _from_arguments(args: ast.arguments) -> Signature:
    out: list[tuple[str, Any, Any]] = []
    positional = [*args.posonlyargs, *args.args]
    defaults = [None] * (len(positional) - len(args.defaults)) + list(args.defaults)
    for i, (arg, default) in enumerate(zip(positional, defaults, strict=True)):
        kind = _PARAM.POSITIONAL_ONLY if i < len(args.posonlyargs) else \
            _PARAM.POSITIONAL_OR_KEYWORD
        out.append((arg.arg, kind, default))
    if args.vararg:
        out.append((args.vararg.arg, _PARAM.VAR_POSITIONAL, None))
    for arg, default in zip(args.kwonlyargs, args.kw_defaults, strict=True):
        out.append((arg.arg, _PARAM.KEYWORD_ONLY, default))
    if args.kwarg:
        out.append((args.kwarg.arg, _PARAM.VAR_KEYWORD, None))
    return tuple(out)


def _signatures_of(obj: Any, name: str, method: bool) -> list[tuple[Signature, bool]]:
    if obj is None:
        return []
    torchy = (getattr(obj, "__module__", "") or "").startswith("torch") or \
        type(obj).__name__ in ("method_descriptor", "builtin_function_or_method") and \
        "torch" in repr(obj)
    found = []
    if (own := _from_inspect(obj, method)) is not None:
        found.append((own, torchy))
    else:
        found.extend((sig, torchy) for sig in _from_doc(obj, name))
    return found


@cache
def _signatures(path: tuple[str, ...] | None, method: str | None) -> tuple:
    """Candidate signatures for a call: of the object a dotted path names, and (for a method
    of an unknown receiver) of the method of that name on the fixed owner classes."""
    found: list[tuple[Signature, bool]] = []
    if path is not None:
        found.extend(_signatures_of(_resolve(path), path[-1], False))
    if method is not None:
        for module, owner in _METHOD_OWNERS:
            cls = _static(_module(module), owner) if _module(module) is not None else None
            attr = _static(cls, method) if cls is not None else None
            found.extend(_signatures_of(attr, method, True))
    return tuple(found)


# ------------------------------------------------------------------ canonical trees


def _dotted(node: ast.AST) -> tuple[str, ...] | None:
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if isinstance(node, ast.Name):
        return (node.id, *reversed(parts))
    return None


def _key(canon: Any) -> str:
    return repr(canon)


class _Canon:
    def __init__(self) -> None:
        self.annotation = 0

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

    def _factors(self, node: ast.AST, out: list) -> None:
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Mult):
            self._factors(node.left, out)
            self._factors(node.right, out)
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
        if isinstance(node.op, ast.Mult):
            factors: list = []
            self._factors(node, factors)
            return ("product", tuple(sorted(factors, key=_key)))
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
        keywords = tuple(sorted(((k.arg, self(k.value)) for k in node.keywords), key=_key))
        return ("call", func, args, keywords)

    def _bind(self, signature: Signature, torchy: bool, node: ast.Call) -> tuple | None:
        """The call's arguments by parameter name, explicit defaults left out; None when
        they do not fit this signature."""
        if any(k.arg is None for k in node.keywords):
            return None  # **kwargs: not bindable
        names = [name for name, _, _ in signature]
        kinds = {name: kind for name, kind, _ in signature}
        defaults = {name: default for name, _, default in signature}
        positional = [name for name, kind, _ in signature
                      if kind in (_PARAM.POSITIONAL_ONLY, _PARAM.POSITIONAL_OR_KEYWORD)]
        varargs = next((name for name, kind, _ in signature if kind == _PARAM.VAR_POSITIONAL),
                       None)
        varkw = next((name for name, kind, _ in signature if kind == _PARAM.VAR_KEYWORD), None)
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
            value = self(bound[name])
            if defaults.get(name) is not None and value == self(defaults[name]):
                continue  # the default said out loud is the same call
            out.append((name, value))
        out.extend(sorted(((name, self(v)) for name, v in keywords.items()), key=_key))
        return tuple(out)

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


def canonical(text: str) -> Any:
    """The canonical tree of a line of code, or None when it does not parse."""
    tree = _parse(text)
    if tree is None:
        return None
    try:
        return _Canon()(tree.body)
    except RecursionError:
        return None


def same_code(given: str, expected: str) -> bool | None:
    """Whether two pieces of code are the same by their canonical trees; None when one of
    them does not parse (the caller compares the text). A bare expression where `return
    expression` was expected is the same: the learner left out the keyword, not the idea."""
    left, right = canonical(given), canonical(expected)
    if left is None or right is None:
        return None
    if left == right:
        return True
    if len(right) == 1 and len(left) == 1 and right[0][0] == "Return" and \
            left[0][0] == "expr":
        value = dict(right[0][1]).get("value")
        return value is not None and left[0][1] == value
    return False
