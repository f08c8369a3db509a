"""The demo contract: `@demo` registers a function; `Demo.run` validates raw values and runs it.

    from typing import Annotated
    from palace.demos.base import demo, Range, Choice
    from palace.demos.blocks import Text

    @demo("Frames at different skips")
    def skip_frames(skip: Annotated[int, Range(0, 10)] = 4,
                    mode: Annotated[str, Choice("nearest", "bilinear")] = "nearest") -> list[Block]:
        "One line that says what the learner will see."
        ...

Every parameter has a type (int, float, bool or str), a default, and for numbers a Range.
`Demo.run(**raw)` accepts strings too (from a CLI flag or a TUI input), converts and checks
them, and raises `DemoParamError` with a one-line message naming the parameter and its bounds.
"""

from __future__ import annotations

import importlib
import inspect
import typing
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from palace.errors import PalaceError


class DemoParamError(PalaceError):
    """A demo parameter value that is of the wrong type or out of bounds."""


class DemoRefError(PalaceError):
    """A `module:function` demo reference that does not resolve to a registered demo."""


@dataclass(frozen=True)
class Range:
    low: float
    high: float


@dataclass(frozen=True)
class Choice:
    options: tuple[str, ...]

    def __init__(self, *options: str) -> None:
        object.__setattr__(self, "options", tuple(options))


@dataclass(frozen=True)
class Param:
    name: str
    type: type
    default: Any
    bounds: Range | Choice | None = None

    def describe(self) -> str:
        if isinstance(self.bounds, Range):
            return f"{self.type.__name__} in [{_fmt(self.bounds.low)}, {_fmt(self.bounds.high)}]"
        if isinstance(self.bounds, Choice):
            return " | ".join(self.bounds.options)
        return self.type.__name__

    def convert(self, raw: Any) -> Any:
        value = self._coerce(raw)
        if isinstance(self.bounds, Range) and not (self.bounds.low <= value <= self.bounds.high):
            raise DemoParamError(
                f"{self.name} = {raw!r} is out of range: expected {self.describe()}"
            )
        if isinstance(self.bounds, Choice) and value not in self.bounds.options:
            raise DemoParamError(
                f"{self.name} = {raw!r} is not one of: {', '.join(self.bounds.options)}"
            )
        return value

    def _coerce(self, raw: Any) -> Any:
        from dqn.config import parse_scalar  # the one reader of typed text, shared with --set

        try:
            return parse_scalar(self.type, raw)
        except ValueError as exc:
            raise DemoParamError(f"{self.name} = {exc}") from None


def _fmt(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else repr(x)


@dataclass(frozen=True)
class Demo:
    ref: str  # "palace.demos.room_module:function"
    name: str  # the function name, used by `palace demo ROOM NAME`
    title: str
    summary: str
    params: tuple[Param, ...]
    func: Callable[..., list]

    def run(self, **raw: Any) -> list:
        known = {p.name: p for p in self.params}
        unknown = sorted(set(raw) - set(known))
        if unknown:
            names = ", ".join(known) or "none"
            raise DemoParamError(f"{self.name}: unknown parameter {unknown[0]!r} (parameters: {names})")
        values = {name: p.convert(raw[name]) if name in raw else p.default for name, p in known.items()}
        return self.func(**values)


_REGISTRY: dict[str, Demo] = {}


def demo(title: str) -> Callable[[Callable[..., list]], Callable[..., list]]:
    """Register a demo function; its signature is the parameter spec."""

    def register(func: Callable[..., list]) -> Callable[..., list]:
        hints = typing.get_type_hints(func, include_extras=True)
        params = []
        for name, parameter in inspect.signature(func).parameters.items():
            if parameter.default is inspect.Parameter.empty:
                raise TypeError(f"demo {func.__name__}: parameter {name} needs a default")
            hint = hints.get(name, type(parameter.default))
            bounds = None
            if typing.get_origin(hint) is typing.Annotated:
                base, *extras = typing.get_args(hint)
                bounds = next((e for e in extras if isinstance(e, Range | Choice)), None)
            else:
                base = hint
            if base not in (int, float, bool, str):
                raise TypeError(f"demo {func.__name__}: parameter {name} must be int, float, bool or str")
            if base in (int, float) and not isinstance(bounds, Range):
                raise TypeError(f"demo {func.__name__}: numeric parameter {name} needs a Range")
            params.append(Param(name, base, parameter.default, bounds))
        ref = f"{func.__module__}:{func.__name__}"
        summary = inspect.getdoc(func) or ""
        _REGISTRY[ref] = Demo(ref, func.__name__, title, summary.split("\n\n")[0], tuple(params), func)
        return func

    return register


def get_demo(ref: str) -> Demo:
    """The demo behind `module:function`, importing its module on first use."""
    module_name, sep, func_name = ref.partition(":")
    if not sep or not module_name or not func_name:
        raise DemoRefError(f"demo reference {ref!r} is not of the form 'module:function'")
    if ref not in _REGISTRY:
        try:
            importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            raise DemoRefError(f"demo reference {ref!r}: no module {exc.name!r}") from None
    if ref not in _REGISTRY:
        raise DemoRefError(f"demo reference {ref!r}: no @demo function {func_name!r} in {module_name}")
    return _REGISTRY[ref]


def room_demos(room_id: str) -> list[Demo]:
    """All demos of one room, in the order their module defines them."""
    from palace.demos import room_modules

    module_name = room_modules()[room_id]
    importlib.import_module(module_name)
    return [d for d in _REGISTRY.values() if d.ref.startswith(module_name + ":")]
