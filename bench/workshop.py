"""How long the learner waits for a Workshop check, and that every level fails on the starting file.

For every exercise (or those named), checks the starting file and the reference (the project's
own code) through the real runner, as the learner's checks run, and prints each check's wall
time, the verdict, and the first failing case of the start.

    python bench/workshop.py                       # levels 1+2 as one check per exercise
    python bench/workshop.py ss-linear --repeat 5  # five timed checks of each kind
    python bench/workshop.py --level 3             # level 3 (CartPole) of the level-3 exercises
    python bench/workshop.py --margins --seeds 0,1,2   # the probes' margins

With no --level, each exercise's levels 1 and 2 (those it declares) run as one check, the way
`palace workshop check ID` runs them, with the reference in the file, timed two ways:
- warm: what the Workshop screen and `palace workshop watch` give, a spare child started and
  prepared beforehand (runner.warm_up, waited for until ready), the check's wall time from the
  job sent to the verdict;
- cold: a one-shot `palace workshop check ID --no-server` command, its whole wall time (this
  Python's start, the command's imports, a fresh child that imports torch); `--no-cold` leaves
  it out;
- one-shot CLI, server warm: the same one-shot `palace workshop check ID`, its whole wall time,
  answered by the Workshop's check server (palace/workshop/server.py), started once for the
  run and waited for until its spare is ready before each check (and before each warm check,
  so that its spare's preparation does not share the cores with a timed check); each check is
  asserted to be the server's (its spare is used up). `--no-server` leaves it out.
Each warm check also reports its CPU seconds in the child (its probe workers included): on a
busy machine the wall time is mostly waiting for a core, and on a quiet 2-core machine the wall
time is about the CPU time or less (the probes run on two cores); an estimate, not a quiet
measurement. `--level N` times one level alone (warm). Ends with one summary line per kind (checks, min /
median / max wall time, against the issue's targets: levels 1-2 under 5 s, level 3 under 60 s)
and one line for the whole run, with the load average, since a busy machine makes every
figure larger. Exit code 1 when a reference fails or a starting file passes a level it declares.

`--margins` times nothing: for each exercise declaring level 2 it trains every probe of its
function with the reference (once per function) and with the repair's bug, in this process,
for `--steps` steps (`--extra-steps` for the three extra probes) and each of `--seeds`, and prints each probe's worst |Q − known| and, for
a probe that plays, what the agent's own games earned; then the smallest margins: how far
the worst reference value is inside the tolerance and how far each bug's failing probe is
outside it (the numbers that chose probes.STEPS).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

TARGETS = {1: 5.0, 2: 5.0, 3: 60.0, 12: 5.0}  # seconds the issue asks for (12: levels 1+2 together)


LAST_CPU: list[float] = []  # CPU seconds of the last one-shot command (its reaped children too)


def timed_cold(exercise_id: str, *extra: str) -> tuple[float, bool]:
    """Wall time of a one-shot `palace workshop check ID` (its own process), and whether it passed."""
    import resource

    def children() -> float:
        usage = resource.getrusage(resource.RUSAGE_CHILDREN)
        return usage.ru_utime + usage.ru_stime
    cpu, started = children(), time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "palace", "workshop", "check", exercise_id, *extra],
                          capture_output=True, text=True, env=os.environ)
    LAST_CPU[:] = [children() - cpu]
    return time.perf_counter() - started, done.returncode == 0


def server_ready(folder, seconds: float = 900) -> dict:
    """Wait until the check server answers with its spare ready; its status."""
    from palace.workshop import client

    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        status = client.status(folder)
        if status is not None and status["ready"]:
            return status
        time.sleep(0.2)
    raise SystemExit(f"the check server was not ready in {seconds:.0f} s")


def timed_served(folder, exercise_id: str, *extra: str) -> tuple[float, bool]:
    """A one-shot `palace workshop check ID` answered by the warm check server."""
    before = server_ready(folder)
    seconds, passed = timed_cold(exercise_id, *extra)
    after = server_ready(folder)
    if after["pid"] != before["pid"] or after["spare"] == before["spare"]:
        raise SystemExit(f"{exercise_id}: the check server did not run the check")
    return seconds, passed


def warm_check(exercise, path, levels):
    from palace.workshop import runner

    runner.warm_up()
    if not runner.spare_ready(900):
        raise SystemExit("the spare did not get ready in 900 s")
    return runner.run_check(exercise, path, levels)


def summary(name: str, seconds: list[float], target: float) -> str:
    slow = sum(t > target for t in seconds)
    return (f"summary {name}: {len(seconds)} checks, min {min(seconds):.1f} s, median "
            f"{statistics.median(seconds):.1f} s, max {max(seconds):.1f} s; {slow} over the "
            f"issue's {target:g} s")


def margins(ids: list[str], steps: int, seeds: list[int], extra_steps: int | None = None) -> int:
    import torch

    torch.set_num_threads(1)
    from palace.workshop import probes
    from palace.workshop.families import get_family
    from palace.workshop.model import find_exercise, load_exercises
    from palace.workshop.source import reference_code, start_code
    from palace.workshop.validate import load_code, plugged

    tol, play_min = probes.TOLERANCE, probes.PLAY_MIN
    chosen = [find_exercise(i) for i in ids] if ids else load_exercises()
    level2 = [e for e in chosen if 2 in e.levels]
    print(f"probes: {steps} steps ({extra_steps or probes.EXTRA_STEPS} the extra ones), seeds {seeds}, tolerance {tol}, play at least {play_min}; "
          f"load average {os.getloadavg()[0]:.1f}", flush=True)
    q_inside: list[tuple[float, str]] = []  # the reference's worst Q error: how far inside (of tol)
    play_inside: list[tuple[float, str]] = []  # the reference's play check: earned − PLAY_MIN
    bug_outside: list[tuple[float, str]] = []  # each bug's most-failing probe: how far outside
    wrong = 0
    seen: set[str] = set()
    for exercise in level2:
        family = get_family(exercise.function)
        runs = []
        if exercise.function not in seen:
            seen.add(exercise.function)
            runs.append(("reference", reference_code(exercise)))
        if exercise.kind == "repair":
            runs.append(("bug", start_code(exercise)))
        for kind, text in runs:
            for seed in seeds:
                cells, q_in_all, play_all, outside = [], [], [], []
                with plugged(exercise, load_code(exercise, text)):
                    for probe in probes.probes_for(family.extra_probes):
                        run = probes.train_probe(probe, (extra_steps or probe.steps) if probe.steps else steps,
                                                 seed, **family.probe_overrides)
                        q_in = (tol - run.worst) / tol  # > 0: within the tolerance, as a fraction of it
                        play_in = None if run.earned is None else run.earned - play_min
                        ok = q_in >= 0 and (play_in is None or play_in >= 0)
                        cells.append(f"{'ok' if ok else 'X'} {run.worst:.2f}"
                                     + (f" e{run.earned:.2f}" if run.earned is not None else ""))
                        q_in_all.append(q_in)
                        if play_in is not None:
                            play_all.append(play_in)
                        if q_in < 0:
                            outside.append((-q_in, "of the tolerance"))
                        elif play_in is not None and play_in < 0:
                            outside.append((-play_in, "reward a step below the play minimum"))
                name = exercise.function.split(":")[1] if kind == "reference" else exercise.id
                print(f"{name:<26} {kind:<9} seed {seed}: " + " | ".join(cells), flush=True)
                where = f"{name} seed {seed}"
                if kind == "reference":
                    q_inside.append((min(q_in_all), where))
                    if play_all:
                        play_inside.append((min(play_all), where))
                    wrong += min(q_in_all) < 0 or bool(play_all and min(play_all) < 0)
                elif outside:
                    value, unit = max(outside)
                    bug_outside.append((value, f"{unit}, {where}"))
                else:
                    wrong += 1
                    print(f"  the bug passed every probe: {where}", flush=True)
    if q_inside:
        low = min(q_inside)
        print(f"references: the worst Q-value is at least {low[0]:.0%} of the tolerance inside it "
              f"(tightest: {low[1]})", flush=True)
    if play_inside:
        low = min(play_inside)
        print(f"references: the play check earns at least {low[0]:.2f} a step more than {play_min} "
              f"(tightest: {low[1]})", flush=True)
    for value, where in sorted(bug_outside)[:3]:
        print(f"bugs, the tightest: {value:.2f} {where}", flush=True)
    print(f"margins: {wrong} wrong verdict(s); load average {os.getloadavg()[0]:.1f} at the end")
    return 1 if wrong else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("exercises", nargs="*", help="exercise ids (default: all)")
    parser.add_argument("--level", type=int, action="append", choices=(1, 2, 3))
    parser.add_argument("--together", action="store_true",
                        help="(the default without --level) levels 1 and 2 in one check")
    parser.add_argument("--no-cold", action="store_true", help="time only the warm checks")
    parser.add_argument("--no-server", action="store_true",
                        help="leave out the one-shot CLI answered by the check server")
    parser.add_argument("--repeat", type=int, default=1, help="timed checks of each kind per exercise")
    parser.add_argument("--margins", action="store_true", help="the probes' margins (see above)")
    parser.add_argument("--steps", type=int, default=None, help="with --margins: probe steps")
    parser.add_argument("--extra-steps", type=int, default=None,
                        help="with --margins: steps of the three extra probes (default: theirs)")
    parser.add_argument("--seeds", default="0", help="with --margins: seeds, comma-separated")
    args = parser.parse_args(argv)
    os.environ["PALACE_HOME"] = tempfile.mkdtemp(prefix="bench-workshop-")
    if args.margins:
        from palace.workshop.probes import STEPS

        return margins(args.exercises, args.steps or STEPS, [int(s) for s in args.seeds.split(",")],
                       args.extra_steps)
    together = args.together or not args.level
    levels = sorted(set(args.level or [1, 2]))
    started = time.perf_counter()

    from palace.workshop.model import find_exercise, load_exercises

    exercises = [find_exercise(i) for i in args.exercises] if args.exercises else load_exercises()
    folder = None
    if together and not args.no_server:
        from palace.workshop import client

        os.environ[client.ENV_IDLE] = "1800"
        # This times the server; whether it notices edited code is tests/test_workshop_server.py's
        # to check (a checkout edited by others while the bench runs would replace it mid-run).
        os.environ[client.ENV_FINGERPRINT] = f"bench {os.environ['PALACE_HOME']}"
        folder = client.server_dir()
        client.start_server(folder, 1800)
    try:
        return _timed(args, exercises, together, levels, started, folder)
    finally:
        if folder is not None:
            client.stop_server(folder)


def _timed(args, exercises, together, levels, started, folder) -> int:
    from palace.commands.workshop import timing_line
    from palace.workshop.files import ensure_file, write_file
    from palace.workshop.source import reference_code

    print(f"machine: {os.cpu_count()} CPU(s), load average {os.getloadavg()[0]:.1f} at the start", flush=True)
    bad = 0
    times: dict[str, list[float]] = {}
    targets: dict[str, float] = {}
    for exercise in exercises:
        runs = [(level,) for level in levels if level in exercise.levels]
        if together:
            runs = [tuple(n for n in exercise.levels if n in (1, 2))]
        for run_levels in runs:
            level = 12 if together else run_levels[0]
            shown = "1+2" if level == 12 else str(level)
            path = ensure_file(exercise)
            start_report = warm_check(exercise, path, run_levels)
            write_file(path, reference_code(exercise))
            for _ in range(max(1, args.repeat)):
                if folder is not None:
                    server_ready(folder)
                ref_report = warm_check(exercise, path, run_levels)
                times.setdefault(f"level {shown} warm", []).append(ref_report.seconds)
                targets[f"level {shown} warm"] = TARGETS[level]
                if ref_report.cpu_seconds is not None:  # an estimate for a quiet machine (see above)
                    times.setdefault(f"level {shown} warm, CPU seconds", []).append(ref_report.cpu_seconds)
                    targets[f"level {shown} warm, CPU seconds"] = TARGETS[level]
                first = (start_report.failures()[0]["message"] if start_report.failures()
                         else (start_report.error or ""))
                ok = ref_report.passed and not start_report.passed
                bad += not ok
                print(f"{exercise.id:<22} level {shown}: reference {'pass' if ref_report.passed else 'FAIL'} "
                      f"{ref_report.seconds:6.1f} s warm · start {'PASSES' if start_report.passed else 'fails'} "
                      f"· {first[:90]}", flush=True)
                print(f"{'':<22} the reference's {timing_line(ref_report)}", flush=True)
                # The one-shot commands check the same levels (without --level, an exercise
                # with a level 3 would also train CartPole: not a level 1+2 figure).
                only = [arg for n in run_levels for arg in ("--level", str(n))]
                if together and not args.no_cold:
                    seconds, passed = timed_cold(exercise.id, "--no-server", *only)
                    times.setdefault("level 1+2 cold CLI", []).append(seconds)
                    targets["level 1+2 cold CLI"] = TARGETS[12]
                    bad += not passed
                    print(f"{'':<22} `palace workshop check {exercise.id} {' '.join(only)} --no-server` (one-shot, "
                          f"cold): {'pass' if passed else 'FAIL'} {seconds:.1f} s", flush=True)
                if folder is not None:
                    seconds, passed = timed_served(folder, exercise.id, *only)
                    times.setdefault("level 1+2 one-shot CLI, server warm", []).append(seconds)
                    targets["level 1+2 one-shot CLI, server warm"] = TARGETS[12]
                    bad += not passed
                    # The command's own CPU (the server's child does the check): what a quiet
                    # machine adds to the warm check's time, roughly (an estimate).
                    times.setdefault("one-shot CLI, server warm: the command's own CPU seconds",
                                     []).append(LAST_CPU[0])
                    targets["one-shot CLI, server warm: the command's own CPU seconds"] = TARGETS[12]
                    print(f"{'':<22} `palace workshop check {exercise.id} {' '.join(only)}` (one-shot, server "
                          f"warm): {'pass' if passed else 'FAIL'} {seconds:.1f} s ({LAST_CPU[0]:.2f} s "
                          "of CPU in the command itself)", flush=True)
            write_file(path, "")  # the next level starts from the starting file again
            os.unlink(path)
    for name, seconds in times.items():
        print(summary(name, seconds, targets[name]), flush=True)
    print(f"summary: {sum(len(t) for t in times.values())} timed checks in "
          f"{time.perf_counter() - started:.0f} s, {bad} wrong verdict(s); load average "
          f"{os.getloadavg()[0]:.1f} at the end; {time.strftime('%H:%M UTC', time.gmtime())}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
