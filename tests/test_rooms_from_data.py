"""Rooms follow content/palace.toml: a sixth room (its TOML, a demos module and a predictions
module in the test package tests/sixth_room/) is on the map with its number key, arrows and
turn, walks from room 5, runs its demos from the card and from `palace demo 6`, and asks its
predict prompt. The five-room map keeps today's route and keys."""

from __future__ import annotations

import pytest
from test_app_support import ROOMS, write_palace
from textual.widgets import OptionList

from palace import content as content_module
from palace.app import PalaceApp
from palace.cli import main
from palace.content import clear_cache, load_palace
from palace.demos import room_modules
from palace.screens.map import MapScreen, RoomBox, neighbours, route_cells
from palace.screens.room import RoomScreen

SIXTH = '''id = "mirror-hall"
name = "Mirror Hall"
number = 6
topic = "A room added by a test: its own demos and predictions"
intro = "The sixth room of the route."
demos = "sixth_room.demos"

[[cards]]
id = "mirror-hall.twin-mirror"
object = "Twin mirror"
concept = "Discount twice"
story = "Two mirrors face each other; each reflection is a little dimmer."
meaning = "Discounting twice multiplies by gamma twice."
why = "Because rewards two steps away count gamma squared."
demo = "sixth_room.demos:echo"

  [[cards.prompts]]
  id = "mirror-hall.twin-mirror.gamma-squared"
  kind = "predict"
  question = "What is 0.9 squared, rounded to two places?"
  compute = "sixth_room.predictions:mirrored_discount"
'''


@pytest.fixture
def six_rooms(tmp_path, monkeypatch):
    """The app tests' tiny palace with a sixth room; content_root() points at it, so the CLI
    (`palace demo`) and the card's `palace demo …` line see six rooms too."""
    root = write_palace(tmp_path)
    ids = ", ".join(f'"{room_id}"' for room_id, _, _ in ROOMS)
    (root / "palace.toml").write_text(f'title = "Six Rooms"\nrooms = [{ids}, "mirror-hall"]\n',
                                      encoding="utf-8")
    (root / "rooms" / "mirror-hall.toml").write_text(SIXTH, encoding="utf-8")
    monkeypatch.setattr(content_module, "CODE_PACKAGES",
                        (*content_module.CODE_PACKAGES, "sixth_room"))
    monkeypatch.setattr(content_module, "content_root", lambda: root)
    clear_cache()
    yield load_palace(root)
    clear_cache()


def test_the_route_of_five_is_todays_map():
    """Rooms 1 → 2 → 3 along the top, then 4 → 5 back along the bottom, and the same arrow
    walks as the hand-drawn map had."""
    assert route_cells(5) == {1: (0, 0), 2: (0, 1), 3: (0, 2), 4: (1, 2), 5: (1, 1)}
    assert neighbours(route_cells(5)) == {
        "right": {1: 2, 2: 3, 5: 4}, "left": {2: 1, 3: 2, 4: 5},
        "down": {1: 5, 2: 5, 3: 4}, "up": {4: 3, 5: 2}}
    assert route_cells(7)[7] == (2, 0)  # a third row starts on the left again
    assert neighbours(route_cells(6))["left"][5] == 6 and neighbours(route_cells(6))["up"][6] == 1


def test_a_sixth_room_loads_with_its_demos_module(six_rooms):
    assert [room.number for room in six_rooms.rooms] == [1, 2, 3, 4, 5, 6]
    assert room_modules(six_rooms)["mirror-hall"] == "sixth_room.demos"
    assert room_modules()["drawing-table"] == "palace.demos.drawing_table"  # the default
    assert list(room_modules()) == [room.id for room in six_rooms.rooms]


