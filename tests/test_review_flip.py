"""Flip cards as a saved setting: per prompt kind, in the review database's settings table,
set by `palace review --flip KINDS` / `--no-flip` and by ctrl+f on the review screen (real
SQLite, the real review screen under Pilot)."""

from __future__ import annotations

import sqlite3

import pytest
from test_review_fixtures import make_palace
from test_review_store import _make_v1

from palace.review import flip, store
from palace.screens.review import ReviewApp, ReviewScreen


def _saved() -> str | None:
    if not store.db_path().exists():  # a refused command may not even create the database
        return None
    conn = sqlite3.connect(store.db_path())
    try:
        row = conn.execute("SELECT value FROM settings WHERE key = 'flip'").fetchone()
        return None if row is None else row[0]
    finally:
        conn.close()


def test_the_setting_round_trips_through_the_database(palace_home):
    conn = store.connect()
    try:
        assert flip.load(conn) is False  # nothing saved: typed answers, as before
        flip.save(conn, frozenset({"recall", "order"}))
        assert _saved() == "order,recall"
        assert flip.load(conn) == frozenset({"recall", "order"})
        flip.save(conn, True)
        assert flip.load(conn) is True and _saved() == "all"
        flip.save(conn, False)
        assert flip.load(conn) is False and _saved() == ""
    finally:
        conn.close()
    # a hand-edited row: what is no kind's name is ignored, the rest is kept
    assert flip.decode("recall, DROP TABLE x;,order") == frozenset({"recall", "order"})
    assert flip.decode("!!") is False


def test_an_old_database_opens_with_typed_answers_and_can_save_the_setting(palace_home):
    _make_v1(store.db_path())  # schema 1: no settings table yet
    conn = store.connect()  # migrated on open
    try:
        assert flip.load(conn) is False
        flip.save(conn, frozenset({"peg"}))
        assert flip.load(conn) == frozenset({"peg"})
        assert conn.execute("SELECT COUNT(*) FROM reviews").fetchone()[0] == 2  # history kept
    finally:
        conn.close()


def test_toggling_one_kind():
    kinds = ["recall", "choice", "order"]
    assert flip.toggled(False, "recall", kinds) == frozenset({"recall"})
    assert flip.toggled(frozenset({"recall"}), "recall", kinds) is False
    assert flip.toggled(True, "order", kinds) == frozenset({"recall", "choice"})
    assert flip.toggled(frozenset({"recall", "choice"}), "order", kinds) is True


def _review(argv: list[str]) -> int:
    from palace.cli import main

    return main(["review", *argv])


def test_palace_review_flip_options(palace_home, capsys):
    from palace.cli import build_parser

    parser, _ = build_parser()
    args = parser.parse_args(["review", "--no-flip"])
    assert args.no_flip and args.flip is None
    with pytest.raises(SystemExit):
        parser.parse_args(["review", "--flip", "recall", "--no-flip"])
    assert "not allowed with" in capsys.readouterr().err
    # bad input changes nothing stored: an unknown kind, an unknown room or card
    assert _review(["--flip", "flashcard"]) == 2
    assert "unknown prompt kind flashcard" in capsys.readouterr().err
    assert _review(["no-such-room", "--flip", "recall"]) == 2
    assert _saved() is None


@pytest.mark.slow  # a Pilot review (the setting itself is tested without one)
async def test_the_screen_reads_the_setting_and_ctrl_f_saves_one_kind(palace_home):
    conn = store.connect()
    flip.save(conn, frozenset({"recall"}))
    conn.close()
    app = ReviewApp(make_palace(), scope="table.hopscotch")  # no flip given: the saved one
    async with app.run_test(size=(100, 32)) as pilot:
        await pilot.app.workers.wait_for_complete()
        await pilot.pause()
        screen = pilot.app.screen
        assert isinstance(screen, ReviewScreen)
        assert screen.view.prompt.kind == "recall"
        assert not screen.query_one("#answer").display  # a flip card, as saved
        await pilot.press("ctrl+f")  # recall back to typed answers, saved
        await pilot.pause()
        assert screen.query_one("#answer").display
        assert _saved() == ""
        await pilot.press("ctrl+f")
        await pilot.pause()
        assert _saved() == "recall" and not screen.query_one("#answer").display
        shown = {b.binding.key: b.binding.description
                 for b in screen.active_bindings.values() if b.binding.show}
        assert shown.get("ctrl+f") == "Flip this kind"  # the key is in the footer
