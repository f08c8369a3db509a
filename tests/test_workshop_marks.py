"""Workshop passes shown where a learner looks: the map's room tiles and the room's object list
(the real palace, real SQLite, Pilot), whole at 80x24 and 100x32."""

from __future__ import annotations

import pytest
from test_app_support import settle

from palace.app import PalaceApp
from palace.content import load_palace
from palace.screens.map import ObjectsLine, RoomBox, objects_line
from palace.screens.room import RoomScreen
from palace.workshop.model import load_exercises
from palace.workshop.progress import record_check, workshop_mark

CARD = "plumb-line.slot-machines"  # pl-sample and pl-sample-newest


def test_the_mark_says_how_many_have_passed():
    assert workshop_mark(None) == "" and workshop_mark((0, 0)) == ""
    assert workshop_mark((1, 3)) == "workshop 1/3"
    assert workshop_mark((2, 2)) == "workshop 2/2 ✓"
    assert workshop_mark((1, 3), short=True) == "⚒ 1/3"
    assert objects_line(10, (1, 3), 30) == "10 objects · workshop 1/3"
    assert objects_line(10, (1, 3), 20) == "10 objects · ⚒ 1/3"  # a narrow tile
    assert objects_line(10, (1, 3), 12) == "10 objects"  # no room: the count alone
    assert objects_line(1, None, 30) == "1 object"


# Pilot: a second test of the map and room screens (~1.7 CPU-s at 80x24): slow at both sizes
# (CI runs it); the fast loop keeps the map's and the room's own tests and the mark's text below.
@pytest.mark.slow
@pytest.mark.parametrize("size", [(80, 24), (100, 32)])
async def test_map_tiles_and_the_room_list_show_workshop_passes(size):
    mine = sorted(e.id for e in load_exercises() if e.card == CARD)
    assert len(mine) == 2
    total = sum(1 for e in load_exercises() if e.room == "plumb-line")
    for exercise_id in mine:
        record_check(exercise_id, True, [1, 2], now=1_700_000_000.0)
    record_check("pl-greedy-inverted", False, [1], now=1_700_000_000.0)  # failing: not a pass
    app = PalaceApp(load_palace())
    async with app.run_test(size=size) as pilot:
        await settle(app, pilot)
        box = next(b for b in app.screen.query(RoomBox) if b.room.id == "plumb-line")
        line = str(box.query_one(ObjectsLine).render())
        assert line.endswith(f"workshop 2/{total}") or line.endswith(f"⚒ 2/{total}"), line
        assert box.query_one(ObjectsLine).region.right <= box.region.right - 1  # inside the border
        other = next(b for b in app.screen.query(RoomBox) if b.room.id == "stone-shaper")
        assert str(other.query_one(ObjectsLine).render()).endswith(
            f"0/{sum(1 for e in load_exercises() if e.room == 'stone-shaper')}")
        await pilot.press("3")
        await settle(app, pilot)
        assert isinstance(app.screen, RoomScreen)
        objects = app.screen.query_one("#objects")
        prompts = {objects.get_option_at_index(i).id: str(objects.get_option_at_index(i).prompt)
                   for i in range(objects.option_count)}
        assert prompts[CARD].endswith("· workshop 2/2 ✓")
        krabs = next(e.card for e in load_exercises() if e.id == "pl-greedy-inverted")
        assert "· workshop 0/" in prompts[krabs]
        bare = [card for card, text in prompts.items()
                if card not in {e.card for e in load_exercises()}]
        assert bare and all("workshop" not in prompts[card] for card in bare)


@pytest.mark.slow  # a second Pilot app (CI runs it with the map tiles test)
async def test_a_pass_made_while_the_room_is_open_shows_when_it_comes_back():
    app = PalaceApp(load_palace())
    async with app.run_test(size=(100, 32)) as pilot:
        await settle(app, pilot)
        await pilot.press("3")
        await settle(app, pilot)
        objects = app.screen.query_one("#objects")
        assert str(objects.get_option(CARD).prompt).endswith("workshop 0/2")
        app.open_card(CARD)
        await settle(app, pilot)
        record_check("pl-sample", True, [1, 2], now=1_700_000_000.0)
        await pilot.press("escape")
        await settle(app, pilot)
        assert isinstance(app.screen, RoomScreen)
        assert str(app.screen.query_one("#objects").get_option(CARD).prompt).endswith("workshop 1/2")
