"""`t` on a card with exercises opens the Workshop with that card's exercises (footer-visible,
whole at 80x24 and 100x32); on a card without exercises the key is neither shown nor bound."""

from __future__ import annotations

import pytest
from test_app_support import settle

from palace.app import PalaceApp
from palace.content import load_palace
from palace.screens.card import CardScreen
from palace.screens.workshop import WorkshopScreen
from palace.workshop.model import load_exercises

CARD = "stone.sad-worker"  # st-gradient-step and st-zero-grad


def footer_key(screen, key: str):
    footer = screen.query_one("Footer")
    found = [k for k in footer.query("FooterKey") if k.key == key]
    return (found[0], footer) if found else (None, footer)


# Pilot: a second test of the Workshop screen, on the real palace (~3.4-3.9 CPU-s at 80x24):
# slow at both sizes (CI runs it); the fast loop keeps test_workshop_screen's e on the map.
@pytest.mark.slow
@pytest.mark.parametrize("size", [(80, 24), (100, 32)])
async def test_t_on_a_card_opens_the_workshop_with_its_own_exercises(size):
    mine = [e.id for e in load_exercises() if e.card == CARD]
    assert len(mine) >= 2
    app = PalaceApp(load_palace())
    async with app.run_test(size=size) as pilot:
        await settle(app, pilot)
        app.open_card(CARD)
        await settle(app, pilot)
        assert isinstance(app.screen, CardScreen)
        key, footer = footer_key(app.screen, "t")
        assert key is not None, "the card's footer has no t"
        assert "Workshop" in key.description
        assert footer.region.contains_region(key.region), "t Workshop is cut off the footer"
        keys = list(footer.query("FooterKey"))
        palette = [k for k in keys if k.key == "ctrl+p"]
        edge = palette[0].region.x if palette else footer.region.right
        cut = [k.key for k in keys if k.key != "ctrl+p" and k.region.right > edge]
        assert not cut, f"footer keys cut off at {size}: {cut}"  # esc Back and ? Help too
        assert "t workshop" in str(app.screen.query_one("#card-title").content)
        await pilot.press("t")
        await settle(app, pilot)
        screen = app.screen
        assert isinstance(screen, WorkshopScreen)
        assert [e.id for e in screen.exercises] == mine
        assert CARD in screen.sub_title
        await pilot.press("down")  # the second of the card's exercises, then all of them
        chosen = screen.current.id
        await pilot.press("a")
        await settle(app, pilot)
        assert len(screen.exercises) == len(load_exercises()) and screen.current.id == chosen
        await pilot.press("escape")
        await settle(app, pilot)
        assert isinstance(app.screen, CardScreen) and app.screen.card_id == CARD


@pytest.mark.slow  # a Pilot app, ~2.2 CPU-s (CI runs it with t on a card with exercises)
async def test_a_card_without_exercises_has_no_workshop_key():
    cards = {e.card for e in load_exercises()}
    palace = load_palace()
    bare = next(c.id for c in palace.cards() if c.id not in cards)
    app = PalaceApp(palace)
    async with app.run_test(size=(100, 32)) as pilot:
        await settle(app, pilot)
        app.open_card(bare)
        await settle(app, pilot)
        assert footer_key(app.screen, "t")[0] is None
        assert "t workshop" not in str(app.screen.query_one("#card-title").content)
        await pilot.press("t")
        await settle(app, pilot)
        assert isinstance(app.screen, CardScreen)
