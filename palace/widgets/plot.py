"""`SeriesPlot`: a demo's `Series` block drawn in the terminal with textual-plotext."""

from __future__ import annotations

from textual_plotext import PlotextPlot

from palace.demos.blocks import Series
from palace.render import draw_series


class SeriesPlot(PlotextPlot):
    """Lines over a shared x axis, with the demo's marks as labelled vertical lines."""

    DEFAULT_CSS = """
    SeriesPlot {
        height: 16;
        width: 1fr;
    }
    """

    def __init__(self, series: Series, *, id: str | None = None) -> None:
        super().__init__(id=id, classes="series-plot")
        self.series = series

    def on_mount(self) -> None:
        super().on_mount()
        plt = self.plt
        plt.clear_figure()
        draw_series(plt, self.series)
        limits = legend_headroom(self.series)
        if limits is not None:
            plt.ylim(*limits)
        self.refresh()


CANVAS_ROWS = 11  # data rows of a 16-row plot once the title and the x axis are drawn


def legend_headroom(series: Series) -> tuple[float, float] | None:
    """y limits with room above the data for plotext's legend (top left, one row per line).

    Without it the legend is drawn over the lines (a falling ε curve starts right under it).
    """
    values = [v for line in series.lines.values() for v in line if v == v]  # no NaN
    if not values or not series.lines:
        return None
    low, high = min(values), max(values)
    span = (high - low) or abs(high) or 1.0
    rows = len(series.lines)
    free = (rows + 0.5) / max(1, CANVAS_ROWS - rows)
    return low, high + free * span

