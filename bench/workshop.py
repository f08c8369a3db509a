"""How long each Workshop check takes, and that every level fails on the starting file.

For every exercise (or those named), checks the reference (the project's own code) and the
starting file through the real runner (a child process per check, as `palace workshop check`
does) and prints each check's wall time, the verdict, and the first failing case of the start.

    python bench/workshop.py                       # levels 1 and 2 of every exercise
    python bench/workshop.py --level 3             # level 3 (CartPole) of the level-3 exercises
    python bench/workshop.py st-done-missing dc-gather-dim --level 1 --level 2 --level 3

Exit code 1 when a reference fails or a starting file passes a level it declares.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("exercises", nargs="*", help="exercise ids (default: all)")
    parser.add_argument("--level", type=int, action="append", choices=(1, 2, 3))
    args = parser.parse_args(argv)
    levels = sorted(set(args.level or [1, 2]))
    os.environ["PALACE_HOME"] = tempfile.mkdtemp(prefix="bench-workshop-")

    from palace.workshop.files import ensure_file, write_file
    from palace.workshop.model import find_exercise, load_exercises
    from palace.workshop.runner import run_check
    from palace.workshop.source import reference_code

    exercises = [find_exercise(i) for i in args.exercises] if args.exercises else load_exercises()
    print(f"machine: {os.cpu_count()} CPU(s), load average {os.getloadavg()[0]:.1f} at the start", flush=True)
    bad = 0
    for exercise in exercises:
        for level in levels:
            if level not in exercise.levels:
                continue
            path = ensure_file(exercise)
            start_report = run_check(exercise, path, (level,))
            write_file(path, reference_code(exercise))
            ref_report = run_check(exercise, path, (level,))
            write_file(path, "")  # the next level starts from the starting file again
            os.unlink(path)
            first = start_report.failures()[0]["message"] if start_report.failures() else (start_report.error or "")
            ok = ref_report.passed and not start_report.passed
            bad += not ok
            print(f"{exercise.id:<22} level {level}: reference {'pass' if ref_report.passed else 'FAIL'} "
                  f"{ref_report.seconds:6.1f} s · start {'PASSES' if start_report.passed else 'fails'} "
                  f"{start_report.seconds:6.1f} s · {first[:90]}", flush=True)
    print(f"load average {os.getloadavg()[0]:.1f} at the end; {time.strftime('%H:%M UTC', time.gmtime())}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
