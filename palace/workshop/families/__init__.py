"""What the Workshop knows about each real function an exercise may stand for: one registry.

A *family* is keyed by the function's reference ("dqn.agent:AgentDQN._sample_targets"). It gives
- `cases()`: the level-1 behaviour cases, each a name and a `run(fn)` that calls a function
  (the project's own, then the learner's) on the same random or edge inputs, and optionally a
  `check(expected, got)` for properties a second right answer may reach another way (sampling);
- `plug(fn)`: puts a function in place of the real one inside dqn, for the probe environments
  (level 2) and CartPole (level 3), and returns the undo. A learner's function is only ever
  plugged in the check's child process; `palace check` and the tests plug the exercise's own
  reference and starting code (project code) and undo it afterwards;
- `probe_overrides`: config values the probes need for the function to matter (a soft τ for the
  soft sync, say);
- `extra_probes`: names in `palace.workshop.probes.EXTRA_PROBES` run after the five probes, for
  a function whose realistic bug those five cannot see (rewards in streaks for the sampler).

One module per part of dqn registers its families (`preprocessing`, `network`, `agent`,
`agent_init` (the constructor), `replay`, `schedules`); adding a function to the Workshop is one entry in one of them.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

MODULES = ("preprocessing", "network", "agent", "agent_init", "replay", "schedules")


@dataclass(frozen=True)
class Case:
    name: str
    run: Callable[[Callable[..., Any]], Any]
    # (expected, got) -> None or one line; default: palace.workshop.compare.compare
    check: Callable[[Any, Any], str | None] | None = None


@dataclass(frozen=True)
class Family:
    function: str
    cases: Callable[[], list[Case]]
    plug: Callable[[Callable[..., Any]], Callable[[], None]] | None = None
    probe_overrides: dict[str, Any] = field(default_factory=dict)
    extra_probes: tuple[str, ...] = ()


_FAMILIES: dict[str, Family] = {}


def family(function: str, *, plug: Callable[[Callable[..., Any]], Callable[[], None]] | None = None,
           probe_overrides: dict[str, Any] | None = None, extra_probes: tuple[str, ...] = ()) -> Callable:
    """Decorator: register `cases` (a function returning the level-1 cases) for `function`."""
    def register(cases: Callable[[], list[Case]]) -> Callable[[], list[Case]]:
        if function in _FAMILIES:
            raise ValueError(f"workshop family {function!r} registered twice")
        _FAMILIES[function] = Family(function, cases, plug, dict(probe_overrides or {}), tuple(extra_probes))
        return cases
    return register


def _load_all() -> None:
    for name in MODULES:
        importlib.import_module(f"palace.workshop.families.{name}")


def get_family(function: str) -> Family:
    """The family of `function`; KeyError when no module registers it."""
    _load_all()
    return _FAMILIES[function]


def known_functions() -> list[str]:
    _load_all()
    return sorted(_FAMILIES)


def real_function(function: str) -> Callable[..., Any]:
    """The project's own function object (not a patched one: read from the source module)."""
    from palace.live_code import resolve_ref

    return resolve_ref(function, "function")


Undo = Callable[[], None]


def patch_method(owner: type, name: str) -> Callable[[Callable[..., Any]], Undo]:
    """A plug that replaces a method on its class; returns the undo (puts the real one back)."""
    def plug(fn: Callable[..., Any]) -> Undo:
        real = vars(owner)[name]
        setattr(owner, name, fn)
        return lambda: setattr(owner, name, real)
    return plug


def patch_function(name: str, *modules: str) -> Callable[[Callable[..., Any]], Undo]:
    """A plug that replaces a module-level function in each module that uses it."""
    def plug(fn: Callable[..., Any]) -> Undo:
        owners = [importlib.import_module(module) for module in modules]
        reals = [getattr(owner, name) for owner in owners]
        for owner in owners:
            setattr(owner, name, fn)

        def undo() -> None:
            for owner, real in zip(owners, reals, strict=True):
                setattr(owner, name, real)
        return undo
    return plug
