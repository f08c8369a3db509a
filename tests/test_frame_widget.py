"""FrameView: fits and centres the picture, repaints only the cell rows that changed."""

from __future__ import annotations

import numpy as np
from textual.app import App, ComposeResult

from palace.widgets.frame import FrameView


class FrameApp(App):
    def __init__(self, pixels: np.ndarray, **kwargs) -> None:
        super().__init__()
        self.pixels = pixels
        self.kwargs = kwargs

    def compose(self) -> ComposeResult:
        yield FrameView(self.pixels, id="frame", **self.kwargs)


def _line_colours(view: FrameView, y: int) -> list[tuple]:
    """(text, upper pixel's colour) of each run of picture cells: `▀` in the upper colour on the
    lower one, or spaces on one colour where both pixels are that colour."""
    strip = view.render_line(y)
    cols, _rows, left, _top = view._layout
    out, x = [], 0
    for seg in strip:
        if left <= x < left + cols:
            colour = seg.style.color if seg.text.strip() else seg.style.bgcolor
            out.append((seg.text, colour and tuple(colour.get_truecolor())))
        x += seg.cell_length
    return out


def _picture_cells(view: FrameView, y: int) -> int:
    return sum(len(text) for text, _ in _line_colours(view, y))


async def test_picture_is_scaled_to_fit_and_centred():
    pixels = np.zeros((84, 84), dtype=np.uint8)
    pixels[:42] = 255  # upper half white
    app = FrameApp(pixels)
    async with app.run_test(size=(80, 24)) as pilot:
        view = app.query_one(FrameView)
        await pilot.pause()
        cols, rows = view.image_cells
        assert (cols, rows) == (48, 24)  # 84×84 dots fit 24 rows (48 dots) tall, square
        assert view.render_line(0).cell_length == 80
        assert view._layout[2] == (80 - 48) // 2 and _picture_cells(view, 0) == 48
        assert _line_colours(view, 0) == [(" " * 48, (255, 255, 255))]  # one flat run
        assert _line_colours(view, 23) == [(" " * 48, (0, 0, 0))]
        margin = view.render_line(0)._segments[0]
        assert margin.text == " " * 16 and margin.style.bgcolor.get_truecolor() != (255, 255, 255)


async def test_update_repaints_only_changed_rows():
    pixels = np.zeros((64, 64, 3), dtype=np.uint8)
    app = FrameApp(pixels)
    async with app.run_test(size=(64, 32)) as pilot:
        view = app.query_one(FrameView)
        await pilot.pause()
        assert view.image_cells == (64, 32)
        moved = pixels.copy()
        moved[10:12, 5:9] = (236, 236, 236)  # a ball in pixel rows 10-11 → cell row 5
        view.update(moved)
        assert view.rows_repainted == 1
        assert any(c == (236, 236, 236) for _, c in _line_colours(view, 5))
        view.update(moved)
        assert view.rows_repainted == 0


async def test_resize_redraws_at_the_new_size():
    pixels = np.full((210, 160, 3), 90, dtype=np.uint8)
    app = FrameApp(pixels, pixel_aspect=1.0)
    async with app.run_test(size=(120, 40)) as pilot:
        view = app.query_one(FrameView)
        await pilot.pause()
        assert view.image_cells == (61, 40)
        await pilot.resize_terminal(80, 24)
        await pilot.pause()
        assert view.image_cells == (37, 24)
        assert view.render_line(23).cell_length == 80


async def test_empty_view_draws_blank_lines():
    app = FrameApp(None)
    async with app.run_test(size=(40, 10)) as pilot:
        view = app.query_one(FrameView)
        await pilot.pause()
        assert view.image_cells == (0, 0)
        assert view.render_line(3).text == " " * 40
        view.update(np.zeros((4, 4), dtype=np.uint8))
        await pilot.pause()
        assert view.image_cells == (20, 10)


async def test_a_view_mounted_into_a_running_screen_draws_its_picture():
    app = FrameApp(None)
    async with app.run_test(size=(40, 12)) as pilot:
        late = FrameView(np.full((8, 8, 3), 200, dtype=np.uint8))
        late.styles.height = 4
        await app.screen.mount(late)
        await pilot.pause()
        assert _line_colours(late, 0) == [(" " * 8, (200, 200, 200))]
        assert late.image_cells == (8, 4)


async def test_cached_lines_follow_a_one_column_resize():
    pixels = np.full((20, 20, 3), 50, dtype=np.uint8)
    app = FrameApp(pixels)
    async with app.run_test(size=(41, 10)) as pilot:
        view = app.query_one(FrameView)
        await pilot.pause()
        assert view.render_line(4).cell_length == 41
        await pilot.resize_terminal(40, 10)  # same picture size, one column less around it
        await pilot.pause()
        assert view.image_cells == (20, 10)
        assert all(view.render_line(y).cell_length == 40 for y in range(10))
