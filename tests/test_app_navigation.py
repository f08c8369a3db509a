"""Walking the palace with Pilot: map → rooms → cards, keys, help, palette, resizing."""

from __future__ import annotations

import pytest
from test_app_support import ROOMS, settle, tiny_palace
from test_app_support import press_and_settle as press
from textual.widgets import OptionList

from palace.app import PalaceApp
from palace.screens.card import CardScreen
from palace.screens.map import MapScreen, RoomBox
from palace.screens.room import RoomScreen
from palace.widgets.code_view import CodeView


@pytest.fixture
def app(tmp_path) -> PalaceApp:
    return PalaceApp(tiny_palace(tmp_path))


async def test_map_shows_the_five_rooms_in_route_order_with_their_progress(app):
    async with app.run_test(size=(80, 24)) as pilot:
        await settle(app, pilot)
        assert isinstance(app.screen, MapScreen)
        boxes = sorted(app.screen.query(RoomBox), key=lambda b: b.room.number)
        assert [b.border_title for b in boxes] == [
            "1 Drawing Table", "2 Drawing Compass", "3 Plumb Line", "4 Stone", "5 Stone Shaper",
        ]
        first = boxes[0]
        assert "2 objects" in str(first.query_one(".objects").render())
        # a fresh palace: nothing reviewed, every prompt new, mastery unknown
        assert str(first.query_one(".progress").render()) == "due 0 · new 2\nmastery —"
        assert app.screen.focused is first


@pytest.mark.slow  # a Pilot walk (the fast loop keeps the map, room and card tests here)
@pytest.mark.parametrize("number", range(1, len(ROOMS) + 1))
async def test_number_keys_open_each_room_and_escape_returns(app, number):
    async with app.run_test(size=(80, 24)) as pilot:
        await settle(app, pilot)
        await press(app, pilot, str(number))
        assert isinstance(app.screen, RoomScreen)
        assert app.screen.room.number == number
        await press(app, pilot, "escape")
        assert isinstance(app.screen, MapScreen)


@pytest.mark.slow  # a Pilot walk (the fast loop keeps the map, room and card tests here)
async def test_arrows_walk_the_winding_route_and_enter_opens(app):
    async with app.run_test(size=(80, 24)) as pilot:
        await settle(app, pilot)
        await press(app, pilot, "right", "right")  # 1 → 2 → 3 along the top
        assert app.screen.focused.room.number == 3
        await press(app, pilot, "down")  # the route turns down to 4
        assert app.screen.focused.room.number == 4
        await press(app, pilot, "left")  # and comes back to 5
        assert app.screen.focused.room.number == 5
        await press(app, pilot, "up", "left")  # 5 sits below 2
        assert app.screen.focused.room.number == 1
        await press(app, pilot, "right", "enter")
        assert isinstance(app.screen, RoomScreen) and app.screen.room.number == 2


@pytest.mark.slow  # a Pilot walk, ~2.4 CPU-s (test_app_map_room keeps the room screen fast)
async def test_a_room_lists_its_objects_and_walks_to_its_neighbours(app):
    async with app.run_test(size=(80, 24)) as pilot:
        await settle(app, pilot)
        await press(app, pilot, "1")
        objects = app.screen.query_one("#objects", OptionList)
        labels = [str(objects.get_option_at_index(i).prompt) for i in range(objects.option_count)]
        assert labels == ["1. Lantern 1 — Idea 1a", "2. Mirror 1 — Idea 1b"]
        await press(app, pilot, "left")  # no room before the first: stays, says so
        assert app.screen.room.number == 1
        await press(app, pilot, "right", "right")
        assert app.screen.room.number == 3
        await press(app, pilot, "escape")  # ←/→ replace the room, so Escape is straight back to the map
        assert isinstance(app.screen, MapScreen)


@pytest.mark.slow  # a Pilot walk, ~3.7 CPU-s (test_app_card_keys keeps the card screen fast)
async def test_every_card_of_a_room_opens_with_story_first_and_its_live_code(app):
    async with app.run_test(size=(80, 24)) as pilot:
        await settle(app, pilot)
        await press(app, pilot, "1")
        room = app.screen.room
        for index, card in enumerate(room.cards):
            objects = app.screen.query_one("#objects", OptionList)
            objects.highlighted = index
            await press(app, pilot, "enter")
            assert isinstance(app.screen, CardScreen) and app.screen.card_id == card.id
            titles = [str(w.render()) for w in app.screen.query(".section-title")]
            assert titles[:3] == ["The scene — picture it", "What it means", "Why DQN needs it"]
            views = list(app.screen.query(CodeView))
            assert [v.ref for v in views] == list(card.code)
            for view in views:
                assert view.source is not None and "def exponential_epsilon(" in view.source
            await press(app, pilot, "escape")
            assert isinstance(app.screen, RoomScreen)


@pytest.mark.slow  # a Pilot walk (the fast loop keeps the map, room and card tests here)
async def test_n_and_b_walk_objects_across_rooms(app):
    async with app.run_test(size=(80, 24)) as pilot:
        await settle(app, pilot)
        app.open_card("drawing-table.second")
        await settle(app, pilot)
        await press(app, pilot, "n")
        assert app.screen.card_id == "drawing-compass.first"  # into the next room
        await press(app, pilot, "b", "b")
        assert app.screen.card_id == "drawing-table.first"
        await press(app, pilot, "b")  # the first object of the palace: stays
        assert app.screen.card_id == "drawing-table.first"


@pytest.mark.slow  # a Pilot walk (the fast loop keeps the map, room and card tests here)
async def test_walking_out_of_a_room_moves_the_room_behind_the_card_too(app):
    async with app.run_test(size=(80, 24)) as pilot:
        await settle(app, pilot)
        await press(app, pilot, "1", "down", "enter")
        assert app.screen.card_id == "drawing-table.second"
        await press(app, pilot, "n")  # the new card's live source and the rooms' marks load first
        assert app.screen.card_id == "drawing-compass.first"
        await press(app, pilot, "escape")
        assert isinstance(app.screen, RoomScreen) and app.screen.room_id == "drawing-compass"
        await press(app, pilot, "escape")
        assert isinstance(app.screen, MapScreen)


@pytest.mark.slow  # a Pilot walk (the fast loop keeps the map, room and card tests here)
async def test_q_quits_from_the_map(app):
    async with app.run_test(size=(80, 24)) as pilot:
        await settle(app, pilot)
        await pilot.press("q")
        await pilot.pause()
        assert not app.is_running


@pytest.mark.slow  # a Pilot walk (the fast loop keeps the map, room and card tests here)
async def test_square_brackets_in_content_show_as_written_not_as_markup(app):
    async with app.run_test(size=(100, 32)) as pilot:
        await settle(app, pilot)
        await press(app, pilot, "5")
        objects = app.screen.query_one("#objects", OptionList)
        shown = [objects.render_line(y).text for y in range(objects.size.height)]
        assert any("2. Mirror 5 — Q[s][a] and smoothed[t]" in line for line in shown), shown
        objects.highlighted = 1
        await press(app, pilot, "enter")
        assert str(app.screen.query_one("#formula").render()) == "y[t] = Q[s][a]"
        assert "Q[s][a] and smoothed[t]" in str(app.screen.query_one("#card-title").render())
