"""The map's topics fit their boxes; a room names each object's card id and demo for the CLI;
`palace review` and `palace demo` take a room as 1, drawing-table or drawing_table."""

from __future__ import annotations

import pytest
from test_app_support import settle

from palace.app import PalaceApp
from palace.commands.demo import find_room
from palace.commands.review import review_scope
from palace.content import load_palace
from palace.screens.map import FittedText, fit_text


def test_fit_text_ends_a_cut_paragraph_with_an_ellipsis_at_a_word():
    topic = "The Q-network: a 4×84×84 state in, one Q-value per action out, and its twin"
    fitted = fit_text(topic, 20, 4).split("\n")
    assert len(fitted) == 4 and all(len(line) <= 20 for line in fitted)
    assert fitted[-1].endswith("…") and not fitted[-1].endswith(("and…", "its…", ",…"))
    assert fit_text("short topic", 20, 4) == "short topic"
    assert fit_text(topic, 0, 4) == ""


@pytest.mark.slow  # the real palace in a Pilot app at two sizes
@pytest.mark.parametrize("size", [(80, 24), (100, 32)])
async def test_every_topic_on_the_map_is_whole_or_ends_in_an_ellipsis(size):
    palace = load_palace()
    app = PalaceApp(palace)
    async with app.run_test(size=size) as pilot:
        await settle(app, pilot)
        topics = list(app.screen.query(FittedText))
        assert len(topics) == len(palace.rooms)
        for widget in topics:
            lines = [widget.render_line(y).text.rstrip() for y in range(widget.size.height)]
            shown = " ".join(" ".join(lines).split())
            full = " ".join(widget.full_text.split())
            assert shown == full or shown.endswith("…"), f"{full!r} cut as {shown!r}"
            assert all(len(line) <= widget.size.width for line in lines)
        footer = app.screen.query_one("Footer")
        quit_key = [k for k in footer.query("FooterKey") if k.key == "q"]
        assert quit_key, "the map's footer has no q"
        region = quit_key[0].region
        assert region.width >= len(" q Quit") and footer.region.contains_region(region), (
            "q Quit is cut off the footer")


async def test_a_room_shows_the_highlighted_objects_card_id_and_demo_command():
    palace = load_palace()
    app = PalaceApp(palace)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("1")
        await settle(app, pilot)
        await pilot.press("down", "down", "down")
        await settle(app, pilot)
        line = str(app.screen.query_one("#object-ids").render())
        card = palace.room(1).cards[3]
        assert f"card {card.id}" in line
        assert card.demo and f"palace demo 1 {card.demo.partition(':')[2]}" in line


@pytest.mark.parametrize("typed", ["1", "drawing-table", "drawing_table", "Drawing_Table"])
def test_a_room_may_be_typed_as_number_id_or_python_name(typed):
    assert find_room(typed)[1] == "drawing-table"
    assert review_scope(load_palace(), typed) == "drawing-table"


def test_a_card_id_may_be_typed_with_underscores_and_unknown_text_is_left_for_the_error():
    palace = load_palace()
    assert review_scope(palace, "drawing_table.hopscotch") == "drawing-table.hopscotch"
    assert review_scope(palace, "no_such_room") == "no_such_room"
    with pytest.raises(Exception, match="unknown room"):
        find_room("drawing__table")


@pytest.mark.slow  # ~1 CPU-s of real Pong; the room-name parsing test above stays fast (and test_cli_demo runs demos)
def test_palace_demo_runs_a_room_named_the_python_way(capsys):
    from palace.cli import main

    assert main(["demo", "drawing_table", "action_space"]) == 0
    assert "NOOP" in capsys.readouterr().out
