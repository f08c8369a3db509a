"""Walking the palace with Pilot: map → rooms → cards, keys, help, palette, resizing."""

from __future__ import annotations

import pytest
from test_app_support import tiny_palace
from textual.widgets import OptionList

from palace.app import PalaceApp
from palace.screens.card import CardScreen
from palace.screens.help import HelpScreen
from palace.screens.map import MapScreen, RoomBox
from palace.screens.room import RoomScreen
from palace.widgets.code_view import CodeView


@pytest.fixture
def app(tmp_path) -> PalaceApp:
    return PalaceApp(tiny_palace(tmp_path))


async def settle(app: PalaceApp, pilot) -> None:
    """Let workers (progress, live source, demos) finish and their results be drawn."""
    await app.workers.wait_for_complete()
    await pilot.pause()
    await app.workers.wait_for_complete()
    await pilot.pause()


async def test_map_shows_the_five_rooms_in_route_order_with_their_progress(app):
    async with app.run_test(size=(80, 24)) as pilot:
        await settle(app, pilot)
        assert isinstance(app.screen, MapScreen)
        boxes = sorted(app.screen.query(RoomBox), key=lambda b: b.room.number)
        assert [b.border_title for b in boxes] == [
            "1 · Drawing Table", "2 · Drawing Compass", "3 · Plumb Line", "4 · Stone",
            "5 · Stone Shaper",
        ]
        first = boxes[0]
        assert "2 objects" in str(first.query_one(".objects").render())
        # a fresh palace: nothing reviewed, every prompt new, mastery unknown
        assert str(first.query_one(".progress").render()) == "due 0 · new 2\nmastery —"
        assert app.screen.focused is first


@pytest.mark.parametrize("number", [1, 2, 3, 4, 5])
async def test_number_keys_open_each_room_and_escape_returns(app, number):
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press(str(number))
        assert isinstance(app.screen, RoomScreen)
        assert app.screen.room.number == number
        await pilot.press("escape")
        assert isinstance(app.screen, MapScreen)


async def test_arrows_walk_the_winding_route_and_enter_opens(app):
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("right", "right")  # 1 → 2 → 3 along the top
        assert app.screen.focused.room.number == 3
        await pilot.press("down")  # the route turns down to 4
        assert app.screen.focused.room.number == 4
        await pilot.press("left")  # and comes back to 5
        assert app.screen.focused.room.number == 5
        await pilot.press("up", "left")  # 5 sits below 2
        assert app.screen.focused.room.number == 1
        await pilot.press("right", "enter")
        assert isinstance(app.screen, RoomScreen) and app.screen.room.number == 2


async def test_a_room_lists_its_objects_and_walks_to_its_neighbours(app):
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("1")
        objects = app.screen.query_one("#objects", OptionList)
        labels = [str(objects.get_option_at_index(i).prompt) for i in range(objects.option_count)]
        assert labels == ["1. Lantern 1 — Idea 1a", "2. Mirror 1 — Idea 1b"]
        await pilot.press("left")  # no room before the first: stays, says so
        assert app.screen.room.number == 1
        await pilot.press("right", "right")
        assert app.screen.room.number == 3
        await pilot.press("escape")  # ←/→ replace the room, so Escape is straight back to the map
        assert isinstance(app.screen, MapScreen)


async def test_every_card_of_a_room_opens_with_story_first_and_its_live_code(app):
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("1")
        room = app.screen.room
        for index, card in enumerate(room.cards):
            objects = app.screen.query_one("#objects", OptionList)
            objects.highlighted = index
            await pilot.press("enter")
            await settle(app, pilot)
            assert isinstance(app.screen, CardScreen) and app.screen.card_id == card.id
            titles = [str(w.render()) for w in app.screen.query(".section-title")]
            assert titles[:3] == ["The scene — picture it", "What it means", "Why DQN needs it"]
            views = list(app.screen.query(CodeView))
            assert [v.ref for v in views] == list(card.code)
            for view in views:
                assert view.source is not None and "def exponential_epsilon(" in view.source
            await pilot.press("escape")
            assert isinstance(app.screen, RoomScreen)


