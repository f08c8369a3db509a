"""`palace workshop`: write and repair the DQN's own functions, rustlings-style.

    palace workshop list                  every exercise with its status (new, failing, passing)
    palace workshop show ID               what to do, and the path of your file (created once)
    palace workshop open ID               the path; opens $EDITOR when it is set
    palace workshop check [ID] [--level N]  run the checks (the next unfinished one by default)
    palace workshop watch [ID]            re-check on every save of the file
    palace workshop hint ID [--all]       the next hint (or all of them)
    palace workshop diff ID               your file against the starting file
    palace workshop reset ID              back to the starting file (yours kept as ID.py.bak)
    palace workshop solution ID [--give-up]  the project's own code, after a pass
    palace workshop stop-server           stop the check server (see below)

A one-shot `check` asks the Workshop's check server (palace/workshop/server.py) when one runs
in this PALACE_HOME, so it answers as fast as the Workshop screen; when none does, it checks
in a child of its own as before and starts one for the next check (`--no-server`, or
$PALACE_WORKSHOP_SERVER_IDLE=0: neither). docs/WORKSHOP.md says what runs, where, how long.
"""

from __future__ import annotations

import argparse
import os
import shlex
import subprocess
import sys

from palace.errors import PalaceError

HELP = "write and repair the DQN yourself: exercises checked by tests, probes and CartPole"
ACTIONS = ("list", "show", "open", "check", "watch", "hint", "diff", "reset", "solution",
           "stop-server")
