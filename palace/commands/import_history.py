"""`palace import FILE.json`: merge a backup made by `palace export`."""

from __future__ import annotations

import argparse

HELP = "merge a review history written by `palace export` (reviews already here are kept once)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", metavar="FILE.json", help="a backup written by `palace export`")


def run(args: argparse.Namespace) -> int:
    from palace.review import store
    from palace.review.transfer import import_json

    conn = store.connect()
    try:
        result = import_json(conn, args.file)
    finally:
        conn.close()
    print(f"imported {result.reviews_added} reviews ({result.reviews_known} were already here); "
          f"{result.states_updated} prompt schedules updated")
    return 0
