"""`palace review`'s options: a refused command saves nothing (real SQLite, real content)."""

from __future__ import annotations

import sqlite3

import pytest

from palace.review import flip, scheduler, store


def _settings() -> list[tuple[str, str]]:
    conn = sqlite3.connect(store.db_path())
    try:
        return conn.execute("SELECT key, value FROM settings ORDER BY key").fetchall()
    finally:
        conn.close()


@pytest.mark.parametrize(("argv", "said"), [
    (["no-such-room", "--new-limit", "5"], "no-such-room"),
    (["no-such-room", "--retention", "0.8"], "no-such-room"),
    (["no-such-room", "--no-flip", "--new-limit", "3"], "no-such-room"),
    (["--new-limit", "5", "--retention", "1.5"], "desired retention 1.5 (--retention)"),
    (["--retention", "0.8", "--new-limit", "-1"], "new-prompt limit -1 (--new-limit)"),
    (["--retention", "nan", "--new-limit", "3"], "desired retention nan (--retention)"),
    (["--new-limit", "5000", "--flip", "recall"], "new-prompt limit 5000 (--new-limit)"),
    (["--new-limit", "5", "--retention", "0.8", "--flip", "flashcard"], "flashcard"),
])
def test_a_refused_review_command_leaves_the_settings_row_unchanged(palace_home, capsys,
                                                                     argv, said):
    from palace.cli import main

    conn = store.connect()
    try:
        scheduler.set_new_limit(conn, 7)
        scheduler.set_desired_retention(conn, 0.85)
        flip.save(conn, frozenset({"peg"}))
    finally:
        conn.close()
    before = _settings()
    assert ("new_limit", "7") in before
    capsys.readouterr()
    assert main(["review", *argv]) == 2
    err = capsys.readouterr().err
    assert said in err and len(err.strip().splitlines()) == 1  # one line, naming what
    assert _settings() == before