GIVE_UP_AFTER = 3  # failed checks before `solution --give-up` is allowed
MARK = {True: "✓", False: "✗"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("action", choices=ACTIONS, nargs="?", default="list",
                        help="what to do (default: list)")
    parser.add_argument("exercise", nargs="?", metavar="ID",
                        help="an exercise id (or its number in the list)")
    parser.add_argument("--level", type=int, action="append", choices=(1, 2, 3), metavar="N",
                        help="check only this level (1 behaviour, 2 probes, 3 CartPole); repeatable")
    parser.add_argument("--all", action="store_true", help="hint: show every hint")
    parser.add_argument("--give-up", action="store_true",
                        help=f"solution: show it without a pass (after {GIVE_UP_AFTER} failed checks)")
    parser.add_argument("--no-server", action="store_true",
                        help="check: neither ask nor start the check server (as "
                             "$PALACE_WORKSHOP_SERVER_IDLE=0 does)")


def run(args: argparse.Namespace) -> int:
    if args.action == "stop-server":
        return _stop_server()
    plan = None
    if args.action == "check":
        from palace.workshop.client import Plan

        plan = Plan(no_server=args.no_server)  # connected to a running server, if one answers
    try:
        return _run(args, plan)
    finally:
        if plan is not None:
            plan.close()


def _run(args: argparse.Namespace, plan) -> int:
    from palace.workshop.model import find_exercise, load_exercises

    if args.action == "watch" or (args.action == "check" and plan.sock is None):
        from palace.workshop.runner import warm_up

        warm_up(light=True)  # the check's process loads torch while this one finds the exercise
    exercises = load_exercises()
    if args.action == "list":
        return _list(exercises)
    if args.exercise is None and args.action not in ("check", "watch"):
        raise PalaceError(f"workshop {args.action}: give an exercise id (palace workshop list)")
    exercise = _next_unfinished(exercises) if args.exercise is None else find_exercise(args.exercise, exercises)
    if exercise is None:
        print("Every exercise passes. Well done.")
        return 0
    if args.action == "check":
        return _check(exercise, args.level, plan)
    if args.action == "watch":
        return _watch(exercise, args.level)
    return {"show": _show, "open": _open, "hint": lambda e: _hint(e, args.all),
            "diff": _diff, "reset": _reset,
            "solution": lambda e: _solution(e, args.give_up)}[args.action](exercise)


def _list(exercises: list) -> int:
    from palace.workshop.progress import load_progress, status

    progress = load_progress()
    print(f"{'#':>2}  {'id':<22} {'room':<16} {'kind':<7} {'status':<8} title")
    for number, exercise in enumerate(exercises, 1):
        print(f"{number:>2}  {exercise.id:<22} {exercise.room:<16} {exercise.kind:<7} "
              f"{status(progress, exercise.id):<8} {exercise.title}")
    passing = sum(status(progress, e.id) == "passing" for e in exercises)
    print(f"\n{passing} of {len(exercises)} passing. `palace workshop show ID` to start one.")
    return 0


def _next_unfinished(exercises: list):
    from palace.workshop.progress import load_progress, status

    progress = load_progress()
    return next((e for e in exercises if status(progress, e.id) != "passing"), None)


def _show(exercise) -> int:
    from palace.workshop.files import ensure_file
    from palace.workshop.model import LEVEL_NAMES
    from palace.workshop.progress import load_progress, status

    path = ensure_file(exercise)
    levels = ", ".join(f"{n} {LEVEL_NAMES[n]}" for n in exercise.levels)
    print(f"{exercise.id} ({exercise.kind}): {exercise.title}")
    print(f"room {exercise.room}, card {exercise.card}; stands for {exercise.function}")
    print(f"\n{exercise.task}\n")
    print(f"levels: {levels}; status: {status(load_progress(), exercise.id)}")
    print(f"your file: {path}")
    print(f"then: palace workshop check {exercise.id}  (or watch {exercise.id} to re-check on save)")
    return 0


def _open(exercise) -> int:
    from palace.workshop.files import ensure_file

    path = ensure_file(exercise)
    print(path)
    editor = os.environ.get("VISUAL") or os.environ.get("EDITOR")
    if editor:
        return subprocess.call([*shlex.split(editor), str(path)])
    return 0


def print_event(event: dict) -> None:
    kind = event.get("type")
    if kind == "level":
        print(f"level {event['level']}: {event['name']}", flush=True)
    elif kind == "case":
        line = f"  {MARK[bool(event['ok'])]} {event['name']}"
        if not event["ok"]:
            line += f"\n      {event['message']}"
        print(line, flush=True)
    elif kind == "progress":
        print(f"    step {event['step']:>6,} of {event['of']:,}: greedy return {event['return']:.1f} "
              f"({event['seconds']:.0f} s)", flush=True)
    elif kind == "error":
        print(f"  ✗ {event['message']}", flush=True)


def check_once(exercise, levels, keep_warm: bool = False, plan=None) -> bool:
    """One check, printed as it runs: by the check server when `plan` has one that answers,
    else in a child of this process (and then `plan` starts the server for the next check)."""
    from palace.workshop.files import ensure_file
    from palace.workshop.progress import record_check

    path = ensure_file(exercise)
    print(f"checking {exercise.id}: {path}", flush=True)
    report = plan.check(exercise.id, levels, print_event) if plan is not None else None
    if report is None:
        from palace.workshop.runner import run_check

        report = run_check(exercise, path, levels, on_event=print_event, keep_warm=keep_warm)
        if plan is not None:
            plan.start()
    whole = levels is None or set(exercise.levels) <= set(levels)
    failures = report.failures()
    if report.passed:
        print(f"passed ({report.seconds:.1f} s)." + ("" if whole else " (some levels only)"))
    else:
        first = failures[0] if failures else None
        print(f"not yet ({report.seconds:.1f} s). "
              + (f"First failing case: {first['name']}: {first['message']}" if first else (report.error or ""))
              + f"\nA hint: palace workshop hint {exercise.id}")
    print(timing_line(report))
    if whole:
        record_check(exercise.id, report.passed, report.levels_passed())
    if report.curves:
        _show_curves(exercise, report.curves[0])
    return report.passed


def timing_line(report) -> str:
    """'time: 0.1 s to start (a spare, already started) · level 1 0.05 s · level 2 2.1 s'."""
    parts = []
    if report.startup_seconds is not None:
        how = ("a spare, already started" if getattr(report, "warm", False)
               else "a fresh process: it loads torch")
        parts.append(f"{report.startup_seconds:.1f} s to start ({how})")
    parts += [f"level {level} {seconds:.1f} s" if seconds >= 1 else f"level {level} {seconds:.2f} s"
              for level, seconds in report.level_seconds.items()]
    cpu = getattr(report, "cpu_seconds", None)
    if cpu is not None:
        parts.append(f"{cpu:.1f} s of CPU")
    return "time: " + (" · ".join(parts) if parts else f"{report.seconds:.1f} s in all")


def _show_curves(exercise, yours: dict) -> None:
    """Level 3: yours beside the healthy curve (trained once, then cached), as text and a PNG."""
    from palace.workshop.curves import curve_lines, healthy_curve, save_png
    from palace.workshop.files import exercises_dir

    print("the healthy curve (the project's own code; trained once, then kept):", flush=True)
    healthy = healthy_curve(exercise, on_event=print_event)
    for label, curve in (("healthy", healthy), ("yours", yours)):
        if curve:
            x, y = curve_lines(curve)
            points = "  ".join(f"{int(step):,}: {value:.0f}" for step, value in zip(x, y, strict=True))
            print(f"  {label:<8} greedy return by step  {points}")
    png = save_png(exercises_dir() / f"{exercise.id}-cartpole.png", yours, healthy,
                   f"{exercise.id}: CartPole, yours and the healthy code")
    print(f"  curves: {png}")


def _check(exercise, levels, plan=None) -> int:
    _levels = _valid_levels(exercise, levels)
    return 0 if check_once(exercise, _levels, plan=plan) else 1


def _stop_server() -> int:
    from palace.workshop.client import Refused, server_dir, stop_server

    try:
        folder = server_dir()
        pid = stop_server(folder)
    except Refused as exc:
        raise PalaceError(str(exc)) from None
    print(f"stopped the Workshop check server (pid {pid})" if pid is not None
          else "no Workshop check server is running")
    return 0


def _valid_levels(exercise, levels):
    if not levels:
        return None
    missing = [n for n in levels if n not in exercise.levels]
    if missing:
        raise PalaceError(f"{exercise.id} has no level {missing[0]} (its levels: "
                          f"{', '.join(map(str, exercise.levels))})")
    return sorted(set(levels))


def _watch(exercise, levels) -> int:
    import watchfiles

    from palace.workshop.files import ensure_file

    levels = _valid_levels(exercise, levels)
    path = ensure_file(exercise)
    check_once(exercise, levels, keep_warm=True)
    print(f"\nwatching {path}: save it to check again (Ctrl-C stops)", flush=True)
    for _changes in watchfiles.watch(path.parent, watch_filter=lambda _c, p: p == str(path),
                                     rust_timeout=0, yield_on_timeout=False):
        print(flush=True)
        check_once(exercise, levels, keep_warm=True)
    return 0


def _hint(exercise, show_all: bool) -> int:
    from palace.workshop.progress import next_hint

    if show_all:
        for number, hint in enumerate(exercise.hints, 1):
            print(f"hint {number} of {len(exercise.hints)}: {hint}")
        return 0
    number = next_hint(exercise.id, len(exercise.hints))
    print(f"hint {number} of {len(exercise.hints)}: {exercise.hints[number - 1]}")
    return 0


def _diff(exercise) -> int:
    from palace.workshop.files import diff_against_start

    text = diff_against_start(exercise)
    print(text if text else "your file is the starting file")
    return 0


def _reset(exercise) -> int:
    from palace.workshop.files import reset_file
    from palace.workshop.progress import mark_reset

    path, backup = reset_file(exercise)
    mark_reset(exercise.id)
    print(f"{path}: back to the starting file" + (f" (yours is in {backup})" if backup else ""))
    return 0


def _solution(exercise, give_up: bool) -> int:
    from palace.workshop.progress import ever_passed, load_progress
    from palace.workshop.source import reference_code

    progress = load_progress()
    failures = int(progress.get(exercise.id, {}).get("failures", 0))
    if not ever_passed(progress, exercise.id):
        if not give_up:
            raise PalaceError(f"{exercise.id}: the solution opens after a pass (or, after "
                              f"{GIVE_UP_AFTER} failed checks, with --give-up)")
        if failures < GIVE_UP_AFTER:
            raise PalaceError(f"{exercise.id}: {failures} failed check(s) so far; --give-up opens "
                              f"the solution after {GIVE_UP_AFTER}")
    if exercise.bug is not None:
        print(f"# the bug: {exercise.bug.what}\n")
    sys.stdout.write(reference_code(exercise))
    return 0
