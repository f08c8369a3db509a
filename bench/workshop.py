"""How long each Workshop check takes, and that every level fails on the starting file.

For every exercise (or those named), checks the reference (the project's own code) and the
starting file through the real runner (a child process per check, as `palace workshop check`
does) and prints each check's wall time, the verdict, and the first failing case of the start.

    python bench/workshop.py                       # levels 1+2 as one check per exercise
    python bench/workshop.py --level 3             # level 3 (CartPole) of the level-3 exercises
    python bench/workshop.py st-done-missing dc-gather-dim --level 1 --level 2 --level 3

With no --level, each exercise's levels 1 and 2 (those it declares) run as one check, the way
`palace workshop check ID` runs them: the time per exercise is that check's wall time, child
start and imports included, with the reference (the project's code) in the file; `--level N`
times one level alone. Ends with one summary line per level (checks, min / median / max wall
time, against the issue's targets: levels 1-2 under 5 s, level 3 under 60 s) and one line for
the whole run, with the load average, since a busy machine makes every figure larger.
Exit code 1 when a reference fails or a starting file passes a level it declares.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time

TARGETS = {1: 5.0, 2: 5.0, 3: 60.0, 12: 5.0}  # seconds the issue asks for (12: levels 1+2 together)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("exercises", nargs="*", help="exercise ids (default: all)")
    parser.add_argument("--level", type=int, action="append", choices=(1, 2, 3))
    parser.add_argument("--together", action="store_true",
                        help="(the default without --level) levels 1 and 2 in one check")
    args = parser.parse_args(argv)
    together = args.together or not args.level
    levels = sorted(set(args.level or [1, 2]))
    started = time.perf_counter()
    os.environ["PALACE_HOME"] = tempfile.mkdtemp(prefix="bench-workshop-")

    from palace.commands.workshop import timing_line
    from palace.workshop.files import ensure_file, write_file
    from palace.workshop.model import find_exercise, load_exercises
    from palace.workshop.runner import run_check
    from palace.workshop.source import reference_code

    exercises = [find_exercise(i) for i in args.exercises] if args.exercises else load_exercises()
    print(f"machine: {os.cpu_count()} CPU(s), load average {os.getloadavg()[0]:.1f} at the start", flush=True)
    bad = 0
    times: dict[int, list[float]] = {}
    for exercise in exercises:
        runs = [(level,) for level in levels if level in exercise.levels]
        if together:
            runs = [tuple(n for n in exercise.levels if n in (1, 2))]
        for run_levels in runs:
            level = 12 if together else run_levels[0]
            path = ensure_file(exercise)
            start_report = run_check(exercise, path, run_levels)
            write_file(path, reference_code(exercise))
            ref_report = run_check(exercise, path, run_levels)
            times.setdefault(level, []).append(ref_report.seconds)
            write_file(path, "")  # the next level starts from the starting file again
            os.unlink(path)
            first = start_report.failures()[0]["message"] if start_report.failures() else (start_report.error or "")
            ok = ref_report.passed and not start_report.passed
            bad += not ok
            shown = "1+2" if level == 12 else str(level)
            print(f"{exercise.id:<22} level {shown}: reference {'pass' if ref_report.passed else 'FAIL'} "
                  f"{ref_report.seconds:6.1f} s · start {'PASSES' if start_report.passed else 'fails'} "
                  f"{start_report.seconds:6.1f} s · {first[:90]}", flush=True)
            print(f"{'':<22} the reference's {timing_line(ref_report)}", flush=True)
    for level, seconds in sorted(times.items()):
        target = TARGETS[level]
        slow = sum(t > target for t in seconds)
        print(f"summary level {'1+2' if level == 12 else level}: {len(seconds)} reference checks, "
              f"min {min(seconds):.1f} s, median {statistics.median(seconds):.1f} s, max "
              f"{max(seconds):.1f} s; {slow} over the issue's {target:g} s", flush=True)
    print(f"summary: {sum(len(t) for t in times.values()) * 2} checks in {time.perf_counter() - started:.0f} s, "
          f"{bad} wrong verdict(s); load average {os.getloadavg()[0]:.1f} at the end; "
          f"{time.strftime('%H:%M UTC', time.gmtime())}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
