"""Level 1: the learner's function against the project's own, case by case.

Each case runs the project's function and then the learner's on the same inputs (rebuilt from
fixed seeds, so neither sees the other's side effects) and compares what they return, or what
their side effects left behind. One line per case; the first failing case is shown first.
"""

from __future__ import annotations

import traceback
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from palace.workshop.compare import Raised, compare
from palace.workshop.families import get_family


@dataclass(frozen=True)
class CaseResult:
    level: int
    name: str
    ok: bool
    message: str = ""  # one line: what differs, or the learner's exception

    def to_json(self) -> dict[str, Any]:
        return {"type": "case", "level": self.level, "name": self.name, "ok": self.ok,
                "message": self.message}


def where_raised(exc: BaseException, learner_file: str | None) -> str:
    """' (line N of the learner's file)' when the traceback passes through it."""
    if learner_file is None:
        return ""
    for frame in reversed(traceback.extract_tb(exc.__traceback__)):
        if Path(frame.filename).name == Path(learner_file).name:
            return f" (line {frame.lineno} of {Path(learner_file).name})"
    return ""


def call(run: Callable[[Callable[..., Any]], Any], fn: Callable[..., Any],
         learner_file: str | None = None) -> Any:
    try:
        return run(fn)
    except Exception as exc:  # noqa: BLE001 - the learner's code may raise anything
        message = (str(exc).splitlines() or [""])[0][:160]
        return Raised(type(exc).__name__, message + where_raised(exc, learner_file))


def expected_results(function: str, reference: Callable[..., Any]) -> list[Any]:
    """What the project's own function gives on every case (to check several files against)."""
    return [call(case.run, reference) for case in get_family(function).cases()]


def run_level1(function: str, reference: Callable[..., Any], learner: Callable[..., Any],
               learner_file: str | None = None, *, expected: list[Any] | None = None,
               stop_at_failure: bool = False) -> Iterator[CaseResult]:
    """One result per case; `expected` (from expected_results) spares running the project's
    function again, `stop_at_failure` ends at the first failing case (palace check only asks
    whether a starting file fails one)."""
    for index, case in enumerate(get_family(function).cases()):
        expected_here = call(case.run, reference) if expected is None else expected[index]
        got = call(case.run, learner, learner_file)
        check = case.check or compare
        if isinstance(got, Raised) and case.check is not None:
            problem: str | None = f"raised {got.type_name}: {got.message}"
        else:
            problem = check(expected_here, got)
        yield CaseResult(1, case.name, problem is None, problem or "")
        if stop_at_failure and problem is not None:
            return
