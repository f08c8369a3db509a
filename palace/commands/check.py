"""`palace check`: validate every room, card, prompt and peg; exit 0 only when all is well."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HELP = "validate the content (cards, prompts, code and demo references, pegs): file:line: message"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--content", metavar="DIR",
                        help="content folder to check (default: the palace's own content/)")


def run(args: argparse.Namespace) -> int:
    from palace.check import check_content
    from palace.content import content_root

    root = Path(args.content) if args.content else content_root()
    report = check_content(root)
    for issue in report.issues:
        print(issue)
    for ref, seconds in report.slow:  # not an error (timings vary with load), but worth fixing
        print(f"note: predict {ref} took {seconds:.1f} s (a prompt waits for it; aim < 0.5 s)",
              file=sys.stderr)
    print(report.summary(), file=sys.stdout if report.ok else sys.stderr)
    return 0 if report.ok else 1
