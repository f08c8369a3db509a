"""Demo blocks → rich renderables, for `palace demo` (the terminal without the TUI).

Text is rich Markdown, a Table a rich Table, an Image half-block cells (`palace.halfblock`),
and a Series a small plotext chart (a plain table of values if plotext is missing).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from rich.console import Group, RenderableType
from rich.markdown import Markdown
from rich.table import Table as RichTable
from rich.text import Text as RichText

from palace.demos.blocks import Block, Image, Series, Table, Text

PLOT_HEIGHT = 15  # rows of a Series chart: small enough for 24-row terminals
IMAGE_ROWS = 24  # an image never takes more rows than one screen of an 80×24 terminal


def render_block(block: Block, width: int = 80) -> RenderableType:
    """One block as a rich renderable, at most `width` cells wide."""
    if isinstance(block, Text):
        return Markdown(block.markdown)
    if isinstance(block, Table):
        return _table(block)
    if isinstance(block, Image):
        return _image(block, width)
    if isinstance(block, Series):
        return _series(block, width)
    raise TypeError(f"not a demo block: {type(block).__name__}")


def render_blocks(blocks: Iterable[Block], width: int = 80) -> Group:
    """All blocks of a demo, one under the other with a blank line between."""
    parts: list[RenderableType] = []
    for block in blocks:
        if parts:
            parts.append(RichText(""))
        parts.append(render_block(block, width))
    return Group(*parts)


def _table(block: Table) -> RenderableType:
    table = RichTable(header_style="bold")
    for column in block.columns:
        table.add_column(str(column), overflow="fold")
    for row in block.rows:
        table.add_row(*(str(cell) for cell in row))
    if not block.title:
        return table
    # The title on its own line: as a rich table title it would wrap to a narrow table's width.
    return Group(RichText(block.title, style="bold"), table)


def _image(block: Image, width: int) -> RenderableType:
    from palace.halfblock import HalfBlockImage

    height, pixels_wide = block.pixels.shape[:2]
    parts: list[RenderableType] = []
    if block.title:
        parts.append(RichText(block.title, style="bold"))
    # A cell shows 1×2 pixels; shrink to fit both the width and IMAGE_ROWS, keeping the shape.
    scale = min(1.0, width / pixels_wide, 2 * IMAGE_ROWS / height)
    parts.append(HalfBlockImage(block.pixels, width=max(1, round(pixels_wide * scale))))
    caption = f"{pixels_wide}×{height}" + (f" · {block.caption}" if block.caption else "")
    parts.append(RichText(caption, style="dim"))
    return Group(*parts)


def _series(block: Series, width: int) -> RenderableType:
    try:
        import plotext
    except ImportError:  # still readable without a chart
        return _series_table(block)
    plot = plotext
    plot.clear_figure()
    plot.plotsize(width, PLOT_HEIGHT)
    plot.theme("clear")
    draw_series(plot, block, canvas_rows=PLOT_HEIGHT - 5)  # less title and x axis rows
    chart = plot.build()
    plot.clear_figure()
    return RichText.from_ansi(chart)


def draw_series(plot: Any, block: Series, canvas_rows: int | None = None) -> None:
    """Draw a Series on a plotext figure: the `plotext` module here, a PlotextPlot's `plt` in the TUI.

    With `canvas_rows` (the rows the data gets), the y axis leaves room above the data for
    the legend, so it is never drawn over the lines.
    """
    for name, values in block.lines.items():
        plot.plot(list(block.x), list(values), label=name, marker="braille")
    limits = legend_headroom(block, canvas_rows) if canvas_rows else None
    if limits is not None:
        plot.ylim(*limits)
    middle = (min(block.x) + max(block.x)) / 2 if block.x else 0.0
    for x, label in block.marks:
        plot.vline(x)
        # Labels right of the middle are written leftwards from their line, so they stay inside.
        plot.text(f" {label} " if x <= middle else f"{label} ", x, _top(block),
                  alignment="left" if x <= middle else "right")
    if block.title:
        plot.title(block.title)
    if block.x_label:
        plot.xlabel(block.x_label)
    if block.y_label:
        plot.ylabel(block.y_label)


def legend_headroom(series: Series, canvas_rows: int) -> tuple[float, float] | None:
    """y limits with room above the data for plotext's legend (top left, one row per line).

    Without it the legend is drawn over the lines (a falling ε curve starts right under it).
    """
    values = [v for line in series.lines.values() for v in line if v == v]  # no NaN
    if not values or not series.lines:
        return None
    low, high = min(values), max(values)
    span = (high - low) or abs(high) or 1.0
    rows = len(series.lines)
    free = (rows + 0.5) / max(1, canvas_rows - rows)
    return low, high + free * span


def _top(block: Series) -> float:
    values = [v for line in block.lines.values() for v in line]
    return max(values) if values else 0.0


def _series_table(block: Series) -> RichTable:
    table = RichTable(title=block.title or None, title_justify="left")
    table.add_column(block.x_label or "x")
    for name in block.lines:
        table.add_column(name)
    step = max(1, len(block.x) // 12)
    for i in range(0, len(block.x), step):
        table.add_row(f"{block.x[i]:g}", *(f"{line[i]:.4g}" for line in block.lines.values()))
    return table
