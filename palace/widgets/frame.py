"""`FrameView`: draws a pixel array with half-block cells through Textual's Line API.

The picture is rescaled (nearest) to fit the widget, keeping its shape, and centred. `update()`
compares the new frame with the last one cell row by cell row and repaints only the rows that
changed, so a game frame where only the paddles and the ball moved costs a few rows; the
changed rows go to Textual in one refresh. Cells whose two pixels are one colour are spaces on
that colour (`halfblock.pairs_to_rows(flat_as_spaces=True)`): the same picture in about half
the bytes a terminal, or a browser page under `palace serve`, receives per frame.

Call `update()` on the app's thread (from a worker, use `app.call_from_thread(view.update, px)`).
"""

from __future__ import annotations

import numpy as np
from rich.segment import Segment
from rich.style import Style
from textual.geometry import Region, Size
from textual.strip import Strip
from textual.widget import Widget

from palace import halfblock


class FrameView(Widget):
    """A picture (H, W) gray or (H, W, 3) RGB uint8, drawn as half-block cells."""

    DEFAULT_CSS = """
    FrameView {
        width: 1fr;
        height: 1fr;
        min-height: 2;
    }
    """

    def __init__(
        self,
        pixels: np.ndarray | None = None,
        *,
        pixel_aspect: float = 1.0,
        max_rows: int = 20,
        name: str | None = None,
        id: str | None = None,
        classes: str | None = None,
    ) -> None:
        super().__init__(name=name, id=id, classes=classes)
        self.pixel_aspect = pixel_aspect
        self.max_rows = max_rows  # the tallest it grows with `height: auto`
        self._pixels: np.ndarray | None = None
        self._pairs: np.ndarray | None = None  # packed colour pairs as last drawn
        self._rows: list[Strip] = []  # one strip per cell row of the picture
        self._layout: tuple[int, int, int, int] = (0, 0, 0, 0)  # cols, rows, left, top
        self._drawn_for: Size | None = None  # the widget size the rows were made for
        # Full-width lines as painted, built on first paint and kept until that row changes:
        # unchanged rows then cost nothing, and Strip keeps its rendered ANSI too.
        self._lines: dict[int, Strip] = {}
        self._blank_style: Style | None = None  # rich_style is costly to compute per line
        self.frames_drawn = 0
        self.rows_repainted = 0  # cell rows repainted by the last update (for tests and bench)
        if pixels is not None:
            halfblock.check_pixels(pixels)  # fail at construction, not at paint time
            self._pixels = pixels

    @property
    def image_cells(self) -> tuple[int, int]:
        """(cols, rows) the picture occupies at the current size."""
        return self._layout[0], self._layout[1]

    def update(self, pixels: np.ndarray) -> None:
        """Show a new frame; only cell rows that differ from the last frame are repainted."""
        halfblock.check_pixels(pixels)
        self._pixels = pixels
        self._redraw(full=False)

    def get_content_height(self, container: Size, viewport: Size, width: int) -> int:
        """With `height: auto`: the rows the picture needs at this width, at most `max_rows`."""
        if self._pixels is None:
            return 1
        height, px_width = self._pixels.shape[:2]
        return max(1, halfblock.fit_cells(height, px_width, width, self.max_rows,
                                          self.pixel_aspect)[1])

    def on_resize(self) -> None:
        self._redraw(full=True)

    def on_mount(self) -> None:
        self._redraw(full=True)

    def _redraw(self, full: bool, repaint: bool = True) -> None:
        size: Size = self.size
        self._drawn_for = size
        if self._pixels is None or size.width <= 0 or size.height <= 0:
            self._pairs, self._rows = None, []
            self._layout = (0, 0, 0, 0)
            if repaint:
                self.refresh()
            return
        height, width = self._pixels.shape[:2]
        cols, rows = halfblock.fit_cells(height, width, size.width, size.height, self.pixel_aspect)
        layout = (cols, rows, (size.width - cols) // 2, (size.height - rows) // 2)
        scaled = halfblock.scale_nearest(self._pixels, 2 * rows, cols)
        pairs = halfblock.pack_pairs(scaled)
        if full or layout != self._layout or self._pairs is None or self._pairs.shape != pairs.shape:
            changed = np.arange(rows)
            full = True
        else:
            changed = np.flatnonzero(np.any(pairs != self._pairs, axis=1))
        self._layout = layout
        if full:
            self._rows = [Strip.blank(0)] * rows
            self._lines.clear()
        if len(changed):
            new_rows = halfblock.pairs_to_rows(pairs[changed], flat_as_spaces=True)
            for row, segments in zip(changed.tolist(), new_rows, strict=True):
                self._rows[row] = Strip(segments, cols)
                self._lines.pop(row, None)
        self._pairs = pairs
        self.frames_drawn += 1
        self.rows_repainted = len(changed)
        if not repaint:
            return
        if full:
            self.refresh()
        elif len(changed):
            # One refresh for all the changed rows: each call has its own cost in Textual.
            left, top = layout[2], layout[3]
            self.refresh(*[Region(left, top + row, cols, 1) for row in changed.tolist()])

    def render_line(self, y: int) -> Strip:
        size = self.size  # a lookup through the screen: once per line, not twice
        if self._drawn_for != size:
            # Sized after the last update (e.g. mounted into a laid-out screen): redo the layout
            # now; the compositor is already painting every line, so no refresh is needed.
            self._redraw(full=True, repaint=False)
        width = size.width
        cols, rows, left, top = self._layout
        if self._blank_style is None:
            self._blank_style = self.rich_style
        blank_style = self._blank_style
        row = y - top
        if not 0 <= row < rows or row >= len(self._rows):
            return Strip.blank(width, blank_style)
        line = self._lines.get(row)
        if line is not None:
            return line
        picture = self._rows[row]
        right = width - left - cols
        segments: list[Segment] = []
        if left > 0:
            segments.append(Segment(" " * left, blank_style))
        segments.extend(picture)
        if right > 0:
            segments.append(Segment(" " * right, blank_style))
        line = self._lines[row] = Strip(segments, width)
        return line

    def notify_style_update(self) -> None:
        # The theme or the CSS changed: the background around the picture must follow.
        super().notify_style_update()
        self._blank_style = None
        self._lines.clear()
