"""SteadyStatic: per-frame text lays the screen out only when its height may change."""

from __future__ import annotations

from textual.app import App, ComposeResult

from palace.widgets.steady import SteadyStatic, text_shape


class OneText(App):
    CSS = "SteadyStatic { width: 20; height: auto; }"

    def __init__(self, **kwargs) -> None:
        super().__init__()
        self.kwargs = kwargs

    def compose(self) -> ComposeResult:
        yield SteadyStatic("score 0", id="text", **self.kwargs)


def test_text_shape_counts_lines_and_cells():
    assert text_shape("ab\ncd", 2) == (2, True)
    assert text_shape("abc\nd", 2) == (2, False)
    assert text_shape("→←", 2) == (1, True)


async def test_same_shaped_text_needs_no_layout_and_other_heights_do():
    async with OneText().run_test(size=(40, 10)) as pilot:
        text = pilot.app.query_one("#text", SteadyStatic)
        await pilot.pause()
        before = text.layouts
        text.update("score 1")
        text.update("score 1")  # the same again: not even redrawn
        await pilot.pause()
        assert text.layouts == before
        assert str(text.render()) == "score 1"
        text.update("score 1\nPAUSED")  # one more line: a layout, and the widget grows
        await pilot.pause()
        assert text.layouts == before + 1 and text.size.height == 2
        text.update("a line much longer than twenty cells")  # it would wrap: a layout
        await pilot.pause()
        assert text.layouts == before + 2 and text.size.height == 2


async def test_min_interval_merges_updates_and_shows_the_latest():
    async with OneText(min_interval=0.3).run_test(size=(40, 10)) as pilot:
        text = pilot.app.query_one("#text", SteadyStatic)
        await pilot.pause()
        text.update("first")
        for n in range(5):
            text.update(f"later {n}")
        assert text.shown_text == "first"
        await pilot.pause(0.6)
        assert text.shown_text == "later 4" and str(text.render()) == "later 4"
