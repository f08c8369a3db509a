"""`SteadyStatic`: a Static for text that changes every frame without changing its shape.

Textual's `Static.update` lays the whole screen out again by default (the new text might need
another height). On the Pong screen three such panels change up to 32 times a second, and that
layout, plus redrawing text that did not change, was most of each frame's cost on the UI thread:
in a browser (textual-serve) the screen then reached the page at about half the frames drawn.

`SteadyStatic.update` skips text equal to what is shown, and asks for a layout only when the new
text could take another height: another number of lines, or a line that does not fit the
widget's width (it would wrap). Rich markup only makes a line look longer, so the check errs on
the side of a layout. `min_interval` > 0 shows at most one text per that many seconds; the
latest one always ends up shown (a timer puts it up), so nothing is lost, only merged.
"""

from __future__ import annotations

import time

from rich.cells import cell_len
from textual.timer import Timer
from textual.widgets import Static


def text_shape(text: str, width: int) -> tuple[int, bool]:
    """(number of lines, whether every line fits in `width` cells) of plain text."""
    lines = text.split("\n")
    return len(lines), all(cell_len(line) <= width for line in lines)


class SteadyStatic(Static):
    """A Static whose `update(text)` lays the screen out only when the text's height may change."""

    def __init__(self, content: str = "", *, min_interval: float = 0.0, **kwargs) -> None:
        super().__init__(content, **kwargs)
        self.min_interval = min_interval
        self.shown_text: str | None = content  # None: something other than plain text
        self.layouts = 0  # updates that asked for a layout (for tests and the bench)
        self._last_shown = 0.0
        self._pending: str | None = None
        self._timer: Timer | None = None

    def update(self, content: object = "", *, layout: bool | None = None) -> None:  # type: ignore[override]
        if not isinstance(content, str) or layout is not None:
            # Not plain text (a renderable), or the caller knows: Static's own behaviour.
            self._pending = None
            self._show(content, True if layout is None else layout)
            return
        if self.min_interval > 0:
            wait = self._last_shown + self.min_interval - time.monotonic()
            if wait > 0:
                self._pending = content
                if self._timer is None:
                    self._timer = self.set_timer(wait, self._show_pending)
                return
        self._pending = None
        self._show_text(content)

    def _show_pending(self) -> None:
        self._timer = None
        if self._pending is not None:
            text, self._pending = self._pending, None
            self._show_text(text)

    def _show_text(self, text: str) -> None:
        if text == self.shown_text:
            return
        old, width = self.shown_text, self.content_size.width
        same = (old is not None and width > 0 and text_shape(old, width)[1]
                and text_shape(text, width) == (old.count("\n") + 1, True))
        self._show(text, not same)

    def _show(self, content: object, layout: bool) -> None:
        self._last_shown = time.monotonic()
        self.shown_text = content if isinstance(content, str) else None
        self.layouts += layout
        super().update(content, layout=layout)  # type: ignore[arg-type]
