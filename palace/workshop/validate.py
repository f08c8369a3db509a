"""What `palace check` asks of the Workshop, and the trusted in-process runner it uses.

For every exercise: its fields (model.py), its room and card exist and agree, its function is
the project's own and has a family, the starting file and the reference can be made from the
live source (a repair's `find` text is still there, once) and compile; then level 1 runs: the
reference must pass every case and the starting file must fail at least one (a repair on its
bug: its starting file differs from the reference only by the bug).

`run_trusted` runs code made from the project's own source (the reference, the starting file)
in this process, plugging it in and undoing the plug afterwards. A learner's file never goes
through it: that is `runner.run_check`, in a child process. A repair's `replace` text is code,
so level 1 runs only for the palace's own content folder: another folder checked with
`palace check --content DIR` gets every static check and runs nothing of its own.
"""

from __future__ import annotations

import contextlib
import types
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from palace.content import Issue, Palace
from palace.workshop.model import Exercise, parse_workshop


def load_code(exercise: Exercise, text: str) -> Callable[..., Any]:
    """The function defined by an exercise text made from project source (never a learner's)."""
    module = types.ModuleType(f"workshop_trusted_{exercise.id.replace('-', '_')}")
    exec(compile(text, f"<{exercise.id}>", "exec"), module.__dict__)  # noqa: S102 - project code
    return getattr(module, exercise.name)


@contextlib.contextmanager
def plugged(exercise: Exercise, fn: Callable[..., Any]) -> Iterator[None]:
    from palace.workshop.families import get_family

    family = get_family(exercise.function)
    undo = family.plug(fn) if family.plug is not None else None
    try:
        yield
    finally:
        if undo is not None:
            undo()


def run_trusted(exercise: Exercise, text: str, level: int, *, expected: list[Any] | None = None,
                stop_at_failure: bool = False) -> list[Any]:
    """CaseResults of one level for a text made from project source, in this process (level 1
    may be given the real function's `expected` results and stop at the first failure)."""
    from palace.workshop.families import get_family, real_function
    from palace.workshop.level1 import run_level1

    fn = load_code(exercise, text)
    if level == 1:
        return list(run_level1(exercise.function, real_function(exercise.function), fn,
                               expected=expected, stop_at_failure=stop_at_failure))
    family = get_family(exercise.function)
    with plugged(exercise, fn):
        if level == 2:
            from palace.workshop.probes import run_level2

            return list(run_level2(family.probe_overrides, family.extra_probes))
        from palace.workshop.cartpole import run_level3

        return list(run_level3(lambda event: None, f"<{exercise.id}>"))


def check_workshop(root: Path, palace: Palace | None, issues: list[Issue],
                   run_levels: bool = True) -> int:
    """Add every workshop problem under content `root` to `issues`; returns the exercise count."""
    from palace.workshop.families import known_functions
    from palace.workshop.source import check_source, reference_code, start_code

    if not any((root / "workshop").glob("*.toml")):
        return 0  # a palace without exercises (a fixture): nothing to check
    from palace.content import content_root

    # A repair's `replace` text is code: run the levels only for the palace's own content, never
    # for a folder given with `palace check --content` (its exercises get the static checks).
    try:
        own = root.resolve() == content_root().resolve()
    except Exception:  # noqa: BLE001 - no content of our own found: treat the folder as foreign
        own = False
    run_levels = run_levels and own
    from palace.workshop.families import real_function
    from palace.workshop.level1 import expected_results

    exercises = parse_workshop(root / "workshop", issues)
    expected: dict[str, list[Any]] = {}  # function → the real function's result per case
    references: dict[str, list[Any]] = {}  # function → the reference's CaseResults
    per_room: dict[str, int] = {}
    known = set(known_functions())
    for exercise in exercises:
        def bad(message: str, ex: Exercise = exercise) -> None:
            issues.append(Issue(ex.source_file, ex.line, f"exercise {ex.id}: {message}"))

        if palace is not None:
            try:
                room = palace.room(exercise.room)
            except KeyError:
                bad(f"room {exercise.room!r} does not exist")
                room = None
            try:
                card = palace.card(exercise.card)
            except KeyError:
                bad(f"card {exercise.card!r} does not exist")
                card = None
            if room is not None and card is not None and card.room_id != room.id:
                bad(f"card {exercise.card!r} is in room {card.room_id!r}, not {exercise.room!r}")
        per_room[exercise.room] = per_room.get(exercise.room, 0) + 1
        if exercise.function not in known:
            bad(f"function {exercise.function!r} has no workshop family (palace/workshop/families/)")
            continue
        problems = check_source(exercise)
        for problem in problems:
            bad(problem)
        if problems or not run_levels:
            continue
        try:
            # The real function runs once per function, the reference once per function (its
            # code is the same for every exercise of it), each starting file until it fails.
            if exercise.function not in expected:
                expected[exercise.function] = expected_results(
                    exercise.function, real_function(exercise.function))
                references[exercise.function] = run_trusted(
                    exercise, reference_code(exercise), 1, expected=expected[exercise.function])
            reference = references[exercise.function]
            start = run_trusted(exercise, start_code(exercise), 1,
                                expected=expected[exercise.function], stop_at_failure=True)
        except Exception as exc:  # noqa: BLE001 - report, never crash the whole check
            bad(f"level 1 could not run: {type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}")
            continue
        for result in reference:
            if not result.ok:
                bad(f"the reference fails level 1 ({result.name}: {result.message})")
        if all(result.ok for result in start):
            bad("the starting file passes level 1: the bug is not caught")
    if palace is not None:
        for room in palace.rooms:
            if per_room.get(room.id, 0) < 3:
                issues.append(Issue(str(root / "workshop"), 1,
                                    f"room {room.id!r} has {per_room.get(room.id, 0)} workshop "
                                    "exercises; at least 3 per room"))
    return len(exercises)
