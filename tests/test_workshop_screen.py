"""The Workshop screen: opened from the map with `e`, a list with status, hints one at a time,
and a check that runs off the UI thread and turns the exercise's mark into ✓."""

from __future__ import annotations

import threading

import pytest
from test_app_support import settle

from palace.app import PalaceApp
from palace.content import load_palace
from palace.screens.workshop import WorkshopScreen
from palace.workshop.files import ensure_file, write_file
from palace.workshop import runner
from palace.workshop.model import load_exercises
from palace.workshop.source import reference_code


def option_texts(screen) -> list[str]:
    options = screen.query_one("#ws-list")
    return [str(options.get_option_at_index(i).prompt) for i in range(options.option_count)]


# 100x32 is a second Pilot app of the same walk: slow (CI runs it); 80x24 stays in the fast loop
@pytest.mark.parametrize("size", [(80, 24), pytest.param((100, 32), marks=pytest.mark.slow)])
async def test_e_on_the_map_opens_the_list_and_h_gives_hints_one_at_a_time(size):
    app = PalaceApp(load_palace())
    async with app.run_test(size=size) as pilot:
        await settle(app, pilot)
        await pilot.press("e")
        await settle(app, pilot)
        screen = app.screen
        assert isinstance(screen, WorkshopScreen)
        texts = option_texts(screen)
        assert len(texts) == len(load_exercises()) and texts[0] == "· dt-grayscale"
        assert "The grayscale fish" in str(screen.query_one("#ws-detail").content)
        await pilot.press("h")
        extra = str(screen.query_one("#ws-extra").content)
        assert "hint 1 of 3" in extra and "hint 2" not in extra
        await pilot.press("h")
        assert "hint 2 of 3" in str(screen.query_one("#ws-extra").content)
        await pilot.press("down")
        assert "bright" in str(screen.query_one("#ws-detail").content)
        assert screen.query_one("#ws-list").region.right <= size[0]
        await pilot.press("o")  # no solution before a pass
        assert any("opens after a pass" in n.message for n in app._notifications)
        await pilot.press("escape")
        assert not isinstance(app.screen, WorkshopScreen)


@pytest.mark.slow
async def test_a_check_runs_in_a_worker_and_marks_a_pass(monkeypatch):
    exercise = next(e for e in load_exercises() if e.id == "ss-exponential")
    write_file(ensure_file(exercise), reference_code(exercise))
    # The real check, held at its start until the test has seen the UI carry on without it (a
    # warm check server answers in milliseconds, so without the hold the check could be over
    # before the first assertion).
    real_check, release, threads = runner.run_check, threading.Event(), []

    def held_check(*args, **kwargs):
        threads.append(threading.current_thread())
        assert release.wait(30), "the test never released the check"
        return real_check(*args, **kwargs)

    monkeypatch.setattr(runner, "run_check", held_check)
    app = PalaceApp(load_palace())
    async with app.run_test(size=(100, 32)) as pilot:
        app.push_screen(WorkshopScreen(card_id=exercise.card))
        await settle(app, pilot)
        screen = app.screen
        index = [e.id for e in screen.exercises].index(exercise.id)
        screen.query_one("#ws-list").highlighted = index
        await pilot.pause()
        await pilot.press("c")
        await pilot.pause()
        assert screen.running  # the UI goes on while the check waits
        assert "checking ss-exponential" in str(screen.query_one("#ws-output").content)
        await pilot.press("c")  # a second check is not started beside the first
        release.set()
        await settle(app, pilot)
        assert len(threads) == 1 and threads[0] is not threading.main_thread()
        assert not screen.running
        assert "passed" in str(screen.query_one("#ws-output").content)
        assert option_texts(screen)[index] == "✓ ss-exponential"
        await pilot.press("o")
        await settle(app, pilot)
        assert "def exponential_epsilon" in str(screen.query_one("#ws-extra").content)
