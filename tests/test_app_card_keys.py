"""The card's own keys: jumps to its sections, folded long code, Escape from a value box."""

from __future__ import annotations

import pytest
from test_app_support import settle, tiny_palace
from textual.containers import VerticalScroll

from palace.app import PalaceApp
from palace.content import load_palace
from palace.widgets.code_view import CodeView, lines_that_matter


async def test_jump_keys_bring_each_section_to_the_top(tmp_path):
    app = PalaceApp(tiny_palace(tmp_path))
    async with app.run_test(size=(80, 24)) as pilot:
        app.open_card("drawing-table.first")
        await settle(app, pilot)
        card = app.screen.query_one("#card", VerticalScroll)
        for key, target in [("p", "#section-prompts"), ("e", "#section-demo"),
                            ("c", "#section-code"), ("m", "#section-meaning"),
                            ("s", "#section-story")]:
            await pilot.press(key)
            await settle(app, pilot)
            title = app.screen.query_one(target)
            if card.scroll_y < card.max_scroll_y:  # the last section may not reach the top
                # at the top, below its one-line top margin
                assert title.region.y - card.region.y <= 1, f"{key}: {target} is not at the top"
            assert card.region.y <= title.region.y < card.region.bottom, f"{key}: {target} not shown"
        title = str(app.screen.query_one("#card-title").render())
        assert "card drawing-table.first" in title and "s story" in title and "p prompts" in title


@pytest.mark.slow  # the real palace in a Pilot app (the fast loop keeps the jump keys)
async def test_the_twins_card_folds_its_long_constructor_to_the_twins_lines():
    app = PalaceApp(load_palace())
    async with app.run_test(size=(100, 32)) as pilot:
        app.open_card("drawing-compass.twins")
        for _ in range(100):
            await settle(app, pilot)
            view = app.screen.query_one(CodeView)
            if view.source is not None:
                break
        source_lines = view.source.splitlines()
        assert len(source_lines) > 40
        assert view.folded and view.size.height < len(source_lines)
        shown = lines_that_matter(view.source, view.focus)
        text = [source_lines[n] for n in shown]
        assert any("self.q_target.load_state_dict(self.q_online.state_dict())" in t for t in text)
        assert not any("set_flush_denormal(True)" in t and "torch." in t for t in text[:6])
        await pilot.press("f")
        await settle(app, pilot)
        assert not view.folded and view.size.height >= len(source_lines)
        await pilot.press("f")
        await settle(app, pilot)
        assert view.folded


def test_a_short_source_or_one_with_nothing_to_focus_on_is_never_folded():
    short = "def f():\n    return 1\n"
    assert lines_that_matter(short, ["return"]) is None
    long = "def g():\n" + "".join(f"    x{n} = {n}\n" for n in range(60))
    assert lines_that_matter(long, []) is None
    assert lines_that_matter(long, ["nothing_here"]) is None
    shown = lines_that_matter(long, ["x30"])
    assert shown is not None and 0 in shown and 31 in shown and len(shown) < 10
