"""The child process that runs a learner's file: `python -m palace.workshop.child ID FILE LEVELS`.

Prints one JSON object per line on stdout: `{"type": "level", ...}` when a level starts,
`{"type": "case", ...}` per case, `{"type": "curve", ...}` for level 3's learning curves,
`{"type": "error", ...}` when the file cannot be used, and `{"type": "done"}` at the end
(what the learner's code prints goes to stderr, so it cannot be mistaken for a result). The
parent (`runner.py`) starts it with a time and a memory limit; nothing here runs in the app.

The learner's function is loaded from the file, its name checked, and for levels 2 and 3
plugged into dqn in place of the real one: this process is thrown away afterwards.

With `--wait` (a spare, runner.warm_up) it first does all the work that needs no learner code
(`prepare`): imports torch, gymnasium, dqn and the checks, and trains the project's own agent
for a few steps on a probe, so torch's lazy imports (torch._dynamo, imported by the first
optimizer: as long as torch itself) and first-call costs are paid before the learner waits;
then it reads ONE job from stdin and runs it as a fresh child would. Either way a thread ends
the process when its parent is gone (`_orphan_watch`), so a check never outlives the app.
"""

from __future__ import annotations

import importlib.util
import json
import os
import signal
import sys
import threading
import time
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


def _orphan_watch(parent: int) -> None:
    """End this process and its forked probe workers (its process group: the runner made it
    a session leader) once the process that started it is gone: its time limit went with it.
    The temp folder the runner made for it goes too (named now, before any learner code runs,
    and only if it is one: `palace-workshop-*` in the temp folder, holding PALACE_HOME)."""
    import shutil
    import tempfile

    home = os.environ.get("PALACE_HOME", "")
    workdir = os.path.dirname(os.path.realpath(home)) if home else ""
    if not (workdir and os.path.basename(workdir).startswith("palace-workshop-")
            and os.path.dirname(workdir) == os.path.realpath(tempfile.gettempdir())):
        workdir = ""

    def end() -> None:
        if workdir:
            shutil.rmtree(workdir, ignore_errors=True)
        if os.getpgrp() == os.getpid():
            os.killpg(os.getpid(), signal.SIGKILL)
        os._exit(3)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        end()
    _ORPHANED.append(end)
    threading.Thread(target=watch, name="orphan-watch", daemon=True).start()


_ORPHANED: list[Any] = []  # what ends this process once its parent is gone (_orphan_watch)


def prepare(train: bool = True) -> None:
    """Everything a check needs that runs no learner code: imports, the exercises, and (with
    `train`) a few training steps of the project's own agent (torch's lazy imports and first
    calls). The random states are put back as a fresh process has them, so a check in a spare
    draws what it would draw in a fresh child."""
    import random

    import numpy as np
    import torch

    torch.set_num_threads(1)
    seed, np_state, py_state = torch.initial_seed(), np.random.get_state(), random.getstate()
    from palace.workshop import probes
    from palace.workshop.families import known_functions
    from palace.workshop.level1 import run_level1  # noqa: F401
    from palace.workshop.model import load_exercises

    known_functions()
    load_exercises()
    if train:
        probes.train_probe(probes.PROBES[-1], steps=48)  # 40 steps before learning starts, 8 updates
    torch.manual_seed(seed)
    np.random.set_state(np_state)
    random.setstate(py_state)


def main(argv: list[str]) -> int:
    _own_stdout()
    _orphan_watch(os.getppid())
    if argv[:1] == ["--wait"]:
        # A warm spare (runner.warm_up): prepare now, then wait for one job on stdin.
        prepare(train="--light" not in argv)
        emit({"type": "ready"})
        line = sys.stdin.readline()
        if not line.strip():  # the parent went away (it sends a job, or kills a spare)
            _ORPHANED[0]()
        job = json.loads(line)
        argv = [str(job["exercise"]), str(job["file"]), str(job["levels"])]
    exercise_id, file_name, levels_text = argv[:3]
    cpu_at_start = _cpu_seconds()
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
        emit({"type": "done", "cpu": round(_cpu_seconds() - cpu_at_start, 2)})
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
    emit({"type": "done", "cpu": round(_cpu_seconds() - cpu_at_start, 2)})
    return 0


def _cpu_seconds() -> float:
    """CPU seconds of this process and of its ended children (the forked probe workers)."""
    import resource

    own, ended = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + ended.ru_utime + ended.ru_stime


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
