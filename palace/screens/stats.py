"""The Stats screen (`s` on the map): forecast, calendar heatmap, retention, mastery, leeches."""

from __future__ import annotations

from datetime import timedelta

from rich.console import Group
from rich.table import Table
from rich.text import Text
from textual import work
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import VerticalScroll
from textual.screen import Screen
from textual.widgets import Footer, Header, Static
from textual_plotext import PlotextPlot

from palace.review import scheduler as sched
from palace.review.stats import (
    HEAT,
    HEATMAP_WEEKS,
    Stats,
    bar,
    heat_level,
    heatmap_grid,
    mastery_counts,
)

HEAT_STYLES = ["", "green4", "green3", "green1", "bold bright_green"]


def heatmap_text(stats: Stats, weeks: int) -> Text:
    text = Text(f"Reviews per day, last {weeks} weeks ({stats.total_reviews} in all)\n",
                style="bold")
    peak = max(stats.reviews_per_day.values(), default=0)
    for weekday, row in enumerate(heatmap_grid(stats, weeks)):
        text.append(f"{'MTWTFSS'[weekday]} ")
        for cell in row:
            if cell is None:
                text.append(" ")
                continue
            level = heat_level(cell[1], peak)
            text.append(HEAT[level] if level else "·", style=HEAT_STYLES[level] or "grey30")
        text.append("\n")
    text.append(f"  less {HEAT[1:]} more · busiest day {peak}", style="dim")
    return text


def summary_text(stats: Stats) -> Text:
    text = Text()
    text.append(f"Due today: {stats.due_today}", style="bold")
    text.append(f"    new prompts not yet seen: {stats.new_available}    "
                f"streak: {stats.streak} day{'s' if stats.streak != 1 else ''}\n")
    if stats.true_retention is None:
        text.append("True retention: no mature prompts yet (stability ≥ 21 days)")
    else:
        text.append(f"True retention: {stats.true_retention:.0%}", style="bold")
        text.append(f" of {stats.mature_reviews} reviews of mature prompts were not Again")
    return text


def mastery_table(stats: Stats) -> Table:
    # The title is a line of its own (show_stats puts it above): as a table title it would wrap
    # to the narrow table's width.
    table = Table(box=None, show_header=False, padding=(0, 1))
    for room_id, value in stats.mastery.items():
        name = stats.room_names.get(room_id, room_id)
        counts = Text(mastery_counts(stats, room_id), style="cyan")
        if value is None:
            table.add_row(name, Text("not started", style="dim"), "", counts)
        else:
            table.add_row(name, Text(bar(value), style="magenta"), f"{value:.0%}", counts)
    return table


def leeches_text(stats: Stats) -> Text:
    if not stats.leeches:
        return Text("Leeches: none", style="dim")
    text = Text(f"Leeches ({sched.LEECH_LAPSES}+ lapses): rewrite these stories\n",
                style="bold yellow")
    for prompt_id, lapses in stats.leeches:
        text.append(f"  {prompt_id} ({lapses} lapses)\n")
    return text


class ForecastPlot(PlotextPlot):
    """Prompts due per day for the next 14 days, as a terminal bar chart."""

    # A fixed height: a plot sized by its content grows each time it is laid out again (it
    # grew by ~20 rows on every scroll key).
    DEFAULT_CSS = "ForecastPlot { height: 12; min-height: 12; max-height: 12; width: 1fr; }"

    def show(self, stats: Stats) -> None:
        plt = self.plt
        plt.clear_figure()
        labels = ["today"] + [(stats.today + timedelta(days=i)).strftime("%d")
                              for i in range(1, len(stats.forecast))]
        plt.bar(labels, stats.forecast, marker="sd")
        peak = max(stats.forecast)
        step = max(1, -(-peak // 4))  # at most ~5 whole-number ticks: counts are integers
        plt.yticks(list(range(0, peak + step, step)))
        plt.title("Due in the next 14 days")
        self.refresh()


class StatsScreen(Screen):
    """Review statistics, computed in a worker from the review database."""

    DEFAULT_CSS = """
    StatsScreen #stats-body { padding: 0 1; height: 1fr; }
    StatsScreen .stats-part { height: auto; margin-bottom: 1; }
    StatsScreen #stats-plot { height: 12; margin-bottom: 1; }
    """
    BINDINGS = [Binding("escape", "app.pop_screen", "Back"), Binding("q", "app.pop_screen", "Back",
                                                                      show=False)]

    def __init__(self, weeks: int = HEATMAP_WEEKS) -> None:
        super().__init__()
        self.weeks = weeks  # the same calendar as `palace stats` (one column per week)
        self.stats: Stats | None = None

    def compose(self) -> ComposeResult:
        yield Header()
        with VerticalScroll(id="stats-body"):
            yield Static("Counting reviews…", id="stats-summary", classes="stats-part")
            yield ForecastPlot(id="stats-plot")
            yield Static("", id="stats-heatmap", classes="stats-part")
            yield Static("", id="stats-mastery", classes="stats-part")
            yield Static("", id="stats-leeches", classes="stats-part")
        yield Footer()

    def on_mount(self) -> None:
        self.sub_title = "Stats"
        self.load_stats()

    @work(thread=True, exclusive=True, group="stats")
    def load_stats(self) -> None:
        from palace.review import store
        from palace.review.stats import compute_stats

        try:
            conn = store.connect()
            try:
                stats = compute_stats(self.app.palace, conn)
            finally:
                conn.close()
        except Exception as exc:  # a broken database: say so on the screen, keep the app
            self.app.call_from_thread(self._show_error, str(exc))
            return
        self.app.call_from_thread(self.show_stats, stats)

    def _show_error(self, message: str) -> None:
        self.query_one("#stats-summary", Static).update(Text(f"Stats unavailable: {message}",
                                                             style="bold red"))

    def show_stats(self, stats: Stats) -> None:
        self.stats = stats
        self.query_one("#stats-summary", Static).update(summary_text(stats))
        self.query_one("#stats-plot", ForecastPlot).show(stats)
        self.query_one("#stats-heatmap", Static).update(heatmap_text(stats, self.weeks))
        self.query_one("#stats-mastery", Static).update(Group(
            Text("Mastery per room (mean recall now · cards mastered · Workshop passes)",
                 style="bold"),
            mastery_table(stats)))
        self.query_one("#stats-leeches", Static).update(leeches_text(stats))
