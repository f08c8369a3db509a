"""`palace export FILE.json`: the review history as a JSON backup."""

from __future__ import annotations

import argparse

HELP = "write the review history (every rating and scheduling state) to a JSON file"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", metavar="FILE.json", help="where to write the backup")


def run(args: argparse.Namespace) -> int:
    from palace.paths import check_target
    from palace.review import store
    from palace.review.transfer import export_json

    check_target(args.file, "FILE.json")  # before the database is opened
    conn = store.connect()
    try:
        prompts, reviews = export_json(conn, args.file)
    finally:
        conn.close()
    print(f"wrote {reviews} reviews of {prompts} prompts to {args.file}")
    return 0
