"""Stats and map progress over a real simulated history; the Stats screen renders it."""

from __future__ import annotations

import json
from datetime import timedelta

import pytest
from test_review_fixtures import make_palace

from palace.review import scheduler, store
from palace.review.progress import room_progress
from palace.review.stats import MATURE_STABILITY_DAYS, compute_stats, render_text, streak


def simulate(conn, prompt_ids, days: int, fail_every: int = 5):
    """Review each prompt whenever fsrs says it is due, over `days` days up to now."""
    sched = scheduler.make_scheduler(conn, fuzz=False)
    now = scheduler.now_utc()
    due = {pid: now - timedelta(days=days) for pid in prompt_ids}
    count = 0
    while True:
        pid, when = min(due.items(), key=lambda item: item[1])
        if when > now:
            return count
        count += 1
        rating = 1 if count % fail_every == 0 else 3
        due[pid] = scheduler.rate(conn, sched, pid, rating, when=when).due


@pytest.fixture
def conn():
    connection = store.connect()
    yield connection
    connection.close()


def test_stats_of_an_empty_history(conn):
    palace = make_palace()
    stats = compute_stats(palace, conn)
    assert stats.due_today == 0 and stats.new_available == len(palace.prompts())
    assert stats.true_retention is None and stats.streak == 0 and stats.leeches == []
    assert set(stats.mastery) == {"table", "stone"} and set(stats.mastery.values()) == {None}
    assert "True retention: no mature prompts yet" in render_text(stats)


def test_stats_over_a_simulated_history(conn):
    palace = make_palace(extra_recall=3)
    stone = [p.id for p in palace.prompts() if p.room_id == "stone"]
    total = simulate(conn, stone + ["removed.card.prompt"], days=120)
    stats = compute_stats(palace, conn)
    assert stats.total_reviews == total
    assert sum(stats.reviews_per_day.values()) <= total  # only the calendar's 26 weeks
    assert stats.new_available == len(palace.prompts()) - len(stone)
    assert sum(stats.forecast) <= len(stone)  # the removed prompt no longer counts
    assert stats.mastery["table"] is None
    assert 0.0 < stats.mastery["stone"] <= 1.0
    # true retention, recomputed by hand from the stored pre-review states
    mature = [rating for rating, prior in conn.execute(
        "SELECT rating, prior_state FROM reviews WHERE prior_state IS NOT NULL")
        if json.loads(prior)["stability"] >= MATURE_STABILITY_DAYS]
    assert mature, "120 days of Good should make some prompts mature"
    assert stats.mature_reviews == len(mature)
    assert stats.true_retention == pytest.approx(sum(r > 1 for r in mature) / len(mature))
    text = render_text(stats)
    assert max(len(line) for line in text.splitlines()) <= 80
    assert "Stone" in text and "Streak" in text


def test_streak_counts_days_in_a_row_up_to_today_or_yesterday():
    from datetime import date

    today = date(2026, 3, 10)
    days = {today - timedelta(days=d): 1 for d in (0, 1, 2, 4)}
    assert streak(days, today) == 3
    assert streak({k: v for k, v in days.items() if k != today}, today) == 2  # today to come
    assert streak({}, today) == 0


def test_room_progress_for_the_map(conn):
    palace = make_palace()
    sched = scheduler.make_scheduler(conn)
    long_ago = scheduler.now_utc() - timedelta(days=60)
    scheduler.rate(conn, sched, "table.hopscotch.skip", 3, when=long_ago)  # due long since
    scheduler.rate(conn, sched, "table.fish.ear", 4)  # Easy today: days away
    progress = room_progress(palace)
    assert progress["table"].due == 1 and progress["table"].new == 3
    assert progress["table"].mastery is not None and 0 < progress["table"].mastery < 1
    assert progress["stone"].due == 0 and progress["stone"].new == 3
    assert progress["stone"].mastery is None


@pytest.mark.slow
def test_room_progress_does_not_import_torch(palace_home):
    import subprocess
    import sys

    code = ("import sys; sys.path.insert(0, 'tests'); from test_review_fixtures import make_palace;"
            "from palace.review.progress import room_progress; room_progress(make_palace());"
            "assert 'torch' not in sys.modules, 'torch imported'")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)


async def test_the_stats_screen_shows_the_numbers(conn):
    from textual.app import App

    from palace.screens.stats import StatsScreen

    palace = make_palace()
    simulate(conn, [p.id for p in palace.prompts()][:3], days=30)

    class StatsApp(App):
        def on_mount(self) -> None:
            self.palace = palace
            self.push_screen(StatsScreen())

    app = StatsApp()
    async with app.run_test(size=(80, 24)) as pilot:
        await app.workers.wait_for_complete()
        await pilot.pause()
        screen = app.screen
        assert isinstance(screen, StatsScreen) and screen.stats is not None
        assert f"Due today: {screen.stats.due_today}" in str(
            screen.query_one("#stats-summary").render())
        await pilot.press("escape")


def test_leeches_are_exposed_for_the_card_screen(conn):
    from palace.review.progress import leech_ids

    conn.execute("BEGIN IMMEDIATE")
    conn.execute("INSERT INTO prompt_state VALUES ('table.fish.ear', 2, NULL, 1.0, 9.0, "
                 "'2030-01-01T00:00:00.000000Z', '2026-01-01T00:00:00.000000Z', 20, 8, "
                 "'2025-01-01T00:00:00.000000Z')")
    conn.execute("COMMIT")
    assert leech_ids() == {"table.fish.ear": 8}  # table.fish.peg84 (never lapsed) is none
    stats = compute_stats(make_palace(), conn)
    assert stats.leeches == [("table.fish.ear", 8)]
    assert "table.fish.ear  (8 lapses)" in render_text(stats)


@pytest.mark.slow  # a Pilot app (the fast loop keeps the stats screen with a history)
async def test_the_stats_screen_with_no_history_yet(palace_home):
    from textual.app import App

    from palace.screens.stats import StatsScreen

    class StatsApp(App):
        def on_mount(self) -> None:
            self.palace = make_palace()
            self.push_screen(StatsScreen())

    app = StatsApp()
    async with app.run_test(size=(80, 24)) as pilot:
        await app.workers.wait_for_complete()
        await pilot.pause()
        assert "Due today: 0" in app.export_screenshot().replace("&#160;", " ")
        await pilot.resize_terminal(60, 16)
        await pilot.pause()
        assert app.screen.stats is not None
