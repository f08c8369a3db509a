"""The review screen never dies: a busy database queues the rating and retries it with a note,
a read-only one shows a banner and saves nothing, undo after the same prompt was rated in
another window is refused without losing the rating, bad stored settings and a stored state
fsrs cannot schedule leave the screen alive, and a 10,000-character answer is cut short."""

from __future__ import annotations

import sqlite3
from datetime import timedelta

import pytest
from test_review_fixtures import make_palace

from palace.review import scheduler, store
from palace.screens import review as review_screen
from palace.screens.review import ReviewApp, ReviewScreen


def _reviews() -> list[tuple[str, int]]:
    conn = store.connect()
    try:
        return [tuple(r) for r in conn.execute("SELECT prompt_id, rating FROM reviews ORDER BY id")]
    finally:
        conn.close()


async def _ready(pilot) -> ReviewScreen:
    await pilot.app.workers.wait_for_complete()
    await pilot.pause()
    screen = pilot.app.screen
    assert isinstance(screen, ReviewScreen)
    return screen


def _notes(app) -> list[str]:
    return [f"{n.title}: {n.message}" for n in app._notifications]


async def _answer_four(pilot) -> ReviewScreen:
    screen = await _ready(pilot)
    await pilot.press(*"4", "enter")
    assert screen.phase == "graded"
    return screen


@pytest.mark.slow  # Pilot: a second test of the review screen (the full review stays fast); CI runs it
async def test_a_busy_database_queues_the_rating_and_retries_it(palace_home, monkeypatch):
    monkeypatch.setattr(store, "BUSY_TIMEOUT_MS", 200)
    monkeypatch.setattr(review_screen, "RETRY_S", 0.5)
    store.connect().close()
    other = sqlite3.connect(palace_home / store.DB_NAME, isolation_level=None)
    app = ReviewApp(make_palace(), scope="table.hopscotch")
    async with app.run_test(size=(80, 24)) as pilot:
        screen = await _answer_four(pilot)
        other.execute("BEGIN IMMEDIATE")  # another palace writing (a large import)
        await pilot.press("enter")
        await pilot.pause()
        assert any("Database busy" in n and "queued" in n for n in _notes(app))
        assert screen.phase == "graded" and _reviews() == []
        other.execute("ROLLBACK")
        await pilot.pause(1.5)
        assert _reviews() == [("table.hopscotch.skip", 3)]
        assert any("queued rating is saved" in n for n in _notes(app))
        await pilot.press("escape", "escape")
    other.close()
    assert app.return_code == 0


@pytest.mark.slow  # a Pilot review (CI runs it; test_review_screen's full review stays fast)
async def test_a_read_only_database_shows_a_banner_and_saves_nothing(palace_home, monkeypatch):
    store.connect().close()
    monkeypatch.setattr(store, "connect", lambda *a, **k: store._connect_read_only(
        palace_home / store.DB_NAME, store.SCHEMA_VERSION))
    app = ReviewApp(make_palace(), scope="table.hopscotch")
    async with app.run_test(size=(80, 24)) as pilot:
        screen = await _answer_four(pilot)
        assert "READ-ONLY: ratings are not saved" in screen.sub_title
        await pilot.press("enter")
        await pilot.pause()
        assert any("not saved" in n and "read-only" in n for n in _notes(app))
        await pilot.press("escape", "escape")
    monkeypatch.undo()
    assert app.return_code == 0 and _reviews() == []


@pytest.mark.slow  # a Pilot review (CI runs it; test_review_screen's full review stays fast)
async def test_undo_after_the_prompt_was_rated_in_another_window(palace_home):
    app = ReviewApp(make_palace(), scope="table.hopscotch")
    async with app.run_test(size=(80, 24)) as pilot:
        await _answer_four(pilot)
        await pilot.press("enter")
        screen = await _ready(pilot)
        other = store.connect()  # the second window rates the same prompt later
        scheduler.rate(other, scheduler.make_scheduler(other), "table.hopscotch.skip", 4,
                       when=scheduler.now_utc() + timedelta(minutes=1))
        other.close()
        await pilot.press("ctrl+z")
        await pilot.pause()
        assert any("Nothing was undone" in n and "only its latest rating" in n
                   for n in _notes(app))
        assert len(screen.session.rated) == 1  # still there to undo once the other is gone
        await pilot.press("escape", "escape")
    assert app.return_code == 0
    assert [r[1] for r in _reviews()] == [3, 4]


@pytest.mark.slow  # a Pilot review (CI runs it; test_review_screen's full review stays fast)
async def test_bad_stored_settings_and_an_unschedulable_state_keep_the_screen(palace_home):
    conn = store.connect()
    conn.execute("INSERT INTO settings VALUES ('new_limit', 'abc'), ('desired_retention', 'x')")
    year1 = "0001-01-01T00:00:00.000000Z"
    conn.execute("INSERT INTO prompt_state VALUES ('table.hopscotch.skip', 2, NULL, 0.0, 5.0, ?, "
                 "?, 1, 0, ?)", (year1, year1, year1))
    conn.close()
    app = ReviewApp(make_palace(), scope="table.hopscotch")
    async with app.run_test(size=(80, 24)) as pilot:
        screen = await _ready(pilot)
        assert screen.session is not None and screen.phase == "asking"
        await pilot.press(*"4", "enter")
        await pilot.press("enter")
        await pilot.pause()
        assert _reviews() or any("not saved" in n for n in _notes(app))  # saved, or said so
        await pilot.press("escape", "escape")
    assert app.return_code == 0


@pytest.mark.slow  # MAX_ANSWER + 20 key presses through Pilot: ~33 s in a full run
async def test_a_very_long_answer_is_cut_at_the_limit(palace_home):
    app = ReviewApp(make_palace(), scope="table.hopscotch")
    async with app.run_test(size=(80, 24)) as pilot:
        screen = await _ready(pilot)
        answer = screen.query_one("#answer")
        answer.insert_text_at_cursor("x" * 10_000)  # a paste: refused whole
        await pilot.press(*("y" * (review_screen.MAX_ANSWER + 20)))
        assert len(answer.value) == review_screen.MAX_ANSWER
        await pilot.press("escape", "escape")
    assert app.return_code == 0
