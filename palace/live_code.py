"""Live code: the real objects and source behind a card's `code` references and `predict` prompts.

    source = live_source("dqn.agent:AgentDQN._train_q_online")

Resolving a reference imports its module (dqn code may import torch), so callers run these in
a worker thread, never while the app opens.
"""

from __future__ import annotations

import importlib
import inspect
import textwrap
from typing import TYPE_CHECKING, Any

from palace.errors import PalaceError

if TYPE_CHECKING:
    from palace.content import Prompt


def resolve_ref(ref: str, what: str = "code reference") -> Any:
    """The object behind "module:qualname" (e.g. "dqn.agent:AgentDQN._train_q_online")."""
    module_name, sep, qualname = ref.partition(":")
    if not sep or not module_name or not qualname:
        raise PalaceError(f"{what} {ref!r} is not of the form 'module:qualname'")
    try:
        obj: Any = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        raise PalaceError(f"{what} {ref!r}: no module {exc.name!r}") from None
    for part in qualname.split("."):
        owner = obj
        # Look in the class __dict__ first so properties and staticmethods keep their source.
        raw = vars(owner).get(part) if isinstance(owner, type) else None
        if raw is None:
            if not hasattr(owner, part):
                raise PalaceError(f"{what} {ref!r}: {getattr(owner, '__name__', owner)!s} "
                                  f"has no attribute {part!r}")
            raw = getattr(owner, part)
        obj = raw
    if isinstance(obj, property):
        obj = obj.fget
    if isinstance(obj, staticmethod | classmethod):
        obj = obj.__func__
    return obj


def live_source(ref: str) -> str:
    """The real, dedented source of a code reference (a function, class, method or constant)."""
    obj = resolve_ref(ref)
    try:
        return textwrap.dedent(inspect.getsource(obj))
    except (TypeError, OSError):
        pass
    # A module-level or class-level constant: find its assignment statement.
    module_name, _, qualname = ref.partition(":")
    source = _assignment_source(module_name, qualname)
    if source is None:
        raise PalaceError(f"code reference {ref!r}: no source found for this object")
    return source


def _assignment_source(module_name: str, qualname: str) -> str | None:
    import ast

    module = importlib.import_module(module_name)
    try:
        text = inspect.getsource(module)
    except (TypeError, OSError):
        return None
    *owners, name = qualname.split(".")
    body = ast.parse(text).body
    for owner in owners:  # walk into the class that holds the constant
        node = next((n for n in body if isinstance(n, ast.ClassDef) and n.name == owner), None)
        if node is None:
            return None
        body = node.body
    for node in body:
        targets: list[ast.expr] = []
        if isinstance(node, ast.Assign):
            targets = node.targets
        elif isinstance(node, ast.AnnAssign):
            targets = [node.target]
        if any(isinstance(t, ast.Name) and t.id == name for t in targets):
            segment = ast.get_source_segment(text, node)
            return textwrap.dedent(segment) + "\n" if segment else None
    return None


def compute_prediction(prompt: Prompt) -> Any:
    """Run a `predict` prompt's function (no arguments) and return the value to predict."""
    if not prompt.compute:
        raise PalaceError(f"prompt {prompt.id}: no compute reference")
    func = resolve_ref(prompt.compute, what=f"prompt {prompt.id}: compute")
    if not callable(func):
        raise PalaceError(f"prompt {prompt.id}: {prompt.compute} is not callable")
    return func()
