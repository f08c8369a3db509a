"""The demo panel on a card: parameters with bounds, Run, every kind of result, failures."""

from __future__ import annotations

import pytest
from test_app_support import tiny_palace
from textual.widgets import Input, Markdown, Switch

from palace.app import PalaceApp
from palace.widgets.demo_panel import DemoPanel, ResultTable
from palace.widgets.frame import FrameView
from palace.widgets.plot import SeriesPlot


@pytest.fixture
def app(tmp_path) -> PalaceApp:
    return PalaceApp(tiny_palace(tmp_path))


async def open_card(app: PalaceApp, pilot, card_id: str) -> DemoPanel:
    app.open_card(card_id)
    await pilot.pause()
    await app.workers.wait_for_complete()
    await pilot.pause()
    panel = app.screen.query_one(DemoPanel)
    assert panel.state == "ready"
    return panel


async def finish(app: PalaceApp, pilot) -> None:
    await app.workers.wait_for_complete()
    await pilot.pause()
    await pilot.pause()


async def test_inputs_show_each_parameter_with_its_default_and_bounds(app):
    async with app.run_test(size=(80, 24)) as pilot:
        panel = await open_card(app, pilot, "drawing-table.first")
        labels = [str(label.render()) for label in panel.query(".param-label")]
        assert labels == ["episodes (int in [0, 1000])", "decay (float in [0.5, 1])",
                          "shape (curve | table)"]
        values = [i.value for i in panel.query(Input)]
        assert values == ["10", "0.9", "curve"]
        # laid out one under the other, above the Run button (no overlap)
        await pilot.press("d")
        await finish(app, pilot)
        tops = [row.region for row in panel.query(".param-row")]
        run_button = panel.query_one("#demo-run").region
        assert all(a.bottom <= b.y for a, b in zip(tops, tops[1:], strict=False))
        assert tops[-1].bottom <= run_button.y
        assert run_button.bottom <= panel.query_one("#demo-results").region.y


async def test_run_key_runs_the_demo_and_draws_every_block(app):
    async with app.run_test(size=(80, 24)) as pilot:
        panel = await open_card(app, pilot, "drawing-table.first")
        await pilot.press("d")
        await finish(app, pilot)
        assert panel.state == "done" and panel.runs_finished == 1
        results = panel.query_one("#demo-results")
        text = results.query_one(Markdown)
        assert "ε is 0.349" in text.source  # 0.9¹⁰ = 0.3487
        table = results.query_one(ResultTable)
        assert table.row_count == 5 and table.block.columns == ["episode", "ε[t]"]
        assert table.block.rows[1] == [1, "0.900"]
        lines = [table.render_line(y).text for y in range(table.size.height)]
        assert any("ε[t]" in line for line in lines)  # not read as markup
        assert any(line.split() == ["1", "0.900"] for line in lines)
        plot = results.query_one(SeriesPlot)
        assert plot.series.lines["epsilon"][0] == 1.0
        frame = results.query_one(FrameView)
        top = frame.render_line(0)
        reds = [s for s in top if s.text.strip() and s.style.color.get_truecolor() == (255, 0, 0)]
        assert reds, "the upper half of the picture is red"


async def test_a_typed_value_changes_the_result(app):
    async with app.run_test(size=(80, 24)) as pilot:
        panel = await open_card(app, pilot, "drawing-table.first")
        episodes = panel.query_one("#param-episodes", Input)
        episodes.value = "0"
        episodes.focus()
        await pilot.press("enter")  # Enter in an input runs the demo too
        await finish(app, pilot)
        assert "After **0** episodes ε is 1.000" in panel.query_one(Markdown).source


async def test_an_out_of_range_value_is_refused_inline_and_nothing_runs(app):
    async with app.run_test(size=(80, 24)) as pilot:
        panel = await open_card(app, pilot, "drawing-table.first")
        decay = panel.query_one("#param-decay", Input)
        decay.value = "1.5"
        await pilot.pause()
        inline = str(panel.query_one("#error-decay").render())
        assert "decay" in inline and "out of range" in inline and "[0.5, 1]" in inline
        assert decay.has_class("-invalid")
        panel.run()
        await finish(app, pilot)
        assert panel.state == "error" and panel.runs_finished == 0
        assert "out of range" in panel.last_error
        assert not panel.query_one("#demo-results").children
        decay.value = "0.5"
        await pilot.pause()
        assert str(panel.query_one("#error-decay").render()) == ""


