"""`DemoPanel`: a card's experiment — an input per parameter, a Run button, the results.

The demo module is imported (it may import torch) and the demo runs in thread workers, so the
UI keeps answering. Runs are exclusive: a second Run cancels the first, and a cancelled run's
results are dropped. Every failure — a bad parameter, a demo that raises — is one line in the
panel, never a crash.
"""

from __future__ import annotations

from typing import Any

from rich.text import Text
from textual import on, work
from textual.app import ComposeResult
from textual.containers import Horizontal, Vertical
from textual.markup import escape
from textual.widget import Widget
from textual.widgets import Button, DataTable, Input, Label, LoadingIndicator, Markdown, Static
from textual.worker import get_current_worker

from palace.demos import blocks
from palace.widgets.frame import FrameView


def one_line(exc: BaseException) -> str:
    """An exception as one line: DemoParamError reads as its message, others with their type."""
    from palace.errors import PalaceError

    text = " ".join(str(exc).split()) or "(no message)"
    return text if isinstance(exc, PalaceError) else f"{type(exc).__name__}: {text}"


def block_widgets(block: Any) -> list[Widget]:
    """The widgets that show one demo result block."""
    if isinstance(block, blocks.Text):
        return [Markdown(block.markdown, classes="result-text")]
    if isinstance(block, blocks.Table):
        table: DataTable = DataTable(show_cursor=False, zebra_stripes=True, classes="result-table")
        # Text, not str: a cell such as "Q[s]" must not be read as markup
        table.add_columns(*[Text(str(c)) for c in block.columns])
        table.add_rows([[Text(str(cell)) for cell in row] for row in block.rows])
        table.styles.height = min(len(block.rows) + 1, 16)
        return ([Static(f"[b]{escape(block.title)}[/b]", classes="result-title")] if block.title else []) + [table]
    if isinstance(block, blocks.Series):
        from palace.widgets.plot import SeriesPlot

        return [SeriesPlot(block)]
    if isinstance(block, blocks.Image):
        return [image_column(block)]
    return [Static(f"(a result of type {type(block).__name__} that this panel cannot draw)")]


def image_column(block: blocks.Image) -> Vertical:
    """A picture with its title above and its caption below, as tall as its width allows."""
    height, width = block.pixels.shape[:2]
    parts: list[Widget] = []
    if block.title:
        parts.append(Static(f"[b]{escape(block.title)}[/b] ({width}×{height} px)",
                            classes="result-title"))
    parts.append(FrameView(block.pixels, classes="result-image"))
    if block.caption:
        parts.append(Static(escape(block.caption), classes="result-caption"))
    return Vertical(*parts, classes="result-picture")


def result_widgets(results: list[Any]) -> list[Widget]:
    """Widgets for a demo's blocks; pictures that follow each other sit side by side."""
    widgets: list[Widget] = []
    pictures: list[blocks.Image] = []

    def flush() -> None:
        if len(pictures) == 1:
            widgets.append(image_column(pictures[0]))
        elif pictures:
            widgets.append(Horizontal(*[image_column(p) for p in pictures], classes="result-pictures"))
        pictures.clear()

    for block in results:
        if isinstance(block, blocks.Image):
            pictures.append(block)
            continue
        flush()
        widgets.extend(block_widgets(block))
    flush()
    return widgets


