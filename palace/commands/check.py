"""`palace check`: validate every room, card, prompt and peg; exit 0 only when all is well."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HELP = "validate the content (cards, prompts, code and demo references, pegs): file:line: message"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--content", metavar="DIR",
                        help="content folder to check (default: the palace's own content/)")
    parser.add_argument("--overrides", action="store_true",
                        help="list the answers you marked right with 'I was right' in review, "
                             "at their prompts (what the graders should learn), and stop")


def run(args: argparse.Namespace) -> int:
    from palace.check import check_content
    from palace.content import content_root

    root = Path(args.content) if args.content else content_root()
    if getattr(args, "overrides", False):
        return list_overrides(root)
    report = check_content(root)
    for issue in report.issues:
        print(issue)
    for ref, seconds in report.slow:  # not an error (timings vary with load), but worth fixing
        print(f"note: predict {ref} took {seconds:.1f} s (a prompt waits for it; aim < 0.5 s)",
              file=sys.stderr)
    print(report.summary(), file=sys.stdout if report.ok else sys.stderr)
    return 0 if report.ok else 1


def list_overrides(root: Path) -> int:
    """`palace check --overrides`: file:line: prompt id, the overridden answer, how often."""
    from palace.content import load_palace
    from palace.review import scheduler, store

    palace = load_palace(root)
    prompts = {p.id: p for p in palace.prompts()}
    files = {c.id: c.source_file for c in palace.cards()}
    conn = store.connect()
    try:
        rows = scheduler.overridden_answers(conn)
    finally:
        conn.close()
    for prompt_id, answer, times, last in rows:
        prompt = prompts.get(prompt_id)
        where = f"{files[prompt.card_id]}:{prompt.line}" if prompt else "(removed prompt)"
        print(f"{where}: {prompt_id}: {answer[:200]!r} marked right {times}× "
              f"(last {last[:10]}); if it is fair, add it to the prompt and to "
              "tests/answer_corpus")
    print(f"{len(rows)} overridden answer{'s' if len(rows) != 1 else ''}")
    return 0
