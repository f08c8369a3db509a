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

    known = {prompt.id for prompt in load_palace().prompts()}
    conn = store.connect()
    try:
        result = import_json(conn, args.file, known_ids=known)
    finally:
        conn.close()
    if result.unknown_ids:
        first = ", ".join(result.unknown_ids[:3]) + (" …" if len(result.unknown_ids) > 3 else "")
        print(f"palace: warning: {args.file}: {len(result.unknown_ids)} prompt ids this palace "
              f"does not know ({first}); their history is kept but not asked", file=sys.stderr)
    print(f"imported {result.reviews_added} reviews ({result.reviews_known} were already here); "
          f"{result.states_updated} prompt schedules updated")
    return 0
