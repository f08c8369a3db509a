"""`CodeView`: the live source of one code reference, syntax-highlighted.

The source is read from the real object at run time (`palace.live_code.live_source`), so the card
always shows what runs. Reading it imports the module (and so torch), which takes a while the
first time: it happens in a thread worker and the view says "reading…" meanwhile.
"""

from __future__ import annotations

import re
from collections.abc import Iterable

from rich.console import Group, RenderableType
from rich.syntax import Syntax
from rich.text import Text
from textual import work
from textual.markup import escape
from textual.widgets import Static

FOLD_AT = 30  # a source longer than this shows only the lines that matter, the rest folded
CONTEXT = 1  # lines kept around each line that matters


def lines_that_matter(source: str, focus: Iterable[str]) -> list[int] | None:
    """0-based lines to show of a long source, or None to show it whole.

    `focus` holds what the card talks about: code fragments (a cloze's hidden text, matched
    whitespace-insensitively, even across lines) and names (`q_target`, matched as words). The
    signature always stays, plus CONTEXT lines around every match.
    """
    lines = source.rstrip("\n").split("\n")
    if len(lines) <= FOLD_AT:
        return None
    keys = [k for k in (" ".join(f.split()) for f in focus) if k]
    if not keys:
        return None
    hits: set[int] = set()
    for n, line in enumerate(lines):
        text = " ".join(line.split())
        if len(text) < 3 or text.startswith("#"):
            continue
        for key in keys:
            if " " in key or "(" in key or "." in key:
                if key in text or (len(text) > 8 and text in key):
                    hits.add(n)
            elif re.search(rf"(?<![\w.]){re.escape(key)}(?!\w)|\.{re.escape(key)}(?!\w)", text):
                hits.add(n)
    if not hits:
        return None
    shown = set()
    signature_end = next((n for n, line in enumerate(lines) if line.rstrip().endswith(":")), 0)
    shown.update(range(signature_end + 1))
    for n in hits:
        shown.update(range(max(0, n - CONTEXT), min(len(lines), n + CONTEXT + 1)))
    ordered = sorted(shown)
    for a, b in zip(ordered, ordered[1:], strict=False):
        if b - a <= 3:  # a fold of one or two lines hides nothing worth the fold line
            shown.update(range(a, b))
    if len(shown) >= len(lines) - 3:
        return None
    return sorted(shown)


def folded_renderable(source: str, shown: list[int]) -> RenderableType:
    """The source as runs of highlighted lines (true line numbers) with folds between them."""
    source = source.rstrip("\n")
    total = len(source.split("\n"))
    runs: list[tuple[int, int]] = []
    for n in shown:
        if runs and n == runs[-1][1] + 1:
            runs[-1] = (runs[-1][0], n)
        else:
            runs.append((n, n))
    parts: list[RenderableType] = []
    previous_end = -1
    for start, end in runs:
        if start > previous_end + 1:
            parts.append(_fold_line(start - previous_end - 1))
        parts.append(Syntax(source, "python", theme="monokai", line_numbers=True, word_wrap=True,
                            background_color="default", line_range=(start + 1, end + 1)))
        previous_end = end
    if previous_end < total - 1:
        parts.append(_fold_line(total - 1 - previous_end))
    return Group(*parts)


def _fold_line(count: int) -> Text:
    return Text(f"      ⋯ {count} line{'s' if count != 1 else ''} folded (f shows all)",
                style="dim italic")


class CodeView(Static):
    """The source of `module:qualname`, read in a worker when mounted.

    With `focus` (what the card is about), a long source is folded to the lines that matter;
    `unfold()` shows it whole.
    """

    DEFAULT_CSS = """
    CodeView {
        height: auto;
        padding: 0 1;
        border: round $primary-darken-1;
    }
    CodeView.error { border: round $error; color: $error; }
    """

    def __init__(self, ref: str, *, focus: Iterable[str] = (), id: str | None = None) -> None:
        super().__init__(Text(f"reading the live source of {ref} …", style="italic"),
                         id=id, classes="code-view")
        self.ref = ref
        self.focus = tuple(focus)
        self.source: str | None = None
        self.folded = False  # whether some lines are hidden now
        self.unfolded = False  # the learner asked for the whole source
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
        self._draw()

    def toggle_fold(self) -> None:
        """Show a folded source whole, or fold it again."""
        self.unfolded = not self.unfolded
        if self.source is not None:
            self._draw()

    def _draw(self) -> None:
        source = self.source or ""
        shown = None if self.unfolded else lines_that_matter(source, self.focus)
        self.folded = shown is not None
        if shown is None:
            # word_wrap keeps long lines readable at 80 columns instead of cutting them off.
            self.update(Syntax(source.rstrip("\n"), "python", theme="monokai", line_numbers=True,
                               word_wrap=True, background_color="default"))
        else:
            self.update(folded_renderable(source, shown))
        self.border_subtitle = ("folded: f shows all" if self.folded else
                                "f folds" if self.unfolded and lines_that_matter(source, self.focus)
                                else "")
        # A source that arrives before the first layout was sometimes measured with the old
        # one-line placeholder (the card then showed line 1 only): measure again after the
        # next refresh, when the new content is certainly in place.
        self.call_after_refresh(self.refresh, layout=True)

    def _show_error(self, message: str) -> None:
        self.add_class("error")
        self.update(Text(f"cannot read {self.ref}: {message}"))
