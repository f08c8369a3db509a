"""Help (?) generated from each screen's keys, the command palette, and resizing."""

from __future__ import annotations

import pytest
from test_app_support import press_and_settle, settle, tiny_palace
from textual.command import CommandList

from palace.app import PalaceApp
from palace.screens.card import CardScreen
from palace.screens.help import HelpScreen
from palace.screens.map import RoomBox
from palace.screens.room import RoomScreen


@pytest.fixture
def app(tmp_path) -> PalaceApp:
    return PalaceApp(tiny_palace(tmp_path))




async def test_help_lists_every_key_of_the_screen_and_its_rows_press_them(app):
    async with app.run_test(size=(80, 24)) as pilot:
        await settle(app, pilot)
        await press_and_settle(app, pilot, "question_mark")
        assert isinstance(app.screen, HelpScreen)
        keys = [key for _, _, key in app.screen.keys]
        for key in ["1", "2", "3", "4", "5", "enter", "left", "right", "up", "down", "r", "p",
                    "w", "s", "question_mark", "q"]:
            assert key in keys
        # choose "Room 3" in the help table: help closes and the key is pressed on the map
        table = app.screen.query_one("#help-keys")
        table.move_cursor(row=keys.index("3"))
        await press_and_settle(app, pilot, "enter")
        assert isinstance(app.screen, RoomScreen) and app.screen.room.number == 3
        await press_and_settle(app, pilot, "question_mark")
        room_keys = [key for _, _, key in app.screen.keys]
        assert room_keys[:3] == ["enter", "left", "right"] and "r" in room_keys
        await press_and_settle(app, pilot, "escape")
        assert isinstance(app.screen, RoomScreen)
        await press_and_settle(app, pilot, "enter", "question_mark")
        card_help = app.screen.keys
        assert {key for _, _, key in card_help} >= {"n", "b", "d", "r", "escape"}
        assert ("d", "Run the experiment with the values typed", "d") in card_help


async def test_command_palette_finds_a_card_by_its_object(app):
    async with app.run_test(size=(100, 32)) as pilot:
        await settle(app, pilot)
        await press_and_settle(app, pilot, "ctrl+p")
        await pilot.press(*"Mirror 4")
        for _ in range(100):  # the palette searches in the background
            await pilot.pause(0.05)
            hits = app.screen.query(CommandList)
            if hits and hits.first().option_count and "Mirror 4" in str(
                hits.first().get_option_at_index(0).prompt
            ):
                break
        await press_and_settle(app, pilot, "enter")
        assert isinstance(app.screen, CardScreen) and app.screen.card_id == "stone.second"


@pytest.mark.slow  # a Pilot app (the fast loop keeps the help list and one palette search)
async def test_command_palette_offers_rooms_review_play_stats(app):
    from palace.screens.palette import PalaceCommands

    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        provider = PalaceCommands(app.screen)
        shown = [hit.text async for hit in provider.discover()]
        assert shown[:4] == ["Review: what is due", "Play Pong", "Watch the agent play Pong",
                             "Stats"]
        assert "Room 4: Stone" in shown
        found = [hit.text async for hit in provider.search("idea 2b")]
        assert found[0] == "Mirror 2 — Idea 2b"


@pytest.mark.slow  # a Pilot app (the fast loop keeps the help list and one palette search)
@pytest.mark.parametrize("size", [(80, 24), (120, 40)])
async def test_every_screen_fits_and_redraws_on_resize(app, size):
    async with app.run_test(size=size) as pilot:
        await settle(app, pilot)
        for box in app.screen.query(RoomBox):  # every room fully on screen
            region = box.region
            assert region.right <= size[0] and region.bottom <= size[1] - 1  # above the footer
        await pilot.press("1")
        await pilot.press("enter")
        await settle(app, pilot)
        other = (120, 40) if size == (80, 24) else (80, 24)
        await pilot.resize_terminal(*other)
        await pilot.pause()
        assert app.screen.size == other
        assert app.screen.query_one("#card").region.width == other[0]
        await pilot.press("escape", "escape")
        await pilot.pause()
        for box in app.screen.query(RoomBox):
            assert box.region.right <= other[0] and box.region.bottom <= other[1] - 1



@pytest.mark.parametrize(("mode", "listed", "absent"), [
    ("play", {"w", "s"}, {"plus", "minus"}),
    ("watch", {"plus", "minus"}, {"w", "s"}),
])
@pytest.mark.slow  # a Pilot app (the fast loop keeps the help list and one palette search)
async def test_pong_help_lists_only_the_keys_of_its_mode(app, mode, listed, absent):
    # Help reads the screen's check_action: the other mode's keys do nothing there, so they
    # are not offered (the footer hides them the same way).
    from palace.screens.help import screen_keys
    from palace.screens.play import PlayScreen

    async with app.run_test(size=(100, 32)):
        keys = {key for _, _, key in screen_keys(PlayScreen(mode=mode))}
    assert listed <= keys and not absent & keys
    assert {"q", "escape", "space", "r"} <= keys  # the keys of both modes stay


@pytest.mark.slow  # a Pilot app, ~1.4 CPU-s (the help list stays fast)
async def test_help_closed_before_it_is_mounted_leaves_the_app_running(app):
    # Enter then ? typed fast on a busy machine can close help before its table is mounted;
    # its on_mount then found no DataTable and the app died (NoMatches).
    async with app.run_test(size=(80, 24)) as pilot:
        await settle(app, pilot)
        below = app.screen
        app.push_screen(HelpScreen(below))
        app.pop_screen()
        await settle(app, pilot)
        assert app.screen is below
        await press_and_settle(app, pilot, "question_mark")
        assert isinstance(app.screen, HelpScreen)
