"""The Workshop screen (`e` on the map): exercises with their status, checks as they run.

Left, the exercises in route order with their status (· new, ✗ failing, ✓ passing); right, the
chosen one: what to do, the path of your file, the check output (failing cases first once it is
done), hints one at a time, the diff against the starting file, and level 3's learning curve
beside the healthy one. Checks run in a worker thread, in a child process (runner.py): the UI
never waits for them and never runs the learner's code.
"""

from __future__ import annotations

import os
import shlex
import subprocess
import threading
from typing import Any

from rich.text import Text
from textual import work
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, VerticalScroll
from textual.screen import Screen
from textual.widgets import Footer, Header, OptionList, Static
from textual.widgets.option_list import Option
from textual_plotext import PlotextPlot

ICONS = {"new": "·", "failing": "✗", "passing": "✓"}
GIVE_UP_AFTER = 3


class WorkshopScreen(Screen):
    """Pick an exercise, edit its file, check it, read the hints."""

    DEFAULT_CSS = """
    WorkshopScreen #ws-list { width: 29; height: 1fr; }
    WorkshopScreen #ws-right { width: 1fr; height: 1fr; }
    WorkshopScreen #ws-detail, WorkshopScreen #ws-output, WorkshopScreen #ws-extra { height: auto; padding: 0 1; }
    WorkshopScreen #ws-output { margin-top: 1; }
    WorkshopScreen #ws-plot { height: 14; display: none; }
    WorkshopScreen #ws-plot.shown { display: block; }
    """

    BINDINGS = [
        Binding("c", "check", "Check", tooltip="Run the checks of this exercise"),
        Binding("e", "edit", "Edit", tooltip="Open your file in $EDITOR; it is checked after"),
        Binding("h", "hint", "Hint", tooltip="The next hint"),
        Binding("d", "diff", "Diff", show=False, tooltip="Your file against the starting file"),
        Binding("w", "watch", "Watch", tooltip="Check again whenever the file is saved"),
        Binding("x", "reset", "Reset", show=False, tooltip="Back to the starting file (press twice)"),
        Binding("o", "solution", "Solution", tooltip="The project's own code, after a pass"),
        Binding("a", "all", "All", show=False, tooltip="Every exercise (from a card: not only its own)"),
        Binding("escape", "app.pop_screen", "Back"),
        Binding("question_mark", "app.help", "Help", key_display="?"),
    ]

    def __init__(self, card_id: str | None = None) -> None:
        super().__init__()
        self.card_id = card_id
        self.exercises: list[Any] = []
        self.progress: dict[str, Any] = {}
        self.hints_shown: dict[str, int] = {}
        self.output: list[Text] = []
        self.running = False
        self.reset_armed: str | None = None
        self._watch_stop: threading.Event | None = None
        self._watching: str | None = None
        self._shown_id: str | None = None
        self._keep: str | None = None

    def compose(self) -> ComposeResult:
        yield Header()
        with Horizontal():
            yield OptionList(id="ws-list")
            with VerticalScroll(id="ws-right"):
                yield Static("Loading the exercises…", id="ws-detail")
                yield Static("", id="ws-output")
                yield PlotextPlot(id="ws-plot")
                yield Static("", id="ws-extra")
        yield Footer()

    def on_mount(self) -> None:
        self.title = "Workshop"
        self.sub_title = (f"the exercises of card {self.card_id} (a: all of them)" if self.card_id
                          else "write and repair the DQN yourself")
        self.load()
        self.warm()

    @work(thread=True, group="ws-warm")
    def warm(self) -> None:
        """A spare check process that loads torch now, while the learner reads (runner.warm_up)."""
        from palace.workshop.runner import warm_up

        warm_up()

    def on_unmount(self) -> None:
        if self._watch_stop is not None:
            self._watch_stop.set()

    # ---- loading
    @work(thread=True, exclusive=True, group="ws-load")
    def load(self) -> None:
        from palace.workshop.model import load_exercises
        from palace.workshop.progress import load_progress

        try:
            exercises = load_exercises()
            if self.card_id:  # opened from a card: that card's exercises (a shows them all)
                exercises = [e for e in exercises if e.card == self.card_id] or exercises
            progress = load_progress()
        except Exception as exc:  # a damaged progress file or exercise: say so, stay open
            self.app.call_from_thread(self._show_detail, Text(f"The Workshop cannot open: {exc}", style="red"))
            return
        self.app.call_from_thread(self._fill, exercises, progress)

    def _fill(self, exercises: list[Any], progress: dict[str, Any]) -> None:
        from palace.workshop.progress import status

        self.exercises, self.progress = exercises, progress
        options = self.query_one("#ws-list", OptionList)
        highlighted = options.highlighted
        options.clear_options()
        for exercise in exercises:
            mark = ICONS[status(progress, exercise.id)]
            options.add_option(Option(Text(f"{mark} {exercise.id}", no_wrap=True, overflow="ellipsis"),
                                      id=exercise.id))
        if highlighted is None and self.card_id:
            highlighted = next((i for i, e in enumerate(exercises) if e.card == self.card_id), None)
        if self._keep is not None:  # the list grew (a: all): keep the exercise that was chosen
            highlighted = next((i for i, e in enumerate(exercises) if e.id == self._keep), highlighted)
            self._keep = None
        if exercises:
            options.highlighted = highlighted or 0
            options.focus()
            self._show_exercise()

    @property
    def current(self) -> Any | None:
        index = self.query_one("#ws-list", OptionList).highlighted
        if index is None or not 0 <= index < len(self.exercises):
            return None
        return self.exercises[index]

    def on_option_list_option_highlighted(self, event: OptionList.OptionHighlighted) -> None:
        current = self.current
        if current is not None and current.id == self._shown_id:
            self._show_exercise()  # the list was refilled (new marks): keep the output
            return
        self._shown_id = current.id if current is not None else None
        self.output = []
        self.reset_armed = None
        self.query_one("#ws-output", Static).update("")
        self.query_one("#ws-extra", Static).update("")
        self.query_one("#ws-plot", PlotextPlot).remove_class("shown")
        self._show_exercise()

    def _show_detail(self, text: Text) -> None:
        self.query_one("#ws-detail", Static).update(text)

    def _show_exercise(self) -> None:
        from palace.workshop.files import exercise_path
        from palace.workshop.model import LEVEL_NAMES
        from palace.workshop.progress import status

        exercise = self.current
        if exercise is None:
            return
        entry = self.progress.get(exercise.id, {})
        text = Text()
        text.append(f"{exercise.title}\n", style="bold")
        text.append(f"{exercise.kind} · {exercise.room} · card {exercise.card}\n", style="dim")
        text.append(f"stands for {exercise.function}\n\n", style="dim")
        text.append(f"{exercise.task}\n\n")
        text.append("levels: " + ", ".join(f"{n} {LEVEL_NAMES[n]}" for n in exercise.levels) + "\n")
        text.append(f"status: {status(self.progress, exercise.id)}"
                    f" · checks {entry.get('attempts', 0)}\n")
        try:
            text.append(f"your file: {exercise_path(exercise)}\n", style="cyan")
        except Exception as exc:  # a link where the folder should be: said once, here
            text.append(f"your file: {exc}\n", style="red")
        if self._watching == exercise.id:
            text.append("watching: saved changes are checked\n", style="green")
        text.append("c check · e edit · h hint · d diff · w watch · x reset · o solution", style="dim")
        self._show_detail(text)

    def action_all(self) -> None:
        """From a card's own exercises to every exercise, the same one still chosen."""
        if self.card_id is None:
            return
        current = self.current
        self.card_id = None
        self._keep = current.id if current is not None else None
        self.sub_title = "write and repair the DQN yourself"
        self.load()

    # ---- checks
    def action_check(self) -> None:
        exercise = self.current
        if exercise is None or self.running:
            return
        self.running = True
        self.output = [Text(f"checking {exercise.id}…", style="bold")]
        self._render_output()
        self.query_one("#ws-plot", PlotextPlot).remove_class("shown")
        self.run_check(exercise)

    @work(thread=True, exclusive=True, group="ws-check")
    def run_check(self, exercise: Any) -> None:
        from palace.workshop.files import ensure_file
        from palace.workshop.progress import load_progress, record_check
        from palace.workshop.runner import run_check

        report = None
        try:
            path = ensure_file(exercise)
            report = run_check(exercise, path, None, keep_warm=True,
                               on_event=lambda event: self.app.call_from_thread(self._on_event, event))
            record_check(exercise.id, report.passed, report.levels_passed())
            progress = load_progress()
            healthy = None
            if report.curves:  # level 3 ran: the healthy curve beside it (trained once, then cached)
                from palace.workshop.curves import healthy_curve

                self.app.call_from_thread(self._on_event, {"type": "level", "level": 3,
                                                           "name": "the healthy curve (once)"})
                healthy = healthy_curve(exercise, on_event=lambda event: self.app.call_from_thread(
                    self._on_event, event) if event.get("type") == "progress" else None)
            self.app.call_from_thread(self._finished, exercise, report, progress, healthy)
        except Exception as exc:  # noqa: BLE001 - shown, never raised into the UI
            self.app.call_from_thread(self._failed, f"{type(exc).__name__}: {exc}")

    def _on_event(self, event: dict[str, Any]) -> None:
        kind = event.get("type")
        if kind == "level":
            self.output.append(Text(f"level {event['level']}: {event['name']}", style="bold"))
        elif kind == "case":
            ok = bool(event["ok"])
            line = Text(f"  {'✓' if ok else '✗'} {event['name']}", style="green" if ok else "red")
            if not ok:
                line.append(f"\n      {event['message']}", style="default")
            self.output.append(line)
        elif kind == "progress":
            bar_width = 20
            done = int(bar_width * event["step"] / max(event["of"], 1))
            line = Text(f"  CartPole [{'█' * done}{'░' * (bar_width - done)}] step {event['step']:,}: "
                        f"greedy return {event['return']:.0f}", style="cyan")
            if self.output and str(self.output[-1]).startswith("  CartPole ["):
                self.output[-1] = line
            else:
                self.output.append(line)
        elif kind == "error":
            self.output.append(Text(f"  ✗ {event['message']}", style="red"))
        self._render_output()

    def _render_output(self) -> None:
        text = Text()
        for index, line in enumerate(self.output):
            if index:
                text.append("\n")
            text.append_text(line)
        self.query_one("#ws-output", Static).update(text)

    def _finished(self, exercise: Any, report: Any, progress: dict[str, Any], healthy: Any) -> None:
        self.running = False
        self.progress = progress
        failures = report.failures()
        summary = Text()
        if report.passed:
            summary.append(f"passed in {report.seconds:.1f} s: the solution is open (o)", style="bold green")
        else:
            summary.append(f"not yet ({report.seconds:.1f} s)", style="bold red")
            if failures:
                first = failures[0]
                summary.append(f"\nfirst failing case: {first['name']}\n  {first['message']}")
            elif report.error:
                summary.append(f"\n{report.error}")
            summary.append("\nh for a hint", style="dim")
        # The failing case first, then the whole log.
        self.output = [summary, Text("")] + self.output
        self._render_output()
        self.query_one("#ws-right", VerticalScroll).scroll_to_widget(
            self.query_one("#ws-output", Static), top=True)
        if report.curves:
            self._draw_curves(report.curves[0], healthy)
        self._fill(self.exercises, progress)

    def _failed(self, message: str) -> None:
        self.running = False
        self.output.append(Text(f"the check could not run: {message}", style="red"))
        self._render_output()

    def _draw_curves(self, yours: dict[str, Any], healthy: dict[str, Any] | None) -> None:
        from palace.workshop.curves import curve_lines

        plot = self.query_one("#ws-plot", PlotextPlot)
        plt = plot.plt
        plt.clear_figure()
        for curve, label in ((healthy, "healthy"), (yours, "yours")):
            if curve:
                x, y = curve_lines(curve)
                if x:
                    plt.plot(x, y, label=label, marker="braille")
        plt.title("greedy return by agent step" + ("" if healthy else " (no healthy curve)"))
        plot.add_class("shown")
        plot.refresh()

    # ---- the file
    def action_edit(self) -> None:
        if self.current is not None:
            self.prepare_edit(self.current)

    @work(thread=True, exclusive=True, group="ws-file")
    def prepare_edit(self, exercise: Any) -> None:
        from palace.workshop.files import ensure_file

        try:
            path = ensure_file(exercise)  # the starting code is made from dqn: torch loads
        except Exception as exc:  # noqa: BLE001 - a link or folder in the way: say so
            self.app.call_from_thread(self.notify, str(exc), severity="error")
            return
        self.app.call_from_thread(self._edit, path)

    def _edit(self, path: Any) -> None:
        editor = os.environ.get("VISUAL") or os.environ.get("EDITOR")
        if not editor:
            self.notify(f"Set $EDITOR, or edit {path} in another window (w watches it).",
                        title="No editor", timeout=8)
            return
        with self.app.suspend():
            subprocess.call([*shlex.split(editor), str(path)])
        self.action_check()

    def action_hint(self) -> None:
        exercise = self.current
        if exercise is None:
            return
        shown = min(self.hints_shown.get(exercise.id, 0) + 1, len(exercise.hints))
        self.hints_shown[exercise.id] = shown
        text = Text()
        for number in range(shown):
            text.append(f"hint {number + 1} of {len(exercise.hints)}: ", style="bold")
            text.append(f"{exercise.hints[number]}\n")
        self.query_one("#ws-extra", Static).update(text)

    def action_diff(self) -> None:
        if self.current is not None:
            self.file_task(self.current, "diff")

    def action_reset(self) -> None:
        exercise = self.current
        if exercise is None:
            return
        if self.reset_armed != exercise.id:
            self.reset_armed = exercise.id
            self.notify("Press x again to reset the file to the starting code (yours is kept as .bak).",
                        title="Reset?")
            return
        self.reset_armed = None
        self.file_task(exercise, "reset")

    @work(thread=True, exclusive=True, group="ws-file")
    def file_task(self, exercise: Any, what: str) -> None:
        """Diff or reset: both make the starting code from dqn (torch loads), so not on the UI thread."""
        from palace.workshop.files import diff_against_start, reset_file
        from palace.workshop.progress import load_progress, mark_reset

        try:
            if what == "diff":
                diff = diff_against_start(exercise)
                self.app.call_from_thread(self._show_diff, diff)
                return
            path, backup = reset_file(exercise)
            mark_reset(exercise.id)
            progress = load_progress()
        except Exception as exc:  # noqa: BLE001 - shown, never raised into the UI
            self.app.call_from_thread(self.notify, str(exc), severity="error")
            return
        message = f"{path.name} is the starting file again" + (f"; yours: {backup.name}" if backup else "")
        self.app.call_from_thread(self.notify, message)
        self.app.call_from_thread(self._fill, self.exercises, progress)

    def _show_diff(self, diff: str) -> None:
        text = Text()
        for line in (diff or "your file is the starting file").splitlines():
            style = "green" if line.startswith("+") else "red" if line.startswith("-") else "default"
            text.append(line + "\n", style=style)
        self.query_one("#ws-extra", Static).update(text)

    def action_solution(self) -> None:
        from palace.workshop.progress import ever_passed

        exercise = self.current
        if exercise is None:
            return
        failures = int(self.progress.get(exercise.id, {}).get("failures", 0))
        if not ever_passed(self.progress, exercise.id):
            if failures < GIVE_UP_AFTER or self.reset_armed != f"solution:{exercise.id}":
                if failures >= GIVE_UP_AFTER:
                    self.reset_armed = f"solution:{exercise.id}"
                    self.notify("Press o again to see the solution without a pass.", title="Give up?")
                else:
                    self.notify(f"The solution opens after a pass (or after {GIVE_UP_AFTER} failed checks).",
                                title="Not yet")
                return
        self.reset_armed = None
        self.show_solution(exercise)

    @work(thread=True, exclusive=True, group="ws-solution")
    def show_solution(self, exercise: Any) -> None:
        from palace.workshop.source import reference_code

        code = reference_code(exercise)  # imports dqn (torch): off the UI thread
        bug = f"the bug: {exercise.bug.what}\n\n" if exercise.bug else ""
        self.app.call_from_thread(self.query_one("#ws-extra", Static).update, Text(bug + code))

    # ---- watch
    def action_watch(self) -> None:
        exercise = self.current
        if exercise is None:
            return
        if self._watch_stop is not None:
            self._watch_stop.set()
            self._watch_stop = None
            if self._watching == exercise.id:
                self._watching = None
                self.notify("Stopped watching.")
                self._show_exercise()
                return
        self._watch_stop = threading.Event()
        self._watching = exercise.id
        self.watch_file(exercise, self._watch_stop)
        self.notify(f"Watching {exercise.id}: every save is checked (w stops).")
        self._show_exercise()

    @work(thread=True, group="ws-watch")
    def watch_file(self, exercise: Any, stop: threading.Event) -> None:
        import watchfiles

        from palace.workshop.files import ensure_file

        path = ensure_file(exercise)
        for _changes in watchfiles.watch(path.parent, watch_filter=lambda _c, p: p == str(path),
                                         stop_event=stop, rust_timeout=500, yield_on_timeout=False):
            if stop.is_set():
                break
            self.app.call_from_thread(self._changed, exercise.id)

    def _changed(self, exercise_id: str) -> None:
        current = self.current
        if current is not None and current.id == exercise_id and not self.running:
            self.action_check()

