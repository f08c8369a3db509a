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


@pytest.mark.slow  # a Pilot app (the fast loop keeps the run key)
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
        # A cell's upper pixel: the colour of its `▀`, or the background of a space (a cell whose
        # two pixels share one colour is drawn as a space on that colour).
        uppers = [(s.style.color if s.text.strip() else s.style.bgcolor) for s in top]
        reds = [c for c in uppers if c is not None and c.get_truecolor() == (255, 0, 0)]
        assert reds, "the upper half of the picture is red"


@pytest.mark.slow  # a Pilot app (the fast loop keeps the run key)
async def test_a_typed_value_changes_the_result(app):
    async with app.run_test(size=(80, 24)) as pilot:
        panel = await open_card(app, pilot, "drawing-table.first")
        episodes = panel.query_one("#param-episodes", Input)
        episodes.value = "0"
        episodes.focus()
        await pilot.press("enter")  # Enter in an input runs the demo too
        await finish(app, pilot)
        assert "After **0** episodes ε is 1.000" in panel.query_one(Markdown).source


# A Pilot app, ~1.9 CPU-s: slow (bounds are refused without Textual in test_demos_*.py)
@pytest.mark.slow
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


@pytest.mark.slow  # a Pilot app (the fast loop keeps the run key)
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


@pytest.mark.slow  # a Pilot app, ~1.5 CPU-s (the fast loop keeps the run key)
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


@pytest.mark.slow  # a Pilot app (the fast loop keeps the run key)
async def test_an_unknown_demo_reference_is_a_message_on_the_card(tmp_path):
    app = PalaceApp(tiny_palace(tmp_path))
    async with app.run_test(size=(80, 24)) as pilot:
        panel = DemoPanel("palace.demos.no_such_room:nothing")
        await app.screen.mount(panel)
        await finish(app, pilot)
        assert panel.state == "error"
        assert "no module 'palace.demos.no_such_room'" in panel.last_error


@pytest.mark.slow  # a Pilot app (the fast loop keeps the run key)
async def test_a_second_run_overtakes_the_first(app):
    async with app.run_test(size=(80, 24)) as pilot:
        panel = await open_card(app, pilot, "drawing-compass.second")
        seconds = panel.query_one("#param-seconds", Input)
        seconds.value = "3.0"  # cannot end before the second Run, even on a busy machine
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
        await pilot.pause(3.2)  # the first run's thread has ended by now
        assert panel.runs_finished == 1
        assert [m.source for m in panel.query(Markdown)] == ["slept 0.0 s"]


@pytest.mark.slow  # a Pilot app (the fast loop keeps the run key)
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


@pytest.mark.slow  # a Pilot app (the fast loop keeps the run key)
async def test_a_picture_is_as_tall_as_its_width_allows(app):
    async with app.run_test(size=(80, 24)) as pilot:
        panel = await open_card(app, pilot, "drawing-table.first")
        panel.run()
        await finish(app, pilot)
        view = panel.query_one(FrameView)
        cols, rows = view.image_cells
        assert view.size.height == rows == 20 and cols == 40  # 8×8 px grown to max_rows


@pytest.mark.slow  # a Pilot app (the fast loop keeps the run key)
async def test_escape_in_a_value_box_leaves_the_box_and_keeps_the_card_and_results(app):
    async with app.run_test(size=(80, 24)) as pilot:
        panel = await open_card(app, pilot, "drawing-table.first")
        await pilot.press("d")
        await finish(app, pilot)
        episodes = panel.query_one("#param-episodes", Input)
        episodes.focus()
        await pilot.pause()
        await pilot.press("escape")
        await pilot.pause()
        assert app.screen.card_id == "drawing-table.first"
        assert app.focused is not episodes
        assert panel.query_one("#demo-results").children, "the results are still there"
        await pilot.press("escape")  # out of the box, Escape goes back to the room as before
        await pilot.pause()
        assert not hasattr(app.screen, "card_id")