async def test_a_failed_run_clears_the_results_of_the_run_before(app):
    async with app.run_test(size=(80, 24)) as pilot:
        panel = await open_card(app, pilot, "drawing-compass.second")  # the slow demo
        panel.run()
        await finish(app, pilot)
        assert panel.query_one("#demo-results").children
        panel.query_one("#param-fail", Switch).value = True
        await pilot.pause()
        panel.run()
        await finish(app, pilot)
        assert panel.state == "error" and "ValueError: asked to fail" in panel.last_error
        assert not panel.query_one("#demo-results").children


async def test_a_failing_demo_shows_a_one_line_error_and_the_app_keeps_running(app):
    async with app.run_test(size=(80, 24)) as pilot:
        panel = await open_card(app, pilot, "drawing-table.second")
        await pilot.press("d")
        await finish(app, pilot)
        assert panel.state == "error"
        error = str(panel.query_one("#demo-error").render())
        assert error == "the experiment failed: RuntimeError: the stone cracked at size 2"
        assert panel.query_one("#demo-error").has_class("shown")
        assert app.is_running
        await pilot.press("n")  # the palace still walks on
        assert app.screen.card_id == "drawing-compass.first"


async def test_an_unknown_demo_reference_is_a_message_on_the_card(tmp_path):
    app = PalaceApp(tiny_palace(tmp_path))
    async with app.run_test(size=(80, 24)) as pilot:
        panel = DemoPanel("palace.demos.no_such_room:nothing")
        await app.screen.mount(panel)
        await finish(app, pilot)
        assert panel.state == "error"
        assert "no module 'palace.demos.no_such_room'" in panel.last_error


async def test_a_second_run_overtakes_the_first(app):
    async with app.run_test(size=(80, 24)) as pilot:
        panel = await open_card(app, pilot, "drawing-compass.second")
        seconds = panel.query_one("#param-seconds", Input)
        seconds.value = "1.0"
        await pilot.pause()
        panel.run()
        await pilot.pause()
        assert panel.state == "running" and panel.has_class("running")
        seconds.value = "0"
        await pilot.pause()
        panel.run()  # cancels the first worker: its result, when it comes, is dropped
        for _ in range(100):
            await pilot.pause(0.05)
            if panel.state == "done":
                break
        assert panel.state == "done"
        await pilot.pause(1.2)  # the first run's thread has ended by now
        assert panel.runs_finished == 1
        assert [m.source for m in panel.query(Markdown)] == ["slept 0.0 s"]


async def test_pictures_in_a_row_sit_side_by_side_and_others_stack(app):
    import numpy as np

    from palace.demos.blocks import Image, Text
    from palace.widgets.demo_panel import result_widgets

    frame = np.zeros((4, 4), dtype=np.uint8)
    widgets = result_widgets([Image(frame, "a"), Image(frame, "b"), Text("between"),
                              Image(frame, "c")])
    assert [type(w).__name__ for w in widgets] == ["Horizontal", "Markdown", "Vertical"]
    async with app.run_test(size=(80, 24)) as pilot:
        await app.screen.mount_all(widgets)
        await pilot.pause()
        left, right = widgets[0].query(FrameView)
        assert left.region.y == right.region.y and left.region.right <= right.region.x


async def test_a_picture_is_as_tall_as_its_width_allows(app):
    async with app.run_test(size=(80, 24)) as pilot:
        panel = await open_card(app, pilot, "drawing-table.first")
        panel.run()
        await finish(app, pilot)
        view = panel.query_one(FrameView)
        cols, rows = view.image_cells
        assert view.size.height == rows == 20 and cols == 40  # 8×8 px grown to max_rows