# 100x32 is a second Pilot app of the same walk: slow (CI runs it); 80x24 stays in the fast loop
@pytest.mark.slow  # a Pilot walk, ~3.5 CPU-s (the sixth room's demos and prompts stay fast)
@pytest.mark.parametrize("size", [(80, 24), (100, 32)])
async def test_the_map_shows_six_rooms_and_walks_them(six_rooms, size):
    app = PalaceApp(six_rooms)
    async with app.run_test(size=size) as pilot:
        await app.workers.wait_for_complete()
        await pilot.pause()
        boxes = list(app.screen.query(RoomBox))
        assert sorted(box.room.number for box in boxes) == [1, 2, 3, 4, 5, 6]
        for box in boxes:  # whole, above the footer, and apart
            assert box.region.right <= size[0] and box.region.bottom <= size[1] - 1
            assert box.region.height >= 5, box.region
            assert not any(box.region.overlaps(o.region) for o in boxes if o is not box)
        title = str(app.screen.query_one("#map-title").render())
        assert "press 1–6" in title
        arrows = [str(a.render()) for a in app.screen.query(".arrow")]
        assert arrows == ["─▶", "─▶", "◀─", "◀─"]
        assert len(app.screen.query(".turn")) == 1
        await pilot.press("right", "right", "down", "left", "left")  # 1 2 3, 4, 5, 6
        assert app.screen.focused.room.number == 6
        await pilot.press("up")  # room 6 sits below room 1
        assert app.screen.focused.room.number == 1
        await pilot.press("6")
        assert isinstance(app.screen, RoomScreen) and app.screen.room.number == 6
        await pilot.press("escape", "5")
        await pilot.pause()
        await pilot.press("right")  # the room screen walks on to the sixth
        await pilot.pause()
        assert isinstance(app.screen, RoomScreen) and app.screen.room_id == "mirror-hall"
        await pilot.pause()
        objects = app.screen.query_one("#objects", OptionList)
        assert objects.option_count == 1
        line = str(app.screen.query_one("#object-ids").render())
        assert "palace demo 6 echo" in line


@pytest.mark.slow  # a Pilot app (the sixth room's demos and prompts stay fast)
async def test_help_lists_the_number_keys_of_the_rooms_there_are(six_rooms, tmp_path):
    from palace.screens.help import screen_keys

    app = PalaceApp(six_rooms)
    async with app.run_test(size=(100, 32)) as pilot:
        await pilot.pause()
        keys = [key for key, _, _ in screen_keys(app.screen)]
        assert "6" in keys and "7" not in keys
    five = PalaceApp(load_palace(write_palace(tmp_path / "five")))
    async with five.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        assert "6" not in [key for key, _, _ in screen_keys(five.screen)]
        await pilot.press("6")  # no sixth room: the map stays
        assert isinstance(five.screen, MapScreen)


def test_palace_demo_runs_the_sixth_rooms_demos(six_rooms, capsys):
    assert main(["demo", "--list", "--width", "100"]) == 0
    out = capsys.readouterr().out
    assert "6 mirror-hall — Mirror Hall" in out and "echo  Echo a word" in out
    assert main(["demo", "6", "echo", "word=glass", "times=3", "--width", "80"]) == 0
    assert "glass glass glass" in capsys.readouterr().out
    assert main(["demo", "7"]) == 2
    assert "unknown room '7'; rooms: 1 drawing-table" in capsys.readouterr().err


def test_the_sixth_rooms_predict_prompt_is_asked_and_graded(six_rooms):
    from palace.review import graders
    from palace.review.session import prepare

    prompt = six_rooms.prompt("mirror-hall.twin-mirror.gamma-squared")
    view = prepare(six_rooms, prompt)
    assert view.problem == "" and view.grade_context["expected_value"] == 0.81
    assert graders.grade(prompt, "0.81", **view.grade_context).right
    assert not graders.grade(prompt, "0.9", **view.grade_context).right


def test_a_demos_module_outside_the_project_is_refused(six_rooms, tmp_path):
    from palace.content import ContentError

    root = write_palace(tmp_path / "bad")
    room = root / "rooms" / "stone.toml"
    room.write_text(room.read_text(encoding="utf-8").replace(
        'number = 4', 'number = 4\ndemos = "os.path"'), encoding="utf-8")
    with pytest.raises(ContentError, match=r"stone\.toml:\d+: room stone: demos 'os\.path' must "
                       r"be a module inside the project's packages"):
        load_palace(root)
