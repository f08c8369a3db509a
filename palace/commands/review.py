"""`palace review`: open the palace straight on today's review (or one room's or card's)."""

from __future__ import annotations

import argparse
from typing import Any

HELP = "review what is due today (spaced repetition), then new prompts up to the daily limit"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scope", nargs="?", metavar="ROOM_OR_CARD",
                        help="only this room's or card's prompts: a room id or number "
                             "('stone', 'drawing_table', '4') or a card id")
    parser.add_argument("--new-limit", type=int, metavar="N",
                        help="new prompts per day (saved for next time; default 15)")
    parser.add_argument("--retention", type=float, metavar="R",
                        help="desired retention for scheduling, 0.70–0.99 (saved; default 0.9)")
    flip = parser.add_mutually_exclusive_group()
    flip.add_argument("--flip", nargs="?", const="all", metavar="KINDS",
                      help="flip cards, Anki's way: show the answer and rate yourself, for "
                           "every prompt or only these kinds (e.g. recall,order); saved for "
                           "next time; ctrl+f switches the current prompt's kind in the review")
    flip.add_argument("--no-flip", action="store_true",
                      help="typed answers for every kind again (clears the saved --flip)")


def flip_kinds(text: str | None) -> bool | frozenset[str]:
    """--flip's value: True for every kind, or the kinds named; PalaceError on an unknown one."""
    from palace.errors import PalaceError
    from palace.review.kinds import names

    if text is None:
        return False
    if text.strip().lower() == "all":
        return True
    kinds = frozenset(k.strip().lower() for k in text.split(",") if k.strip())
    unknown = sorted(kinds - set(names()))
    if not kinds or unknown:
        raise PalaceError(f"--flip {text!r}: unknown prompt kind {', '.join(unknown) or '(none)'}"
                          f" (kinds: {', '.join(names())}, or all)")
    return kinds


def review_scope(palace: Any, text: str) -> str:
    """A room's number (1) or an id as typed (drawing_table, Drawing-Table.hopscotch) → its id."""
    text = text.strip()
    if text.isdigit():
        for room in palace.rooms:
            if room.number == int(text):
                return room.id
    ids = {room.id for room in palace.rooms} | {c.id for c in palace.cards()} | {
        p.id for p in palace.prompts()}
    spelled = text.lower().replace("_", "-")
    return text if text in ids or spelled not in ids else spelled


def check_settings(new_limit: int | None, retention: float | None) -> None:
    """PalaceError for a value the scheduler's setters would refuse, before any is saved.

    The ranges are those of scheduler.set_new_limit and set_desired_retention (which check
    again); NaN and infinities fail the comparison and are refused too.
    """
    from palace.errors import PalaceError

    if new_limit is not None and not 0 <= new_limit <= 1000:
        raise PalaceError(f"new-prompt limit {new_limit} (--new-limit): choose between 0 and 1000")
    if retention is not None and not 0.7 <= retention <= 0.99:
        raise PalaceError(f"desired retention {retention} (--retention): "
                          "choose between 0.70 and 0.99")


def run(args: argparse.Namespace) -> int:
    from palace.content import load_palace
    from palace.review import scheduler, store
    from palace.review.session import scope_prompts

    palace = load_palace()
    # Every option is checked before anything is saved: a refused command changes nothing.
    flip: bool | frozenset[str] | None = flip_kinds(getattr(args, "flip", None))
    if getattr(args, "no_flip", False):
        flip = False
    elif getattr(args, "flip", None) is None:
        flip = None  # neither option: the review uses the saved setting
    if args.scope:
        args.scope = review_scope(palace, args.scope)
        scope_prompts(palace, args.scope)  # an unknown id is a one-line error
    check_settings(args.new_limit, args.retention)
    # Open (and check) the database before the TUI starts, so a broken file is one line here.
    conn = store.connect()
    try:
        if args.new_limit is not None:
            scheduler.set_new_limit(conn, args.new_limit)
        if args.retention is not None:
            scheduler.set_desired_retention(conn, args.retention)
        if flip is not None and not getattr(conn, "read_only", False):
            from palace.review import flip as flip_setting

            flip_setting.save(conn, flip)  # a read-only database: this sitting only
    finally:
        conn.close()
    from palace.screens.review import ReviewApp

    app = ReviewApp(palace, scope=args.scope, flip=flip)
    app.run()
    return app.return_code or 0  # 1 when the app stopped on an error
