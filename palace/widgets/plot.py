"""`SeriesPlot`: a demo's `Series` block drawn in the terminal with textual-plotext."""

from __future__ import annotations

from textual_plotext import PlotextPlot

from palace.demos.blocks import Series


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
        series = self.series
        for label, ys in series.lines.items():
            plt.plot(list(series.x), list(ys), label=label, marker="braille")
        for x, label in series.marks:
            plt.vline(x)
            plt.text(label, x=x, y=_top(series))
        if series.title:
            plt.title(series.title)
        if series.x_label:
            plt.xlabel(series.x_label)
        if series.y_label:
            plt.ylabel(series.y_label)
        self.refresh()


def _top(series: Series) -> float:
    values = [y for ys in series.lines.values() for y in ys]
    return max(values) if values else 0.0
