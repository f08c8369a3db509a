"""The real palace (content/ over the real dqn/ code), walked like a learner would.

Every room opens; every card of the first room shows its live code and its demo runs in the TUI
and draws a result.
"""

from __future__ import annotations

import pytest
from textual.widgets import OptionList

from palace.app import PalaceApp
from palace.screens.card import CardScreen
from palace.screens.room import RoomScreen
from palace.widgets.code_view import CodeView
from palace.widgets.demo_panel import DemoPanel

pytestmark = pytest.mark.slow  # the real content over the real dqn code: torch, envs, demos


async def _settle(app: PalaceApp, pilot) -> None:
    for _ in range(3):
        await app.workers.wait_for_complete()
        await pilot.pause()


async def test_every_room_of_the_real_palace_opens_from_the_map():
    app = PalaceApp()
    async with app.run_test(size=(80, 24)) as pilot:
        assert [room.number for room in app.rooms] == list(range(1, len(app.rooms) + 1))
        assert len(app.rooms) >= 5
        for room in app.rooms:
            await pilot.press(str(room.number))
            assert isinstance(app.screen, RoomScreen) and app.screen.room_id == room.id
            objects = app.screen.query_one("#objects", OptionList)
            assert objects.option_count == len(room.cards) >= 6
            await pilot.press("escape")


async def test_every_card_of_the_first_room_shows_live_code_and_runs_its_demo():
    app = PalaceApp()
    async with app.run_test(size=(100, 32)) as pilot:
        await pilot.press("1")
        room = app.screen.room
        for index, card in enumerate(room.cards):
            app.screen.query_one("#objects", OptionList).highlighted = index
            await pilot.press("enter")
            await _settle(app, pilot)
            assert isinstance(app.screen, CardScreen) and app.screen.card_id == card.id
            for view in app.screen.query(CodeView):
                assert view.source, f"{card.id}: no live source for {view.ref}"
            if card.demo:
                panel = app.screen.query_one(DemoPanel)
                await pilot.press("d")
                await _settle(app, pilot)
                assert panel.state == "done", f"{card.id}: {panel.last_error}"
                assert panel.query_one("#demo-results").children, f"{card.id}: no results drawn"
            await pilot.press("escape")
            assert isinstance(app.screen, RoomScreen)
