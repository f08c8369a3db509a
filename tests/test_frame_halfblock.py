"""Half-block conversion: which pixel lands in which cell, run merging, scaling, sizes."""

from __future__ import annotations

import numpy as np
import pytest
from rich.color import Color, ColorSystem
from rich.console import Console

from palace import halfblock


def _rgb(style) -> tuple[tuple[int, int, int], tuple[int, int, int]]:
    return tuple(style.color.get_truecolor()), tuple(style.bgcolor.get_truecolor())


def test_upper_pixel_is_foreground_lower_is_background():
    pixels = np.zeros((2, 2, 3), dtype=np.uint8)
    pixels[0, 0] = (255, 0, 0)  # upper left: red
    pixels[1, 0] = (0, 0, 255)  # lower left: blue
    pixels[0, 1] = (0, 255, 0)  # upper right: green
    pixels[1, 1] = (10, 20, 30)
    rows = halfblock.to_rows(pixels)
    assert len(rows) == 1
    left, right = rows[0]
    assert left.text == right.text == "▀"
    assert _rgb(left.style) == ((255, 0, 0), (0, 0, 255))
    assert _rgb(right.style) == ((0, 255, 0), (10, 20, 30))


def test_gray_pixels_become_gray_cells():
    pixels = np.array([[7], [200]], dtype=np.uint8)
    (cell,), = halfblock.to_rows(pixels)
    assert _rgb(cell.style) == ((7, 7, 7), (200, 200, 200))


def test_equal_colour_pairs_merge_into_one_run_per_row():
    pixels = np.zeros((4, 6), dtype=np.uint8)
    pixels[0:2, 2:4] = 255  # a white block in the first cell row, columns 2-3
    rows = halfblock.to_rows(pixels)
    assert [len(r) for r in rows] == [3, 1]
    assert [s.text for s in rows[0]] == ["▀▀", "▀▀", "▀▀"]
    assert rows[1][0].text == "▀" * 6
    # runs never continue across a row boundary, even with the same colours
    assert sum(len(s.text) for r in rows for s in r) == 12


def test_flat_runs_can_be_spaces_on_their_colour_in_fewer_bytes():
    pixels = np.zeros((4, 40, 3), dtype=np.uint8)
    pixels[:, :] = (144, 72, 17)  # a flat court...
    pixels[0, 2:4] = (236, 236, 236)  # ...with a ball in the upper half of cells 2-3
    pairs = halfblock.pack_pairs(pixels)
    plain, spaced = halfblock.pairs_to_rows(pairs), halfblock.pairs_to_rows(pairs, True)
    assert [s.text for s in spaced[0]] == ["  ", "▀▀", " " * 36]
    assert [s.text for s in spaced[1]] == [" " * 40]
    # the ball's cells keep both colours; a flat cell is its colour as background only
    assert spaced[0][1].style == plain[0][1].style
    assert _rgb(plain[0][1].style) == ((236, 236, 236), (144, 72, 17))
    assert spaced[0][0].style.color is None
    assert tuple(spaced[0][0].style.bgcolor.get_truecolor()) == (144, 72, 17)
    # what a terminal (or a browser page) receives for the frame: clearly fewer bytes
    sent = [sum(len(s.style.render(s.text, color_system=ColorSystem.TRUECOLOR).encode())
                for row in rows for s in row) for rows in (plain, spaced)]
    assert sent[1] < 0.6 * sent[0]


def test_odd_height_pads_the_last_lower_half_black():
    pixels = np.full((3, 1), 100, dtype=np.uint8)
    rows = halfblock.to_rows(pixels)
    assert len(rows) == 2
    assert _rgb(rows[1][0].style) == ((100, 100, 100), (0, 0, 0))


def test_scaling_to_cells_uses_nearest_pixels():
    pixels = np.zeros((4, 4), dtype=np.uint8)
    pixels[:, 2:] = 255  # right half white
    rows = halfblock.to_rows(pixels, cols=2, rows=1)
    assert len(rows) == 1 and [s.text for s in rows[0]] == ["▀", "▀"]
    assert _rgb(rows[0][0].style)[0] == (0, 0, 0)
    assert _rgb(rows[0][1].style)[0] == (255, 255, 255)
    big = halfblock.to_rows(pixels, cols=8, rows=4)
    assert len(big) == 4 and all(sum(len(s.text) for s in r) == 8 for r in big)


@pytest.mark.parametrize(
    ("shape", "box", "aspect", "expected"),
    [
        ((210, 160), (160, 105), 1.0, (160, 105)),  # full size fits exactly
        ((210, 160), (100, 32), 1.0, (49, 32)),  # height-bound
        ((84, 84), (200, 10), 1.0, (20, 10)),
        ((84, 84), (20, 100), 1.0, (20, 10)),  # width-bound
        ((210, 160), (200, 50), 1.75, (133, 50)),  # wide Atari pixels
    ],
)
def test_fit_cells_keeps_the_shape_inside_the_box(shape, box, aspect, expected):
    cols, rows = halfblock.fit_cells(*shape, *box, pixel_aspect=aspect)
    assert (cols, rows) == expected
    assert cols <= box[0] and rows <= box[1]


def test_fit_cells_of_nothing_is_nothing():
    assert halfblock.fit_cells(10, 10, 0, 5) == (0, 0)


def test_bad_arrays_are_refused_with_the_reason():
    with pytest.raises(ValueError, match="uint8"):
        halfblock.to_rows(np.zeros((2, 2), dtype=np.float32))
    with pytest.raises(ValueError, match=r"\(H, W\)"):
        halfblock.to_rows(np.zeros((2, 2, 4), dtype=np.uint8))


def test_style_cache_returns_the_same_style_object():
    pair = (0x112233 << 24) | 0x445566
    assert halfblock.pair_style(pair) is halfblock.pair_style(pair)
    assert halfblock.pair_style(pair).color == Color.from_rgb(0x11, 0x22, 0x33)


def test_rich_renderable_prints_rows_of_half_blocks_within_width():
    console = Console(width=40, color_system="truecolor", record=True, file=open("/dev/null", "w"))
    pixels = np.zeros((20, 100, 3), dtype=np.uint8)
    console.print(halfblock.HalfBlockImage(pixels))
    lines = console.export_text().splitlines()
    assert len(lines) == 4  # 100 wide shrunk to 40 cols → 8 px tall → 4 cell rows
    assert all(line == "▀" * 40 for line in lines)
    console.print(halfblock.HalfBlockImage(pixels, width=10))
    assert console.export_text().splitlines() == ["▀" * 10]
