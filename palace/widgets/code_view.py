"""`CodeView`: the live source of one code reference, syntax-highlighted.

The source is read from the real object at run time (`palace.live_code.live_source`), so the card
always shows what runs. Reading it imports the module (and so torch), which takes a while the
first time: it happens in a thread worker and the view says "reading…" meanwhile.
"""

from __future__ import annotations

from rich.syntax import Syntax
from rich.text import Text
from textual import work
from textual.markup import escape
from textual.widgets import Static


class CodeView(Static):
    """The source of `module:qualname`, read in a worker when mounted."""

    DEFAULT_CSS = """
    CodeView {
        height: auto;
        padding: 0 1;
        border: round $primary-darken-1;
    }
    CodeView.error { border: round $error; color: $error; }
    """

    def __init__(self, ref: str, *, id: str | None = None) -> None:
        super().__init__(Text(f"reading the live source of {ref} …", style="italic"),
                         id=id, classes="code-view")
        self.ref = ref
        self.source: str | None = None
        self.border_title = escape(ref)

    def on_mount(self) -> None:
        self.load_source()

    @work(thread=True, group="code-view")
    def load_source(self) -> None:
        from palace.live_code import live_source

        try:
            source = live_source(self.ref)
        except Exception as exc:  # a stale reference is shown on the card, not a crash
            self.app.call_from_thread(self._show_error, f"{type(exc).__name__}: {exc}")
            return
        self.app.call_from_thread(self._show_source, source)

    def _show_source(self, source: str) -> None:
        self.source = source
        self.remove_class("error")
        # word_wrap keeps long lines readable at 80 columns instead of cutting them off.
        self.update(Syntax(source.rstrip("\n"), "python", theme="monokai", line_numbers=True,
                           word_wrap=True, background_color="default"))
        # A source that arrives before the first layout was sometimes measured with the old
        # one-line placeholder (the card then showed line 1 only): measure again after the
        # next refresh, when the new content is certainly in place.
        self.call_after_refresh(self.refresh, layout=True)

    def _show_error(self, message: str) -> None:
        self.add_class("error")
        self.update(Text(f"cannot read {self.ref}: {message}"))
