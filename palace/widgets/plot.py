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
        draw_series(plt, self.series, canvas_rows=CANVAS_ROWS)
        self.refresh()


CANVAS_ROWS = 11  # data rows of a 16-row plot once the title and the x axis are drawn
