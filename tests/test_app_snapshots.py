"""Snapshots of the map, a room and a card (fixed size, the tiny fixed palace, a fresh home).

Update after an intended change of the look: `pytest tests/test_app_snapshots.py --snapshot-update`
and look at the report before committing.
"""

from __future__ import annotations

import pytest
from test_app_support import tiny_palace

from palace.app import PalaceApp


@pytest.fixture
def app(tmp_path) -> PalaceApp:
    return PalaceApp(tiny_palace(tmp_path))


async def _settle(pilot) -> None:
    # progress, live source: wait until every worker has drawn its result
    await pilot.app.workers.wait_for_complete()
    await pilot.pause()
    await pilot.app.workers.wait_for_complete()
    await pilot.pause()


@pytest.mark.slow  # Pilot: a second test of the map screen (the map's own test stays fast); CI runs it
def test_map_snapshot(app, snap_compare):
    async def progress_shown(pilot) -> None:
        # the review progress arrives from a worker started after the first paint
        from palace.screens.map import RoomBox

        for _ in range(200):
            await _settle(pilot)
            boxes = pilot.app.screen.query(RoomBox)
            if boxes and all("due 0" in str(b.query_one(".progress").render()) for b in boxes):
                return
        raise AssertionError("the map never showed its review progress")

    assert snap_compare(app, terminal_size=(80, 24), run_before=progress_shown)


@pytest.mark.slow  # a Pilot snapshot (CI runs all three)
def test_room_snapshot(app, snap_compare):
    assert snap_compare(app, press=["3"], terminal_size=(80, 24), run_before=_settle)


@pytest.mark.slow  # a Pilot snapshot (CI runs all three)
def test_card_snapshot_with_live_code(app, snap_compare):
    async def open_card(pilot) -> None:
        from palace.widgets.code_view import CodeView

        pilot.app.open_card("stone.first")
        # The live source arrives from a thread: scroll only once every code view holds it,
        # then let the scroll finish, so the picture never catches a half-laid-out card.
        for _ in range(200):
            await _settle(pilot)
            views = pilot.app.screen.query(CodeView)
            # the source has arrived and has been laid out: every line inside the border
            if views and all(v.source is not None
                             and v.size.height >= len(v.source.splitlines()) for v in views):
                break
        else:
            heights = [(view.ref, view.size.height) for view in views]
            raise AssertionError(f"the live source never appeared whole on the card: {heights}")
        # Scroll to the live code and the prompts. The code view may still grow after its
        # source arrives (layout runs on a later refresh), so "end" can land short of the new
        # bottom: press it until the card sits at its bottom twice in a row.
        from textual.containers import VerticalScroll

        card = pilot.app.screen.query_one("#card", VerticalScroll)
        at_bottom = 0
        for _ in range(50):
            await pilot.press("end")
            await _settle(pilot)
            await pilot.wait_for_scheduled_animations()
            await _settle(pilot)
            at_bottom = at_bottom + 1 if card.max_scroll_y > 0 and card.scroll_y == card.max_scroll_y else 0
            if at_bottom == 2:
                break
        assert at_bottom == 2, "the card never settled at its bottom"

    assert snap_compare(app, terminal_size=(100, 32), run_before=open_card)