class DemoPanel(Vertical):
    """Parameters, Run, and the results of one `@demo`."""

    DEFAULT_CSS = """
    DemoPanel { height: auto; }
    DemoPanel #demo-params { height: auto; }
    DemoPanel .param-row { height: auto; }
    DemoPanel .param-label { width: 34; padding: 1 1 0 0; }
    DemoPanel .param-input { width: 1fr; max-width: 30; }
    DemoPanel .param-error { color: $error; height: auto; }
    DemoPanel #demo-run-row { height: auto; }
    DemoPanel #demo-error { color: $error; display: none; }
    DemoPanel #demo-error.shown { display: block; }
    DemoPanel LoadingIndicator { height: 1; display: none; }
    DemoPanel.running LoadingIndicator { display: block; }
    DemoPanel #demo-results { height: auto; }
    DemoPanel .result-caption { color: $text-muted; height: auto; }
    DemoPanel .result-pictures { height: auto; }
    DemoPanel .result-picture { height: auto; width: 1fr; padding-right: 1; }
    DemoPanel .result-image { height: auto; width: 1fr; }
    DemoPanel .result-title { height: auto; }
    """

    def __init__(self, ref: str, *, id: str | None = None) -> None:
        super().__init__(id=id, classes="demo-panel")
        self.ref = ref
        self.demo: Any | None = None
        self.state = "loading"  # loading → ready → running → done | error
        self.runs_finished = 0
        self.last_error: str | None = None
        self._run_number = 0

    def compose(self) -> ComposeResult:
        yield Static(escape(f"loading the experiment {self.ref} …"), id="demo-title")
        yield Vertical(id="demo-params")
        with Horizontal(id="demo-run-row"):
            yield Button("Run the experiment (d)", id="demo-run", variant="primary", disabled=True)
        yield LoadingIndicator()
        yield Static("", id="demo-error")
        yield Vertical(id="demo-results")

    def on_mount(self) -> None:
        self.load_demo()

    @work(thread=True, group="demo-load")
    def load_demo(self) -> None:
        from palace.demos.base import get_demo

        try:
            demo = get_demo(self.ref)
        except Exception as exc:
            self.app.call_from_thread(self._fail, f"cannot load the experiment: {one_line(exc)}")
            return
        self.app.call_from_thread(self._show_demo, demo)

    def _show_demo(self, demo: Any) -> None:
        self.demo = demo
        self.state = "ready"
        summary = f"\n{escape(demo.summary)}" if demo.summary else ""
        self.query_one("#demo-title", Static).update(f"[b]Experiment: {escape(demo.title)}[/b]{summary}")
        params = self.query_one("#demo-params", Vertical)
        for param in demo.params:
            params.mount(Horizontal(
                Label(escape(f"{param.name} ({param.describe()})"), classes="param-label"),
                Input(str(param.default), id=f"param-{param.name}", classes="param-input"),
                classes="param-row",
            ))
            params.mount(Static("", id=f"error-{param.name}", classes="param-error"))
        self.query_one("#demo-run", Button).disabled = False

    # -- parameters ------------------------------------------------------------------------

    def _check(self, param: Any) -> str | None:
        """The inline error of one parameter's input, or None when it converts."""
        value = self.query_one(f"#param-{param.name}", Input).value
        try:
            param.convert(value)
        except Exception as exc:
            return one_line(exc)
        return None

    @on(Input.Changed, ".param-input")
    def _validate(self, event: Input.Changed) -> None:
        if self.demo is None:
            return
        name = (event.input.id or "").removeprefix("param-")
        param = next((p for p in self.demo.params if p.name == name), None)
        if param is not None:
            error = self._check(param)
            self.query_one(f"#error-{name}", Static).update(escape(error or ""))
            event.input.set_class(error is not None, "-invalid")

    @on(Input.Submitted, ".param-input")
    def _submitted(self) -> None:
        self.run()

    @on(Button.Pressed, "#demo-run")
    def _pressed(self) -> None:
        self.run()

    # -- running ---------------------------------------------------------------------------

    def run(self) -> None:
        """Run the demo with the typed parameters (a bad value is shown, nothing runs)."""
        if self.demo is None:
            self.notify("The experiment is still loading.")
            return
        raw: dict[str, str] = {}
        for param in self.demo.params:
            error = self._check(param)
            if error is not None:
                self._fail(error)
                return
            raw[param.name] = self.query_one(f"#param-{param.name}", Input).value
        self._run_number += 1
        self.state = "running"
        self.add_class("running")
        self.query_one("#demo-error", Static).remove_class("shown")
        self.run_demo(raw, self._run_number)

    @work(thread=True, exclusive=True, group="demo-run")
    def run_demo(self, raw: dict[str, str], run_number: int) -> None:
        worker = get_current_worker()
        try:
            results = self.demo.run(**raw)
        except Exception as exc:  # any failure of a demo is a message in the panel
            if not worker.is_cancelled:
                self.app.call_from_thread(self._fail, f"the experiment failed: {one_line(exc)}",
                                          run_number)
            return
        if not worker.is_cancelled:
            self.app.call_from_thread(self._show_results, list(results or []), run_number)

    async def _show_results(self, results: list[Any], run_number: int) -> None:
        if run_number != self._run_number:
            return  # a newer run was started meanwhile
        area = self.query_one("#demo-results", Vertical)
        await area.remove_children()
        try:
            widgets = result_widgets(results)
        except Exception as exc:
            self._fail(f"cannot draw the results: {one_line(exc)}", run_number)
            return
        await area.mount_all(widgets)
        self.state = "done"
        self.runs_finished += 1
        self.remove_class("running")

    def _fail(self, message: str, run_number: int | None = None) -> None:
        if run_number is not None and run_number != self._run_number:
            return
        self.state = "error"
        self.last_error = message
        self.remove_class("running")
        error = self.query_one("#demo-error", Static)
        error.update(escape(message))
        error.add_class("shown")
        if run_number is not None:  # a run that ended badly: its older results no longer apply
            self.runs_finished += 1
            self.query_one("#demo-results", Vertical).remove_children()