@pytest.mark.slow  # a Pilot app (the fast loop keeps the run key)
async def test_keys_typed_into_a_value_box_stay_in_the_box(app):
    async with app.run_test(size=(80, 24)) as pilot:
        panel = await open_card(app, pilot, "drawing-table.first")
        shape = panel.query_one("#param-shape", Input)
        shape.value = ""
        shape.focus()
        await pilot.pause()
        await pilot.press("d", "n", "b", "r", "s", "x", "e")
        await pilot.pause()
        assert shape.value == "dnbrsxe"
        assert app.screen.card_id == "drawing-table.first"  # n and b did not walk away
        assert panel.runs_finished == 0 and panel.state != "running"  # d did not run it


@pytest.mark.slow  # a Pilot app (the fast loop keeps the run key)
async def test_a_bad_value_is_said_once_and_the_old_results_go(app):
    async with app.run_test(size=(80, 24)) as pilot:
        panel = await open_card(app, pilot, "drawing-table.first")
        await pilot.press("d")
        await finish(app, pilot)
        assert panel.query_one("#demo-results").children
        panel.query_one("#param-episodes", Input).value = "5000"
        await pilot.pause()
        panel.run()
        await finish(app, pilot)
        assert panel.state == "error"
        shown = [str(w.render()) for w in panel.query("#demo-error, .param-error")
                 if w.display and str(w.render())]
        assert len(shown) == 1 and "episodes" in shown[0] and "out of range" in shown[0]
        assert not panel.query_one("#demo-error").has_class("shown")
        assert not panel.query_one("#demo-results").children, "no old plot under the error"


@pytest.mark.slow  # a Pilot app (the fast loop keeps the run key)
async def test_a_boolean_parameter_is_a_switch(app):
    async with app.run_test(size=(80, 24)) as pilot:
        panel = await open_card(app, pilot, "drawing-compass.second")
        switch = panel.query_one("#param-fail", Switch)
        assert switch.value is False and not panel.query("Input#param-fail")
        panel.query_one("#param-seconds", Input).value = "0"
        switch.focus()
        await pilot.press("enter")  # a switch toggles with Enter / space
        await pilot.pause()
        assert switch.value is True
        panel.run()
        await finish(app, pilot)
        assert "ValueError: asked to fail" in panel.last_error


@pytest.mark.slow  # a Pilot app (the fast loop keeps the run key)
async def test_reset_puts_every_value_back_to_its_default(app):
    async with app.run_test(size=(80, 24)) as pilot:
        panel = await open_card(app, pilot, "drawing-table.first")
        panel.query_one("#param-episodes", Input).value = "3"
        panel.query_one("#param-decay", Input).value = "7"  # invalid, flagged inline
        await pilot.pause()
        assert panel.query_one("#param-decay", Input).has_class("-invalid")
        await pilot.press("x")
        await pilot.pause()
        assert [i.value for i in panel.query(Input)] == ["10", "0.9", "curve"]
        assert not panel.query_one("#param-decay", Input).has_class("-invalid")
        assert str(panel.query_one("#error-decay").render()) == ""


def test_the_command_line_names_the_room_number_and_the_changed_values():
    from palace.demos.base import get_demo
    from palace.widgets.demo_panel import command_line

    skip = get_demo("palace.demos.drawing_table:skip_frames")
    raw = {p.name: str(p.default) for p in skip.params}
    assert command_line(skip.ref, skip.params, raw) == "palace demo 1 skip_frames"
    raw[skip.params[0].name] = "6"
    assert command_line(skip.ref, skip.params, raw) == f"palace demo 1 skip_frames {skip.params[0].name}=6"
    # A demo outside the rooms (these tests' own) has no command line.
    assert command_line("test_app_support:epsilon_demo", (), {}) is None


@pytest.mark.slow  # a Pilot app (the fast loop keeps the run key)
async def test_the_command_line_is_shown_under_a_real_result(tmp_path):
    from palace.content import load_palace

    app = PalaceApp(load_palace())
    async with app.run_test(size=(100, 32)) as pilot:
        app.open_card("drawing-table.hopscotch")
        await finish(app, pilot)
        panel = app.screen.query_one(DemoPanel)
        skip = panel.query_one("#param-skip", Input)
        skip.value = "6"
        await pilot.pause()
        panel.run()
        await finish(app, pilot)
        assert panel.state == "done"
        line = str(panel.query_one("#demo-command").render())
        assert line.endswith("palace demo 1 skip_frames skip=6")
        results, command = panel.query_one("#demo-results"), panel.query_one("#demo-command")
        assert command.region.y >= results.region.bottom
