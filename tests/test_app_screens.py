"""The map's doors to the other screens (review, stats, play, watch) and review progress."""

from __future__ import annotations

import pytest
from test_app_support import settle, tiny_palace

from palace.app import PalaceApp
from palace.screens.map import MapScreen, RoomBox


@pytest.fixture
def app(tmp_path) -> PalaceApp:
    return PalaceApp(tiny_palace(tmp_path))




@pytest.mark.slow  # Pilot: a second test of the map screen (test_app_navigation's stays fast); CI runs it
async def test_missing_screens_give_a_notice_not_a_crash(app, monkeypatch):
    import palace.app as app_module

    monkeypatch.setattr(app_module, "REVIEW_SCREEN", "palace.screens.not_built:ReviewScreen")
    monkeypatch.setattr(app_module, "STATS_SCREEN", "palace.screens.not_built:StatsScreen")
    monkeypatch.setattr(app_module, "PLAY_SCREEN", "palace.screens.not_built:PlayScreen")
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("r", "p", "w", "s")
        assert isinstance(app.screen, MapScreen)
        notices = [n.message for n in app._notifications]
        assert sum("not built yet" in m for m in notices) == 4


@pytest.mark.slow  # a Pilot app (CI runs it; the map's own test stays fast)
async def test_review_key_opens_the_review_screen_with_the_right_scope(app, monkeypatch):
    """r on the map, room and card pushes ReviewScreen(scope=…) (a stand-in screen records it)."""
    import sys
    import types

    from textual.screen import Screen

    opened: list[str | None] = []

    class RecordingReview(Screen):
        def __init__(self, scope: str | None = None) -> None:
            super().__init__()
            opened.append(scope)

    module = types.ModuleType("recording_review")
    module.ReviewScreen = RecordingReview
    monkeypatch.setitem(sys.modules, "recording_review", module)
    import palace.app as app_module

    monkeypatch.setattr(app_module, "REVIEW_SCREEN", "recording_review:ReviewScreen")
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("r")
        app.pop_screen()
        await pilot.press("2", "r")
        app.pop_screen()
        await pilot.press("enter", "r")
        assert opened == [None, "drawing-compass", "drawing-compass.first"]


@pytest.mark.slow  # a Pilot app (CI runs it; the map's own test stays fast)
async def test_r_and_s_open_the_real_review_and_stats_screens(app):
    from palace.screens.review import ReviewScreen
    from palace.screens.stats import StatsScreen

    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("3", "r")
        await pilot.pause()
        assert isinstance(app.screen, ReviewScreen) and app.screen.scope == "plumb-line"
        app.pop_screen()
        await pilot.pause()
        await pilot.press("escape", "s")
        await pilot.pause()
        assert isinstance(app.screen, StatsScreen)
        await app.workers.wait_for_complete()


@pytest.mark.slow  # a Pilot app (CI runs it; the map's own test stays fast)
async def test_a_card_with_a_leech_prompt_invites_a_new_story(app):
    """Eight real lapses (through the real scheduler) on one prompt put a nudge on its card."""
    from datetime import timedelta

    from palace.review import scheduler, store

    prompt_id = "plumb-line.first.recall"
    conn = store.connect()
    fsrs = scheduler.make_scheduler(conn, fuzz=False)
    when = scheduler.now_utc() - timedelta(days=400)
    for _ in range(scheduler.LEECH_LAPSES):
        scheduler.rate(conn, fsrs, prompt_id, 4, when=when)  # Easy: learned (Review state)
        when += timedelta(days=20)
        scheduler.rate(conn, fsrs, prompt_id, 1, when=when)  # Again on a learned prompt: a lapse
        when += timedelta(days=1)
        scheduler.rate(conn, fsrs, prompt_id, 4, when=when)
        when += timedelta(days=20)
    conn.close()
    async with app.run_test(size=(80, 24)) as pilot:
        app.open_card("plumb-line.first")
        await settle(app, pilot)
        assert "keeps slipping (8 lapses)" in str(app.screen.query_one("#leech-nudge").render())
        app.pop_screen()
        app.open_card("plumb-line.second")
        await settle(app, pilot)
        assert not app.screen.query("#leech-nudge")


@pytest.mark.slow  # a Pilot app (CI runs it; the map's own test stays fast)
async def test_the_map_recounts_progress_when_the_learner_comes_back(app):
    from palace.review import scheduler, store

    async with app.run_test(size=(80, 24)) as pilot:
        await settle(app, pilot)
        await pilot.press("1")
        conn = store.connect()  # a review happens meanwhile (as the review screen would do it)
        scheduler.rate(conn, scheduler.make_scheduler(conn), "drawing-table.first.recall", 3)
        conn.close()
        await pilot.press("escape")
        await settle(app, pilot)
        first = min(app.screen.query(RoomBox), key=lambda b: b.room.number)
        assert str(first.query_one(".progress").render()).startswith("due ")
        assert "new 1" in str(first.query_one(".progress").render())


@pytest.mark.slow  # Pilot: a second test of the map screen (test_app_navigation's stays fast); CI runs it
async def test_a_terminal_below_80x24_gets_a_one_line_notice(app):
    async with app.run_test(size=(60, 16), notifications=True) as pilot:
        await settle(app, pilot)
        messages = [n.message for n in app._notifications]
        assert any("60×16" in m and "80×24" in m for m in messages)
        assert all("\n" not in m for m in messages)
