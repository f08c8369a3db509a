"""Runs a check in a child process with a time and a memory limit, and streams its results.

    report = run_check(exercise, path, levels=(1, 2), on_event=print_it)

The learner's file is the learner's own code, run on request, and only in the child
(`python -m palace.workshop.child`): an infinite loop, a crash or a huge allocation ends that
check with a clear message and this process keeps running. The child starts in a fresh temp
folder, with PALACE_HOME pointing at another temp folder (so the palace's data is not where
it looks), a limit on its address space and on its CPU time, both set before it runs anything.

The screen and `watch` keep a spare child waiting (`warm_up`): it has imported torch, gymnasium,
dqn and the checks and trained a few steps of the project's own code (so torch's lazy imports
are done), and waits on its stdin for ONE job; it runs that check and exits, and the next spare
is started in the background. No learner code runs twice in one process, and none before the
limits are set. A spare that dies while it waits is replaced (`_watch_spare`); every child still
running when this process exits is killed with its process group and its temp folder removed
(`shutdown`, run before the interpreter joins its threads), and a child whose parent is gone
exits by itself (child.py).
"""

from __future__ import annotations

import atexit
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from palace.workshop.model import Exercise

MEMORY_LIMIT = 6 << 30  # bytes of address space: torch alone maps ~2 GiB
TIME_LIMITS = {1: 90.0, 2: 150.0, 3: 400.0}  # seconds per level, generous for a busy machine
# CPU seconds a child may use in all (each forked probe worker counts its own): a backstop for a
# child whose parent was killed before its wall-clock timer could stop it.
CPU_LIMIT = int(sum(TIME_LIMITS.values())) + 60
SPARE_RETRIES = 3  # a spare that dies while it waits is replaced at most this many times in a row


@dataclass
class CheckReport:
    exercise_id: str
    levels: tuple[int, ...]
    cases: list[dict[str, Any]] = field(default_factory=list)
    curves: list[dict[str, Any]] = field(default_factory=list)
    levels_started: list[int] = field(default_factory=list)
    error: str | None = None
    seconds: float = 0.0
    startup_seconds: float | None = None  # from the start to the first level (the child's imports)
    level_seconds: dict[int, float] = field(default_factory=dict)  # wall time of each level run
    warm: bool = False  # run by a prepared spare (torch already loaded), not a fresh child
    cpu_seconds: float | None = None  # the check's CPU time in the child (its workers included)

    @property
    def passed(self) -> bool:
        return (self.error is None and bool(self.cases) and all(c["ok"] for c in self.cases)
                and set(self.levels) <= set(self.levels_started))

    def level_passed(self, level: int) -> bool:
        cases = [c for c in self.cases if c["level"] == level]
        return self.error is None and bool(cases) and all(c["ok"] for c in cases)

    def levels_passed(self) -> list[int]:
        return [n for n in self.levels if self.level_passed(n)]

    def failures(self) -> list[dict[str, Any]]:
        return [c for c in self.cases if not c["ok"]]


def _limits() -> None:  # runs in the child between fork and exec
    import resource

    os.setsid()
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
    resource.setrlimit(resource.RLIMIT_CPU, (CPU_LIMIT, CPU_LIMIT))


