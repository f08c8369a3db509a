"""Flip cards (Anki's way: see the answer, rate yourself) as a saved setting, per prompt kind.

The choice is one row of the review database's settings table (schema v2, so no migration:
an older database is migrated to v2 when it is opened, and a database without the row reviews
with typed answers, as before). Its value is '' (typed answers), 'all' (every prompt), or the
kinds flipped, comma-separated ('order,recall'). `palace review --flip [KINDS]` saves it,
`palace review --no-flip` clears it, and ctrl+f in a review switches the current prompt's kind.
"""

from __future__ import annotations

import re
import sqlite3
from collections.abc import Iterable

from palace.review import store

SETTING = "flip"
Flip = bool | frozenset[str]  # True: every kind; a set: those kinds; False: none
_KIND_NAME = re.compile(r"^[a-z][a-z0-9_-]{0,31}$")


def encode(flip: Flip) -> str:
    if flip is True:
        return "all"
    return ",".join(sorted(flip)) if flip else ""


def decode(text: str) -> Flip:
    """The stored value read back; entries that are no kind's name are ignored (a hand-edited
    or damaged row must not stop a review)."""
    text = text.strip().lower()
    if text == "all":
        return True
    kinds = frozenset(k.strip() for k in text.split(",") if _KIND_NAME.match(k.strip()))
    return kinds or False


def flips(flip: Flip, kind: str) -> bool:
    return flip is True or (bool(flip) and kind in flip)


def toggled(flip: Flip, kind: str, all_kinds: Iterable[str]) -> Flip:
    """`flip` with `kind` switched: on when it was off, off when it was on."""
    everything = frozenset(all_kinds) | {kind}
    current = everything if flip is True else (flip or frozenset())
    new = current - {kind} if kind in current else current | {kind}
    if new >= everything:
        return True
    return new or False


def load(conn: sqlite3.Connection) -> Flip:
    return decode(store.get_setting(conn, SETTING, ""))


def save(conn: sqlite3.Connection, flip: Flip) -> None:
    store.set_setting(conn, SETTING, encode(flip))
