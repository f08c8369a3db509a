"""Workshop progress in the review database (real SQLite), and a pass counting toward mastery.

A card with exercises is mastered only when every prompt is recalled at MASTERED_RECALL or more
and every exercise has passed once; `palace stats` shows cards mastered and Workshop passes.
"""

from __future__ import annotations

import json
import sqlite3
from datetime import timedelta

import pytest

from palace.cli import main
from palace.content import load_palace
from palace.errors import PalaceError
from palace.review import scheduler as sched
from palace.review import store
from palace.review.stats import compute_stats, render_text
from palace.workshop.model import load_exercises
from palace.workshop.progress import (
    load_progress,
    mark_reset,
    next_hint,
    passed_by_card,
    record_check,
)


def test_checks_are_rows_of_the_review_database(palace_home):
    record_check("st-sync", False, [1], now=1000.0)
    entry = record_check("st-sync", True, [1, 2], now=1060.0)
    assert entry["attempts"] == 2 and entry["failures"] == 1 and entry["seconds_to_pass"] == 60.0
    # Read back by SQLite itself, not through the module.
    raw = sqlite3.connect(palace_home / store.DB_NAME)
    row = raw.execute("SELECT status, attempts, failures, passed_at, levels FROM workshop_progress "
                      "WHERE exercise_id = 'st-sync'").fetchone()
    raw.close()
    assert row == ("passing", 2, 1, 1060.0, "[1, 2]")
    record_check("st-sync", False, [1], now=2000.0)  # failing again does not take the pass back
    entry = load_progress()["st-sync"]
    assert entry["status"] == "failing" and entry["passed_at"] == 1060.0 and entry["failures"] == 2
    assert not (palace_home / "exercises" / "progress.json").exists()


def test_reset_keeps_the_pass_and_hints_stop_at_the_last(palace_home):
    record_check("ss-linear", True, [1, 2], now=5.0)
    mark_reset("ss-linear")
    entry = load_progress()["ss-linear"]
    assert entry["status"] == "new" and entry["levels"] == [] and entry["passed_at"] == 5.0
    mark_reset("dt-resize")  # never checked: nothing to reset, no row made
    assert "dt-resize" not in load_progress()
    assert [next_hint("dt-resize", 2) for _ in range(3)] == [1, 2, 2]


def test_old_progress_json_is_copied_in_once_and_left_as_it_was(palace_home):
    old = palace_home / "exercises" / "progress.json"
    old.parent.mkdir()
    text = json.dumps({"st-sync": {"attempts": 4, "failures": 3, "status": "passing",
                                   "passed_at": 50.0, "first_check": 10.0, "levels": [1, 2],
                                   "seconds_to_pass": 40.0},
                       "dt-stack": {"status": "bogus", "attempts": "many"}})
    old.write_text(text, encoding="utf-8")
    progress = load_progress()
    assert progress["st-sync"]["attempts"] == 4 and progress["st-sync"]["passed_at"] == 50.0
    assert progress["dt-stack"]["status"] == "new" and progress["dt-stack"]["attempts"] == 0
    assert old.read_text(encoding="utf-8") == text
    record_check("st-sync", False, [])
    old.write_text(json.dumps({"st-sync": {"attempts": 99}}), encoding="utf-8")
    assert load_progress()["st-sync"]["attempts"] == 5  # not imported a second time


def test_a_damaged_old_progress_file_stops_recording_and_is_left_alone(palace_home):
    old = palace_home / "exercises" / "progress.json"
    old.parent.mkdir()
    old.write_text("[1, 2", encoding="utf-8")
    with pytest.raises(PalaceError, match="progress.json: damaged workshop progress"):
        record_check("st-sync", True, [1])
    assert old.read_text(encoding="utf-8") == "[1, 2"
    old.unlink()  # moved aside: recording goes on
    assert record_check("st-sync", True, [1])["status"] == "passing"


def _recall_every_prompt(conn, card, now) -> None:
    """Reviewed just now with a stability of a year: recall ≈ 1 for each of the card's prompts."""
    with store.transaction(conn):
        for prompt in card.prompts:
            conn.execute(
                "INSERT INTO prompt_state (prompt_id, state, stability, difficulty, due, "
                "last_review, reps, lapses, first_review) VALUES (?, 2, 365, 5, ?, ?, 3, 0, ?)",
                (prompt.id, sched.to_text(now + timedelta(days=300)), sched.to_text(now),
                 sched.to_text(now - timedelta(days=30))))


def test_a_card_with_exercises_is_mastered_only_once_they_pass():
    palace = load_palace()
    card = palace.card("stone.sad-worker")
    mine = [e.id for e in load_exercises() if e.card == card.id]
    stone = [e for e in load_exercises() if e.room == "stone"]
    assert len(mine) >= 2
    conn = store.connect()
    try:
        now = sched.now_utc()
        _recall_every_prompt(conn, card, now)
        _recall_every_prompt(conn, palace.card("stone.gamabunta"), now)  # a card without exercises
        stats = compute_stats(palace, conn, now)
        cards = len(palace.room("stone").cards)
        assert stats.cards_mastered["stone"] == (1, cards)  # gamabunta only
        assert stats.workshop["stone"] == (0, len(stone))
        record_check(mine[0], True, [1], conn=conn)
        record_check(mine[1], False, [], conn=conn)
        assert compute_stats(palace, conn, now).cards_mastered["stone"] == (1, cards)
        for exercise_id in mine:
            record_check(exercise_id, True, [1], conn=conn)
        stats = compute_stats(palace, conn, now)
        assert stats.cards_mastered["stone"] == (2, cards)
        assert stats.workshop["stone"] == (len(mine), len(stone))
        assert passed_by_card(palace, conn)[card.id] == (len(mine), len(mine))
        line = next(x for x in render_text(stats).splitlines() if x.startswith("  Stone "))
        assert f"cards 2/{cards}" in line and f"workshop {len(mine)}/{len(stone)}" in line
        assert max(len(x) for x in render_text(stats).splitlines()) <= 80
        # A month later the prompts are still recalled (stability 365) and the pass still counts.
        later = compute_stats(palace, conn, now + timedelta(days=30))
        assert later.cards_mastered["stone"] == (2, cards)
    finally:
        conn.close()


def test_palace_stats_prints_the_workshop_passes(capsys):
    record_check("dt-grayscale", True, [1])
    assert main(["stats"]) == 0
    out = capsys.readouterr().out
    table = sum(e.room == "drawing-table" for e in load_exercises())
    assert f"workshop 1/{table}" in out and "a card is mastered" in out
