"""`palace stats`: review statistics as plain text."""

from __future__ import annotations

import argparse

HELP = "review statistics: due forecast, reviews per day, retention, mastery per room, leeches"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--weeks", type=int, default=26, metavar="N",
                        help="weeks of history in the reviews-per-day calendar (default 26)")


def run(args: argparse.Namespace) -> int:
    from palace.content import load_palace
    from palace.errors import PalaceError
    from palace.review import store
    from palace.review.stats import compute_stats, render_text

    if not 1 <= args.weeks <= 520:
        raise PalaceError(f"--weeks {args.weeks}: choose between 1 and 520")
    palace = load_palace()
    conn = store.connect()
    try:
        print(render_text(compute_stats(palace, conn), weeks=args.weeks))
    finally:
        conn.close()
    return 0
