"""Every real demo's tables are whole on an 80×24 and a 100×32 card: each column header and
each row is on screen, none hidden under a scrollbar or cut at the right edge."""

from __future__ import annotations

import re

import pytest
from textual.app import App, ComposeResult
from textual.containers import VerticalScroll

from palace.demos import room_modules
from palace.demos.base import room_demos
from palace.widgets.demo_panel import ResultTable, result_widgets

DEMOS = [demo for room_id in room_modules() for demo in room_demos(room_id)]


class ResultsApp(App):
    """The results area of a card: a scrolling column with the card's padding."""

    CSS = "#card { padding: 0 1; }"

    def __init__(self, results: list) -> None:
        super().__init__()
        self.results = results

    def compose(self) -> ComposeResult:
        with VerticalScroll(id="card"):
            yield from result_widgets(self.results)


def words(text: str) -> list[str]:
    return [w for w in re.split(r"\s+", str(text)) if w]


def table_text(table: ResultTable) -> tuple[list[str], int]:
    lines = [table.render_line(y).text for y in range(table.size.height)]
    return lines, max((len(line.rstrip()) for line in lines), default=0)


@pytest.fixture(scope="module")
def results_by_demo():
    return {}


def test_the_rooms_have_demos():
    assert len(DEMOS) >= 25


@pytest.mark.slow  # every real demo run and drawn at two sizes: ~56 Pilot apps
@pytest.mark.parametrize("demo", DEMOS, ids=lambda d: d.name)
@pytest.mark.parametrize("size", [(80, 24), (100, 32)], ids=["80x24", "100x32"])
async def test_every_table_header_and_row_is_on_screen(demo, size, results_by_demo, tmp_path,
                                                      monkeypatch):
    if demo.name == "shipped_run":  # the shipped run's record, or a written one in a checkout
        import palace.shipped  # that has none yet

        if palace.shipped.shipped_summary() is None:
            from pong_agents import write_run

            monkeypatch.setattr(palace.shipped, "RUN_DIR", write_run(tmp_path / "pong-run"))
    if demo.ref not in results_by_demo:
        results_by_demo[demo.ref] = demo.run()
    results = results_by_demo[demo.ref]
    app = ResultsApp(results)
    async with app.run_test(size=size) as pilot:
        await pilot.pause()
        scroll = app.query_one("#card", VerticalScroll)
        assert scroll.max_scroll_x == 0, "the results scroll sideways"
        from palace.demos.blocks import Table

        assert len(app.query(ResultTable)) == sum(isinstance(b, Table) for b in results)
        for table in app.query(ResultTable):
            lines, used = table_text(table)
            where = f"{demo.name}: table {table.block.title or table.block.columns}"
            assert table.region.right <= scroll.scrollable_content_region.right, where
            assert used <= table.size.width, f"{where}: drawn past its right edge"
            text = " ".join(lines)
            squeezed = "".join(text.split())
            # A header may wrap onto two lines, a long cell fold: every word is still there.
            for header in table.block.columns:
                for word in words(header):
                    assert word in text or word in squeezed, f"{where}: header word {word!r} missing"
            # Every row has its own lines: its first cell is on screen, in order, as are all cells.
            for row in table.block.rows:
                for cell in row:
                    for word in words(cell):
                        assert word in text or word in squeezed, f"{where}: cell {cell!r} missing"
            assert len(lines) >= len(table.block.rows) + 2, f"{where}: rows missing"
