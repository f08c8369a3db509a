"""Arrays → half-block terminal cells.

One terminal cell shows two pixels stacked: the glyph `▀` painted with the upper pixel as its
foreground and the lower pixel as its background. A cell is about twice as tall as it is wide, so
a source pixel becomes a roughly square dot. Neighbouring cells with the same colour pair are
merged into one run, so a Pong frame (mostly flat background) is a few hundred segments instead
of 16 000, which is what keeps the frame widget fast.

Used by `palace.widgets.frame.FrameView` (the TUI) and by `HalfBlockImage` (`palace demo`).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from rich.color import Color
from rich.console import Console, ConsoleOptions
from rich.segment import Segment
from rich.style import Style

UPPER_HALF = "▀"

# Colour pair (upper << 24 | lower, each 0xRRGGBB) → Style. A game uses a handful of colours, so
# the cache stays small; it is bounded anyway in case someone streams noise through it.
_STYLE_CACHE: dict[int, Style] = {}
_STYLE_CACHE_LIMIT = 65_536
_FLAT_CACHE: dict[int, Style] = {}  # 0xRRGGBB → the Style of a one-colour cell (`flat_style`)


def pair_style(pair: int) -> Style:
    """The rich Style for one packed (upper, lower) colour pair, cached."""
    style = _STYLE_CACHE.get(pair)
    if style is None:
        upper, lower = pair >> 24, pair & 0xFFFFFF
        style = Style.from_color(
            Color.from_rgb(upper >> 16, (upper >> 8) & 0xFF, upper & 0xFF),
            Color.from_rgb(lower >> 16, (lower >> 8) & 0xFF, lower & 0xFF),
        )
        if len(_STYLE_CACHE) >= _STYLE_CACHE_LIMIT:
            _STYLE_CACHE.clear()
        _STYLE_CACHE[pair] = style
    return style


def check_pixels(pixels: np.ndarray) -> None:
    """Raises ValueError unless `pixels` is an (H, W) gray or (H, W, 3) RGB uint8 array."""
    if pixels.dtype != np.uint8:
        raise ValueError(f"half-block images need uint8 pixels, got {pixels.dtype}")
    if not (pixels.ndim == 2 or (pixels.ndim == 3 and pixels.shape[2] == 3)):
        raise ValueError(f"half-block images need an (H, W) or (H, W, 3) array, got {pixels.shape}")


def flat_style(colour: int) -> Style:
    """The Style of a cell whose two pixels are one colour (0xRRGGBB): a space on that background.

    It draws the same as `▀` in that colour on that colour, in a third of the text's bytes and
    with half the escape sequence (no foreground), which is what a browser page receives.
    """
    style = _FLAT_CACHE.get(colour)
    if style is None:
        style = Style.from_color(None, Color.from_rgb(colour >> 16, (colour >> 8) & 0xFF,
                                                      colour & 0xFF))
        if len(_FLAT_CACHE) >= _STYLE_CACHE_LIMIT:
            _FLAT_CACHE.clear()
        _FLAT_CACHE[colour] = style
    return style


def as_rgb(pixels: np.ndarray) -> np.ndarray:
    """An (H, W, 3) uint8 view of an (H, W) gray or (H, W, 3) RGB uint8 array."""
    check_pixels(pixels)
    if pixels.ndim == 2:
        return np.repeat(pixels[:, :, None], 3, axis=2)
    return pixels


def fit_cells(
    height: int, width: int, max_cols: int, max_rows: int, pixel_aspect: float = 1.0
) -> tuple[int, int]:
    """The largest (cols, rows) that fits max_cols × max_rows and keeps the picture's shape.

    `pixel_aspect` is the width/height of one source pixel as it should look (Atari frames are
    shown on a 4:3 screen, so their pixels are wider than tall). A cell holds 1×2 dots.
    """
    if height <= 0 or width <= 0 or max_cols <= 0 or max_rows <= 0:
        return (0, 0)
    shown_width = width * pixel_aspect  # in square dots
    scale = min(max_cols / shown_width, (2 * max_rows) / height)
    cols = max(1, min(max_cols, round(shown_width * scale)))
    rows = max(1, min(max_rows, round(height * scale / 2)))
    return cols, rows


def scale_nearest(pixels: np.ndarray, out_height: int, out_width: int) -> np.ndarray:
    """Nearest-neighbour resize of an (H, W[, 3]) array (index arithmetic, no interpolation)."""
    height, width = pixels.shape[:2]
    if (out_height, out_width) == (height, width):
        return pixels
    row_index, col_index = _nearest_index(height, width, out_height, out_width)
    return pixels[row_index, col_index]


@lru_cache(maxsize=64)
def _nearest_index(height: int, width: int, out_height: int, out_width: int
                   ) -> tuple[np.ndarray, np.ndarray]:
    """The source rows (a column vector) and columns (a row vector) of a nearest resize: the
    same few sizes come back every frame, so they are computed once."""
    row_index = (np.arange(out_height) * height) // out_height
    col_index = (np.arange(out_width) * width) // out_width
    return row_index[:, None], col_index[None, :]


def pack_pairs(pixels: np.ndarray) -> np.ndarray:
    """(rows, cols) int64 of packed (upper, lower) colour pairs for an (H, W[, 3]) uint8 array.

    An odd last row gets a black lower half.
    """
    check_pixels(pixels)
    if pixels.ndim == 2:  # gray: the same byte in red, green and blue
        packed = pixels.astype(np.int64) * 0x010101
    else:
        rgb = pixels.astype(np.int64)
        packed = (rgb[:, :, 0] << 16) | (rgb[:, :, 1] << 8) | rgb[:, :, 2]
    if packed.shape[0] % 2:
        packed = np.vstack([packed, np.zeros((1, packed.shape[1]), dtype=np.int64)])
    return (packed[0::2] << 24) | packed[1::2]


def pairs_to_rows(pairs: np.ndarray, flat_as_spaces: bool = False) -> list[list[Segment]]:
    """Packed colour pairs (rows, cols) → one list of Segments per cell row, equal runs merged.

    With `flat_as_spaces`, a run whose upper and lower pixels are one colour is spaces on that
    background (`flat_style`): the same picture on a screen, about half the bytes for a game
    frame (mostly flat court). Without it every cell is `▀`, as plain-text output expects.
    """
    n_rows, n_cols = pairs.shape
    if n_rows == 0 or n_cols == 0:
        return [[] for _ in range(n_rows)]
    # A run starts at column 0 and wherever the pair differs from its left neighbour.
    starts = np.ones((n_rows, n_cols), dtype=bool)
    starts[:, 1:] = pairs[:, 1:] != pairs[:, :-1]
    flat_starts = np.flatnonzero(starts)
    flat_ends = np.append(flat_starts[1:], n_rows * n_cols)
    # Runs never cross a row: each row's first column is a start, so the next start ends it.
    run_pairs = pairs.reshape(-1)[flat_starts].tolist()
    run_lengths = (flat_ends - flat_starts).tolist()
    run_rows = (flat_starts // n_cols).tolist()
    rows: list[list[Segment]] = [[] for _ in range(n_rows)]
    cache_get = _STYLE_CACHE.get
    if not flat_as_spaces:
        for row, pair, length in zip(run_rows, run_pairs, run_lengths, strict=True):
            style = cache_get(pair) or pair_style(pair)
            rows[row].append(Segment(UPPER_HALF * length, style))
        return rows
    flat_get = _FLAT_CACHE.get
    for row, pair, length in zip(run_rows, run_pairs, run_lengths, strict=True):
        lower = pair & 0xFFFFFF
        if pair >> 24 == lower:
            rows[row].append(Segment(" " * length, flat_get(lower) or flat_style(lower)))
        else:
            rows[row].append(Segment(UPPER_HALF * length, cache_get(pair) or pair_style(pair)))
    return rows


def to_rows(pixels: np.ndarray, cols: int | None = None, rows: int | None = None) -> list[list[Segment]]:
    """Pixels → half-block rows, scaled (nearest) to cols × rows cells if given."""
    height, width = pixels.shape[:2]
    cols = width if cols is None else cols
    rows = (height + 1) // 2 if rows is None else rows
    scaled = scale_nearest(pixels, 2 * rows, cols) if (cols, rows) != (width, (height + 1) // 2) else pixels
    return pairs_to_rows(pack_pairs(scaled))


@dataclass
class HalfBlockImage:
    """A rich renderable that prints an array as half-block cells.

    `width` is in cells; None means the picture's own width, shrunk to fit the console.
    """

    pixels: np.ndarray
    width: int | None = None
    pixel_aspect: float = 1.0

    def __rich_console__(self, console: Console, options: ConsoleOptions) -> Iterator[Segment]:
        height, width = self.pixels.shape[:2]
        max_cols = min(self.width or round(width * self.pixel_aspect), options.max_width)
        cols, rows = fit_cells(height, width, max_cols, 10_000, self.pixel_aspect)
        for row in to_rows(self.pixels, cols, rows):
            yield from row
            yield Segment.line()

    def __rich_measure__(self, console: Console, options: ConsoleOptions):
        from rich.measure import Measurement

        height, width = self.pixels.shape[:2]
        cols = min(self.width or round(width * self.pixel_aspect), options.max_width)
        return Measurement(1, cols)
