"""`palace export-anki FILE.apkg`: the palace as an Anki deck."""

from __future__ import annotations

import argparse
import sys

HELP = "write the palace as an Anki deck: one note per prompt, story on the back, tagged by room"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", metavar="FILE.apkg", help="where to write the deck")


def run(args: argparse.Namespace) -> int:
    from palace.content import load_palace
    from palace.errors import PalaceError
    from palace.paths import check_target
    from palace.review.transfer import export_anki

    if not args.file.endswith(".apkg"):
        raise PalaceError(f"{args.file}: an Anki deck file must end in .apkg")
    check_target(args.file, "FILE.apkg")  # before the notes are prepared
    print("preparing the notes (predict prompts run the project's code)…", file=sys.stderr)
    count, problems = export_anki(load_palace(), args.file)
    for problem in problems:
        print(f"palace: warning: left out {problem}", file=sys.stderr)
    print(f"wrote {count} notes to {args.file}")
    return 0
