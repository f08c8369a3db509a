"""`DemoPanel`: a card's experiment — an input per parameter, a Run button, the results.

The demo module is imported (it may import torch) and the demo runs in thread workers, so the
UI keeps answering. Runs are exclusive: a second Run cancels the first, and a cancelled run's
results are dropped. Every failure — a bad parameter, a demo that raises — is one line in the
panel, never a crash.
"""

from __future__ import annotations

from typing import Any

from rich import box
from rich.table import Table as RichTable
from rich.text import Text
from textual import on, work
from textual.app import ComposeResult
from textual.containers import Horizontal, Vertical
from textual.markup import escape
from textual.widget import Widget
from textual.widgets import Button, Input, Label, LoadingIndicator, Markdown, Static, Switch
from textual.worker import get_current_worker

from palace.demos import blocks
from palace.errors import one_line
from palace.widgets.frame import FrameView


def block_widgets(block: Any) -> list[Widget]:
    """The widgets that show one demo result block."""
    if isinstance(block, blocks.Text):
        return [Markdown(block.markdown, classes="result-text")]
    if isinstance(block, blocks.Table):
        title = [Static(f"[b]{escape(block.title)}[/b]", classes="result-title")] if block.title else []
        return [*title, ResultTable(block)]
    if isinstance(block, blocks.Series):
        from palace.widgets.plot import SeriesPlot

        return [SeriesPlot(block)]
    if isinstance(block, blocks.Image):
        return [image_column(block)]
    return [Static(f"(a result of type {type(block).__name__} that this panel cannot draw)")]


class ResultTable(Static):
    """A demo's table, every row and column on screen: cells wrap to the panel's width.

    (A DataTable scrolls sideways when it is wider than the panel, and its scrollbar then hides
    the last row; a rich table folds its cells instead, so nothing is cut off.)
    """

    DEFAULT_CSS = """
    ResultTable { height: auto; width: 1fr; }
    """

    def __init__(self, block: blocks.Table) -> None:
        super().__init__(table_renderable(block), classes="result-table")
        self.block = block

    @property
    def row_count(self) -> int:
        return len(self.block.rows)


def table_renderable(block: blocks.Table) -> RichTable:
    """The rich table for a Table block: columns fold rather than overflow, zebra rows."""
    table = RichTable(box=box.SIMPLE_HEAD, header_style="bold", row_styles=["", "on #1c2030"],
                      pad_edge=False, expand=False, collapse_padding=True)
    for column in block.columns:
        # Text, not str: a cell such as "Q[s]" must not be read as markup
        table.add_column(Text(str(column)), overflow="fold")
    for row in block.rows:
        table.add_row(*[Text(str(cell)) for cell in row])
    return table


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


def command_line(ref: str, params: Any, raw: dict[str, str]) -> str | None:
    """The `palace demo ROOM NAME key=value …` that prints the same results, or None.

    Only the values that differ from their defaults are written; None for a demo that lives
    outside the rooms' modules (`palace demo` could not find it).
    """
    from palace.demos import room_modules

    module, _, name = ref.partition(":")
    number = next((n for n, m in enumerate(room_modules().values(), 1) if m == module), None)
    if number is None:
        return None
    parts = ["palace", "demo", str(number), name]
    for param in params:
        value = param.convert(raw[param.name]) if param.name in raw else param.default
        if value != param.default:
            text = str(value).lower() if isinstance(value, bool) else str(raw[param.name]).strip()
            parts.append(f"{param.name}={_shell_word(text)}")
    return " ".join(parts)


