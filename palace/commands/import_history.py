"""`palace import FILE.json`: merge a backup made by `palace export`."""

from __future__ import annotations

import argparse

HELP = "merge a review history written by `palace export` (reviews already here are kept once)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", metavar="FILE.json", help="a backup written by `palace export`")


def run(args: argparse.Namespace) -> int:
    import sys

    from palace.content import load_palace
    from palace.review import store
    from palace.review.transfer import import_json
    from palace.workshop.progress import exercises_of

    palace = load_palace()
    known = {prompt.id for prompt in palace.prompts()}
    exercises = {exercise.id for exercise in exercises_of(palace)}
    conn = store.connect()
    try:
        result = import_json(conn, args.file, known_ids=known, known_exercises=exercises)
    finally:
        conn.close()
    if result.unknown_ids:
        first = ", ".join(result.unknown_ids[:3]) + (" …" if len(result.unknown_ids) > 3 else "")
        print(f"palace: warning: {args.file}: {len(result.unknown_ids)} prompt ids this palace "
              f"does not know ({first}); their history is kept but not asked", file=sys.stderr)
    if result.unknown_exercises:
        first = ", ".join(result.unknown_exercises[:3]) + (" …" if len(result.unknown_exercises) > 3 else "")
        print(f"palace: warning: {args.file}: {len(result.unknown_exercises)} workshop exercises this "
              f"palace does not know ({first}); their progress is kept", file=sys.stderr)
    print(f"imported {result.reviews_added} reviews ({result.reviews_known} were already here); "
          f"{result.states_updated} prompt schedules updated; "
          f"{result.exercises_updated} workshop exercises' progress added or merged")
    return 0