class _Child:
    """One started child: its process, temp folder and stderr file."""

    def __init__(self, args: list[str]) -> None:
        self.workdir = tempfile.mkdtemp(prefix="palace-workshop-")
        os.mkdir(os.path.join(self.workdir, "home"))
        env = {k: v for k, v in os.environ.items() if not k.startswith("PALACE_")}
        env.update(PALACE_HOME=os.path.join(self.workdir, "home"), PYTHONDONTWRITEBYTECODE="1",
                   OMP_NUM_THREADS="1", PYTHONUNBUFFERED="1", PYTHONPATH=_project_root())
        self.stderr = tempfile.TemporaryFile(mode="w+", dir=self.workdir)
        self.process = subprocess.Popen(
            [sys.executable, "-m", "palace.workshop.child", *args], cwd=self.workdir, env=env,
            stdout=subprocess.PIPE, stderr=self.stderr, stdin=subprocess.PIPE, text=True,
            preexec_fn=_limits)
        self.taken = False  # a spare handed a job (or a child started for one)
        self.spare = args[:1] == ["--wait"]
        self.ready = threading.Event()  # a spare: its "ready" line was read (or it ended)
        with _live_lock:
            _live.add(self)

    def kill(self) -> None:
        try:
            os.killpg(self.process.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass

    def close(self) -> None:
        if self.process.poll() is None:
            self.kill()
            self.process.wait()
        for stream in (self.process.stdin, self.process.stdout):
            if stream is not None:
                try:
                    stream.close()
                except OSError:
                    pass
        self.stderr.close()
        shutil.rmtree(self.workdir, ignore_errors=True)
        with _live_lock:
            _live.discard(self)


_live: set[_Child] = set()  # every child started and not closed yet
_live_lock = threading.Lock()
_spare: list[_Child] = []  # at most one warm child, waiting for a job
_spare_lock = threading.Lock()
_state = {"closing": False, "deaths": 0}  # deaths: spares that died waiting, in a row


def warm_up(light: bool = False) -> None:
    """Start a spare child that loads torch now, so the next check starts at once (the screen
    and `watch` keep one ready; it is killed when this process exits, and exits by itself if
    this process is killed). A `light` one only imports (a one-shot `palace workshop check`
    starts it first thing, for the check it is about to ask for): no lazy imports, no steps."""
    with _spare_lock:
        if _state["closing"] or (_spare and _spare[0].process.poll() is None):
            return
        for child in _spare:
            child.close()
        child = _Child(["--wait", "--light"] if light else ["--wait"])
        _spare[:] = [child]
    threading.Thread(target=_watch_spare, args=(child,), name="workshop-spare", daemon=True).start()


def _watch_spare(child: _Child) -> None:
    """Reap the spare when it ends; if it died while still waiting (killed, out of memory),
    start another, SPARE_RETRIES times in a row at most."""
    assert child.process.stdout is not None
    try:
        child.process.stdout.readline()  # {"type": "ready"}, or "" when it ended before
    except (OSError, ValueError):
        pass
    child.ready.set()
    child.process.wait()
    with _spare_lock:
        waiting = bool(_spare) and _spare[0] is child
        if waiting:
            _spare.clear()
    if not waiting:
        return  # it was taken for a check (run_check closes it), or replaced
    child.close()
    _state["deaths"] += 1
    if _state["deaths"] <= SPARE_RETRIES:
        warm_up()


def _take_spare() -> _Child | None:
    with _spare_lock:
        child = _spare.pop() if _spare else None
        if child is not None:
            child.taken = True
    if child is not None and child.process.poll() is not None:
        child.close()
        return None
    return child


def spare_pid() -> int | None:
    """The process id of the spare waiting now, if any (for tests and the bench)."""
    with _spare_lock:
        return _spare[0].process.pid if _spare else None


def spare_ready(timeout: float) -> bool:
    """Wait until the spare has prepared (imports done, a few steps trained); False if there
    is none, it died, or it is not ready within `timeout` seconds."""
    with _spare_lock:
        child = _spare[0] if _spare else None
    return child is not None and child.ready.wait(timeout) and child.process.poll() is None


def shutdown() -> None:
    """Kill every child still running (the spare, a check in progress) and remove its folder.

    Runs when this process exits, before Python joins its threads, so a check running in a
    thread (the screen's worker) ends at once instead of at its time limit."""
    with _spare_lock:
        _state["closing"] = True
        _spare.clear()
    with _live_lock:
        children = list(_live)
    for child in children:
        child.kill()
    for child in children:
        if not child.taken:  # a check's own child is closed by its run_check, now it has ended
            child.close()


def _register_shutdown() -> None:
    import concurrent.futures.thread  # noqa: F401 - its exit hook (joining the pool) first, so ours runs before it
    # threading's exit hooks run before the interpreter joins non-daemon threads (a Textual
    # thread worker waiting in run_check), atexit's after; both are idempotent.
    hook = getattr(threading, "_register_atexit", None)
    if hook is not None:
        try:
            hook(shutdown)
        except RuntimeError:  # the interpreter is already shutting down
            pass
    atexit.register(shutdown)


_register_shutdown()


def run_check(exercise: Exercise, path: Path | str, levels: Sequence[int] | None = None,
              on_event: Callable[[dict[str, Any]], None] | None = None,
              timeout: float | None = None, keep_warm: bool = False) -> CheckReport:
    """Check the file at `path` (a learner's file, or '-' for the healthy CartPole run).

    With `keep_warm`, a spare child is started afterwards for the next check (warm_up).
    """
    levels = tuple(exercise.levels if levels is None else levels)
    report = CheckReport(exercise.id, levels)
    limit = timeout if timeout is not None else sum(TIME_LIMITS[n] for n in levels)
    file_arg = str(path) if str(path) == "-" else str(Path(path).resolve())
    level_arg = ",".join(str(n) for n in levels)
    started = time.perf_counter()
    child = _take_spare()
    if child is not None:
        assert child.process.stdin is not None
        try:
            child.process.stdin.write(json.dumps({"exercise": exercise.id, "file": file_arg,
                                                  "levels": level_arg}) + "\n")
            child.process.stdin.close()
        except OSError:
            child.close()
            child = None
        else:
            _state["deaths"] = 0
            report.warm = True
    if child is None:
        child = _Child([exercise.id, file_arg, level_arg])
        child.taken = True
        assert child.process.stdin is not None
        child.process.stdin.close()  # nothing to read: input() in the learner's code ends at once
    timed_out = threading.Event()

    def kill() -> None:
        timed_out.set()
        child.kill()

    timer = threading.Timer(limit, kill)
    timer.start()
    done = False
    current: list[Any] = []  # (level, when it started) of the level running now

    def end_level(now: float) -> None:
        if current:
            level, since = current.pop()
            report.level_seconds[level] = round(now - since, 2)
    try:
        assert child.process.stdout is not None
        if child.spare:
            child.ready.wait()  # its first line is _watch_spare's to read (the timer runs)
        for line in child.process.stdout:
            try:
                event = json.loads(line)
            except json.JSONDecodeError:
                continue
            if not isinstance(event, dict) or "type" not in event:
                continue
            kind = event["type"]
            now = time.perf_counter()
            if kind == "case":
                report.cases.append(event)
            elif kind == "level":
                end_level(now)
                if report.startup_seconds is None:
                    report.startup_seconds = round(now - started, 2)
                report.levels_started.append(int(event["level"]))
                current.append((int(event["level"]), now))
            elif kind == "curve":
                report.curves.append(event)
            elif kind == "error":
                report.error = str(event.get("message", "the check failed"))
            elif kind == "done":
                end_level(now)
                done = True
                if isinstance(event.get("cpu"), (int, float)):
                    report.cpu_seconds = float(event["cpu"])
            if on_event is not None:
                on_event(event)
            if done:
                # Nothing more to come: end it now rather than wait for torch's teardown (16 s
                # of a 54 s check under load, measured), which the learner would wait for.
                child.kill()
                break
        child.process.wait()
        if report.error is None and not done:
            report.error = _why_stopped(child.process.returncode, timed_out.is_set(), limit, child.stderr)
            if on_event is not None:
                on_event({"type": "error", "message": report.error})
    finally:
        timer.cancel()
        child.close()
        report.seconds = time.perf_counter() - started
    if keep_warm:
        warm_up()
    return report


def _why_stopped(code: int | None, timed_out: bool, limit: float, stderr: Any) -> str:
    if timed_out:
        return f"the check was stopped after {limit:.0f} s (an endless loop, or far too slow)"
    stderr.seek(0)
    tail = [line.strip() for line in stderr.read().splitlines() if line.strip()]
    last = tail[-1] if tail else ""
    if "MemoryError" in last or (code is not None and code < 0 and code == -signal.SIGKILL):
        return f"the check ran out of memory (limit {MEMORY_LIMIT >> 30} GiB) or was killed"
    if code is not None and code < 0:
        return f"the check crashed (signal {-code})"
    return f"the check stopped early (exit {code}){': ' + last[:200] if last else ''}"


def _project_root() -> str:
    """The folder holding the `palace` and `dqn` packages, for the child's import path."""
    import palace

    return str(Path(palace.__file__).resolve().parent.parent)