async def test_n_and_b_walk_objects_across_rooms(app):
    async with app.run_test(size=(80, 24)) as pilot:
        app.open_card("drawing-table.second")
        await pilot.pause()
        await pilot.press("n")
        assert app.screen.card_id == "drawing-compass.first"  # into the next room
        await pilot.press("b", "b")
        assert app.screen.card_id == "drawing-table.first"
        await pilot.press("b")  # the first object of the palace: stays
        assert app.screen.card_id == "drawing-table.first"


async def test_missing_screens_give_a_notice_not_a_crash(app, monkeypatch):
    import palace.app as app_module

    monkeypatch.setattr(app_module, "REVIEW_SCREEN", "palace.screens.not_built:ReviewScreen")
    monkeypatch.setattr(app_module, "STATS_SCREEN", "palace.screens.not_built:StatsScreen")
    monkeypatch.setattr(app_module, "PLAY_SCREEN", "palace.screens.not_built:PlayScreen")
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("r", "p", "s")
        assert isinstance(app.screen, MapScreen)
        notices = [n.message for n in app._notifications]
        assert sum("not built yet" in m for m in notices) == 3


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


async def test_q_quits_from_the_map(app):
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("q")
        await pilot.pause()
        assert not app.is_running


async def test_help_lists_every_key_of_the_screen_and_its_rows_press_them(app):
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("question_mark")
        assert isinstance(app.screen, HelpScreen)
        keys = [key for _, _, key in app.screen.keys]
        for key in ["1", "2", "3", "4", "5", "enter", "left", "right", "up", "down", "r", "p",
                    "s", "question_mark", "q"]:
            assert key in keys
        # choose "Room 3" in the help table: help closes and the key is pressed on the map
        table = app.screen.query_one("#help-keys")
        table.move_cursor(row=keys.index("3"))
        await pilot.press("enter")
        await pilot.pause()
        assert isinstance(app.screen, RoomScreen) and app.screen.room.number == 3
        await pilot.press("question_mark")
        room_keys = [key for _, _, key in app.screen.keys]
        assert room_keys[:3] == ["enter", "left", "right"] and "r" in room_keys
        await pilot.press("escape")
        assert isinstance(app.screen, RoomScreen)
        await pilot.press("enter", "question_mark")
        card_help = app.screen.keys
        assert {key for _, _, key in card_help} >= {"n", "b", "d", "r", "escape"}
        assert ("d", "Run experiment", "d") in card_help


async def test_command_palette_finds_a_card_by_its_object(app):
    async with app.run_test(size=(100, 32)) as pilot:
        await pilot.press("ctrl+p")
        await pilot.pause()
        await pilot.press(*"Mirror 4")
        await pilot.pause(0.5)
        await pilot.press("enter")
        await pilot.pause()
        assert isinstance(app.screen, CardScreen) and app.screen.card_id == "stone.second"


async def test_command_palette_offers_rooms_review_play_stats(app):
    from palace.screens.palette import PalaceCommands

    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        provider = PalaceCommands(app.screen)
        shown = [hit.text async for hit in provider.discover()]
        assert shown[:3] == ["Review: what is due", "Play Pong", "Stats"]
        assert "Room 4: Stone" in shown
        found = [hit.text async for hit in provider.search("idea 2b")]
        assert found[0] == "Mirror 2 — Idea 2b"


@pytest.mark.parametrize("size", [(80, 24), (120, 40)])
async def test_every_screen_fits_and_redraws_on_resize(app, size):
    async with app.run_test(size=size) as pilot:
        await settle(app, pilot)
        for box in app.screen.query(RoomBox):  # all five rooms fully on screen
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
