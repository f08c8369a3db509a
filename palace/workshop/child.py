"""The child process that runs a learner's file: `python -m palace.workshop.child ID FILE LEVELS`.

Prints one JSON object per line on stdout: `{"type": "level", ...}` when a level starts,
`{"type": "case", ...}` per case, `{"type": "curve", ...}` for level 3's learning curves,
`{"type": "error", ...}` when the file cannot be used, and `{"type": "done"}` at the end
(what the learner's code prints goes to stderr, so it cannot be mistaken for a result). The
parent (`runner.py`) starts it with a time and a memory limit; nothing here runs in the app.

The learner's function is loaded from the file, its name checked, and for levels 2 and 3
plugged into dqn in place of the real one: this process is thrown away afterwards.
"""

from __future__ import annotations

import importlib.util
import json
import os
import sys
from pathlib import Path
from typing import Any

_PROTOCOL: list[Any] = []  # the stream the parent reads (the original stdout)


def emit(obj: dict[str, Any]) -> None:
    stream = _PROTOCOL[0] if _PROTOCOL else sys.stdout
    stream.write(json.dumps(obj) + "\n")
    stream.flush()


def _own_stdout() -> None:
    """Keep stdout for the results: what the learner prints goes to stderr instead."""
    sys.stdout.flush()
    _PROTOCOL.append(os.fdopen(os.dup(1), "w", encoding="utf-8"))
    os.dup2(2, 1)
    sys.stdout = sys.stderr


def load_learner(path: Path, name: str) -> Any:
    spec = importlib.util.spec_from_file_location(f"workshop_learner_{os.getpid()}", path)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot load {path}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    fn = getattr(module, name, None)
    if not callable(fn):
        raise LookupError(f"{path.name} defines no function {name!r}")
    return fn


def main(argv: list[str]) -> int:
    _own_stdout()
    if argv[:1] == ["--wait"]:
        # A warm spare (runner.warm_up): import the heavy parts now, then wait for one job
        # on stdin, so the check itself starts with torch already loaded.
        import torch  # noqa: F401

        import palace.workshop.families.agent  # noqa: F401
        import palace.workshop.probes  # noqa: F401
        from palace.workshop.families import known_functions

        known_functions()
        line = sys.stdin.readline()
        if not line.strip():
            return 0  # the parent went away
        job = json.loads(line)
        argv = [str(job["exercise"]), str(job["file"]), str(job["levels"])]
    exercise_id, file_name, levels_text = argv[:3]
    levels = [int(n) for n in levels_text.split(",") if n]
    from palace.workshop.level1 import run_level1, where_raised
    from palace.workshop.model import LEVEL_NAMES, find_exercise

    exercise = find_exercise(exercise_id)
    path = Path(file_name)
    import torch

    torch.set_num_threads(1)
    from palace.workshop.families import get_family, real_function

    family = get_family(exercise.function)
    reference = real_function(exercise.function)  # before anything is plugged in
    if file_name == "-":  # the healthy run: nothing replaced, level 3 only (its curve)
        from palace.workshop.cartpole import run_level3

        for result in run_level3(emit, None):
            emit(result.to_json())
        emit({"type": "done"})
        return 0
    try:
        learner = load_learner(path, exercise.name)
    except SyntaxError as exc:
        emit({"type": "error", "message": f"{path.name}:{exc.lineno}: syntax error: {exc.msg}"})
        return 0
    except LookupError as exc:  # the file defines no function of that name
        emit({"type": "error", "message": str(exc)})
        return 0
    except Exception as exc:  # noqa: BLE001 - the learner's module may raise anything
        first = (str(exc).splitlines() or [""])[0]
        emit({"type": "error", "message": f"{path.name}: loading it raised {type(exc).__name__}: "
              f"{first}{where_raised(exc, str(path))}"})
        return 0
    for level in levels:
        emit({"type": "level", "level": level, "name": LEVEL_NAMES[level]})
        if level == 1:
            results = run_level1(exercise.function, reference, learner, str(path))
        elif level == 2:
            from palace.workshop import probes

            probes._LEARNER[0] = str(path)
            if family.plug is None:
                continue
            family.plug(learner)
            results = probes.run_level2(family.probe_overrides, family.extra_probes,
                                        workers=min(2, len(os.sched_getaffinity(0))))
        else:
            from palace.workshop.cartpole import run_level3

            if family.plug is None:
                continue
            family.plug(learner)
            results = run_level3(emit, str(path))
        failed = False
        for result in results:
            emit(result.to_json())
            failed |= not result.ok
        if failed:
            break  # a later level would fail for the same reason, only slower
    emit({"type": "done"})
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
