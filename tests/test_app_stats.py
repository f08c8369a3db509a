"""The Stats screen: a fixed-height forecast chart that scroll keys do not grow, the CLI's calendar."""

from __future__ import annotations

from datetime import timedelta

import pytest
from test_app_support import settle, tiny_palace
from textual.containers import VerticalScroll

from palace.app import PalaceApp
from palace.review.stats import HEATMAP_WEEKS
from palace.screens.stats import ForecastPlot, StatsScreen


def _some_reviews(palace) -> None:
    from palace.review import scheduler, store

    conn = store.connect()
    fsrs = scheduler.make_scheduler(conn, fuzz=False)
    when = scheduler.now_utc() - timedelta(days=30)
    for n, prompt in enumerate(palace.prompts()):
        scheduler.rate(conn, fsrs, prompt.id, 3, when=when + timedelta(days=n % 20))
    conn.close()


@pytest.mark.slow  # a Pilot app (the fast loop keeps test_review_stats' stats screen)
async def test_scroll_keys_do_not_grow_the_forecast_chart(tmp_path):
    palace = tiny_palace(tmp_path)
    _some_reviews(palace)
    app = PalaceApp(palace)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("s")
        await settle(app, pilot)
        screen = app.screen
        assert isinstance(screen, StatsScreen) and screen.stats is not None
        plot = screen.query_one(ForecastPlot)
        body = screen.query_one("#stats-body", VerticalScroll)
        body.focus()
        assert plot.size.height == 12
        heights, virtual = [], []
        for key in ["down", "down", "pagedown", "end", "up", "pageup", "home", "down", "end"] * 2:
            await pilot.press(key)
            await settle(app, pilot)
            heights.append(plot.size.height)
            virtual.append(body.virtual_size.height)
        assert set(heights) == {12}, heights
        assert len(set(virtual)) == 1, f"the page grew while scrolling: {virtual}"
        # Everything below the chart can still be reached
        await pilot.press("end")
        await settle(app, pilot)
        leeches = screen.query_one("#stats-leeches")
        assert body.region.y <= leeches.region.y < body.region.bottom


@pytest.mark.slow  # a Pilot app (the fast loop keeps test_review_stats' stats screen)
async def test_the_calendar_has_as_many_weeks_as_palace_stats(tmp_path):
    app = PalaceApp(tiny_palace(tmp_path))
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("s")
        await settle(app, pilot)
        assert app.screen.weeks == HEATMAP_WEEKS
        heatmap = app.screen.query_one("#stats-heatmap")
        assert f"last {HEATMAP_WEEKS} weeks" in str(heatmap.render())
        assert heatmap.region.right <= 80