def _shell_word(text: str) -> str:
    import shlex

    return shlex.quote(text)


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
    DemoPanel #demo-run-row Button { margin-right: 2; }
    DemoPanel #demo-error { color: $error; display: none; }
    DemoPanel #demo-error.shown { display: block; }
    DemoPanel LoadingIndicator { height: 1; display: none; }
    DemoPanel.running LoadingIndicator { display: block; }
    DemoPanel #demo-results { height: auto; }
    DemoPanel #demo-command { height: auto; color: $text-muted; display: none; }
    DemoPanel #demo-command.shown { display: block; }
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
        self.last_command: str | None = None
        self._run_number = 0

    def compose(self) -> ComposeResult:
        yield Static(escape(f"loading the experiment {self.ref} …"), id="demo-title")
        yield Vertical(id="demo-params")
        with Horizontal(id="demo-run-row"):
            yield Button("Run the experiment (d)", id="demo-run", variant="primary", disabled=True)
            yield Button("Reset values (x)", id="demo-reset", disabled=True)
        yield LoadingIndicator()
        yield Static("", id="demo-error")
        yield Vertical(id="demo-results")
        yield Static("", id="demo-command")

    def on_mount(self) -> None:
        self.load_demo()

    @work(thread=True, group="demo-load")
    def load_demo(self) -> None:
        from palace.demos.base import get_demo

        try:
            demo = get_demo(self.ref)
        except Exception as exc:
            self.app.call_from_thread(self._fail, f"cannot load the experiment: {one_line(exc, typed=True)}")
            return
        self.app.call_from_thread(self._show_demo, demo)

    def _show_demo(self, demo: Any) -> None:
        self.demo = demo
        self.state = "ready"
        summary = f"\n{escape(demo.summary)}" if demo.summary else ""
        self.query_one("#demo-title", Static).update(f"[b]Experiment: {escape(demo.title)}[/b]{summary}")
        params = self.query_one("#demo-params", Vertical)
        for param in demo.params:
            if param.type is bool:
                field: Widget = Switch(bool(param.default), id=f"param-{param.name}",
                                       classes="param-switch")
            else:
                field = Input(str(param.default), id=f"param-{param.name}", classes="param-input")
            params.mount(Horizontal(
                Label(escape(f"{param.name} ({param.describe()})"), classes="param-label"),
                field,
                classes="param-row",
            ))
            params.mount(Static("", id=f"error-{param.name}", classes="param-error"))
        self.query_one("#demo-run", Button).disabled = False
        self.query_one("#demo-reset", Button).disabled = False

    # -- parameters ------------------------------------------------------------------------

    def _raw(self, param: Any) -> str:
        """The typed text of one parameter (a switch reads as "true"/"false")."""
        field = self.query_one(f"#param-{param.name}")
        if isinstance(field, Switch):
            return "true" if field.value else "false"
        return field.value  # type: ignore[attr-defined]

    def _check(self, param: Any) -> str | None:
        """The inline error of one parameter's input, or None when it converts."""
        try:
            param.convert(self._raw(param))
        except Exception as exc:
            return one_line(exc, typed=True)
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
    def _pressed(self, event: Button.Pressed) -> None:
        event.stop()
        self.run()

    @on(Button.Pressed, "#demo-reset")
    def _reset_pressed(self, event: Button.Pressed) -> None:
        event.stop()
        self.reset_params()

    def reset_params(self) -> None:
        """Every parameter back to its default (the results stay until the next Run)."""
        if self.demo is None:
            return
        for param in self.demo.params:
            field = self.query_one(f"#param-{param.name}")
            if isinstance(field, Switch):
                field.value = bool(param.default)
            else:
                field.value = str(param.default)  # type: ignore[attr-defined]
                field.remove_class("-invalid")
            self.query_one(f"#error-{param.name}", Static).update("")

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
                # Said once, beside the value that is wrong; the results of older values go.
                self.query_one(f"#error-{param.name}", Static).update(escape(error))
                self._fail(error, inline=True)
                return
            raw[param.name] = self._raw(param)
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
                self.app.call_from_thread(self._fail, f"the experiment failed: {one_line(exc, typed=True)}",
                                          run_number)
            return
        if not worker.is_cancelled:
            self.app.call_from_thread(self._show_results, list(results or []), run_number, raw)

    async def _show_results(self, results: list[Any], run_number: int,
                            raw: dict[str, str] | None = None) -> None:
        if run_number != self._run_number:
            return  # a newer run was started meanwhile
        area = self.query_one("#demo-results", Vertical)
        await area.remove_children()
        try:
            widgets = result_widgets(results)
        except Exception as exc:
            self._fail(f"cannot draw the results: {one_line(exc, typed=True)}", run_number)
            return
        await area.mount_all(widgets)
        self._show_command(raw or {})
        self.state = "done"
        self.runs_finished += 1
        self.remove_class("running")

    def _show_command(self, raw: dict[str, str]) -> None:
        command = None
        if self.demo is not None:
            try:
                command = command_line(self.ref, self.demo.params, raw)
            except Exception:  # the values ran, so they convert; never fail a drawn result
                command = None
        self.last_command = command
        line = self.query_one("#demo-command", Static)
        line.update(escape(f"The same from a shell: {command}") if command else "")
        line.set_class(command is not None, "shown")

    def _fail(self, message: str, run_number: int | None = None, *, inline: bool = False) -> None:
        if run_number is not None and run_number != self._run_number:
            return
        self.state = "error"
        self.last_error = message
        self.remove_class("running")
        error = self.query_one("#demo-error", Static)
        # An inline error is already shown beside its parameter: the panel does not repeat it.
        error.update("" if inline else escape(message))
        error.set_class(not inline, "shown")
        if run_number is not None:
            self.runs_finished += 1
        if run_number is not None or inline:
            # The results on screen belong to other values: an error never sits above an old plot.
            self.query_one("#demo-results", Vertical).remove_children()
            self.query_one("#demo-command", Static).remove_class("shown")
