"""The signature table the cloze comparison binds call arguments with (code_match.py).

A dotted name is looked up only from a fixed table of modules the project itself imports
(torch, torch.nn, torch.optim, numpy, math, builtins), one attribute at a time with
`inspect.getattr_static` (no property, no module `__getattr__` runs), and only the signature
of what is found is read (`inspect.signature`, or the first lines of a torch builtin's own
docstring that spell its signature). A method of an unknown receiver is read from a fixed
list of owner classes (gymnasium's Space among them). Nothing a learner typed is imported or
called.
"""

from __future__ import annotations

import ast
import builtins
import importlib
import inspect
import re
import typing
from functools import cache
from typing import Any

# The names a cloze may start a dotted path with, and the module each stands for.
_ROOTS = {"torch": "torch", "nn": "torch.nn", "optim": "torch.optim", "F": "torch.nn.functional",
          "np": "numpy", "numpy": "numpy", "math": "math", "typing": "typing"}
# Where a method of an unknown receiver (`self.rng.choice`, `x.gather`) is looked up.
# (gymnasium's Space: `action_space.sample(mask=None)` says sample's default out loud)
_METHOD_OWNERS = (("numpy.random", "Generator"), ("torch", "Tensor"), ("torch.nn", "Module"),
                  ("torch.optim", "Optimizer"), ("gymnasium.spaces", "Space"))
_IDENT = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


def warm() -> None:
    """Import the fixed modules signatures are read from, before the first answer is graded:
    torch takes seconds to import, and a cloze is graded on the review screen's UI thread,
    while its prompt is prepared in a worker (kinds/cloze.py calls this there)."""
    for name in sorted({*_ROOTS.values(), *(owner for owner, _ in _METHOD_OWNERS)}):
        _module(name)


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


# torch documents its aliases in the first lines of their docstrings: 'concat(tensors, dim=0,
# *, out=None) -> Tensor\n\nAlias of :func:`torch.cat`.' (also concatenate, clip, absolute …).
_ALIAS_DOC = re.compile(r"\s*[^\n]*\n\s*Alias (?:of|for) :func:`(torch(?:\.\w+)+)`")


def _aliased(obj: Any) -> Any:
    """The function a torch alias stands for (torch.concat is torch.cat), else obj itself."""
    doc = getattr(obj, "__doc__", None) if inspect.isroutine(obj) else None
    if isinstance(doc, str) and (m := _ALIAS_DOC.match(doc[:300])):
        target = _resolve(tuple(m.group(1).split(".")))
        if inspect.isroutine(target) and target is not obj:
            return target
    return obj


def _identity(obj: Any) -> tuple | None:
    """A canonical name for what two spellings may share: a module, class, routine or dtype
    (a documented torch alias has the identity of the function it stands for)."""
    obj = _aliased(obj)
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


# A signature: ((name, kind, default AST or None, repeats), ...) with kind an
# inspect.Parameter kind; repeats is n for a parameter annotated `int | tuple[int, …n]`
# (Conv2d's kernel_size: 8 is (8, 8)), else 0.
Signature = tuple[tuple[str, Any, Any, int], ...]


def _repeats(annotation: Any) -> int:
    """n for `Union[int, tuple[int, int]]` (torch's _size_2_t), else 0."""
    members = typing.get_args(annotation)
    if int not in members:
        return 0
    for member in members:
        if typing.get_origin(member) is tuple and (args := typing.get_args(member)) and \
                len(args) >= 2 and all(arg is int for arg in args):
            return len(args)
    return 0


def _from_inspect(obj: Any, method: bool) -> Signature | None:
    try:
        signature = inspect.signature(obj)
    except (TypeError, ValueError):
        return None
    params = list(signature.parameters.values())
    if method and params and params[0].name == "self":
        params = params[1:]
    return tuple((p.name, p.kind, None if p.default is _PARAM.empty else
                  (_literal(p.default) or ast.Name("<default>", ast.Load())),
                  _repeats(p.annotation)) for p in params)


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
        out.append((arg.arg, kind, default, 0))
    if args.vararg:
        out.append((args.vararg.arg, _PARAM.VAR_POSITIONAL, None, 0))
    for arg, default in zip(args.kwonlyargs, args.kw_defaults, strict=True):
        out.append((arg.arg, _PARAM.KEYWORD_ONLY, default, 0))
    if args.kwarg:
        out.append((args.kwarg.arg, _PARAM.VAR_KEYWORD, None, 0))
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
