"""Pilot tests of a full review sitting: answer, rate, undo, finish, summary numbers right."""

from __future__ import annotations

from test_review_fixtures import make_palace

from palace.review import scheduler, store
from palace.screens.review import ReviewApp, ReviewScreen


def _reviews() -> list[tuple[str, int, str]]:
    conn = store.connect()
    try:
        return [tuple(r) for r in conn.execute(
            "SELECT prompt_id, rating, verdict FROM reviews ORDER BY id")]
    finally:
        conn.close()


async def _ready(pilot) -> ReviewScreen:
    await pilot.app.workers.wait_for_complete()
    await pilot.pause()
    screen = pilot.app.screen
    assert isinstance(screen, ReviewScreen)
    return screen


def _text(screen: ReviewScreen, selector: str) -> str:
    widget = screen.query_one(selector)
    content = widget.content  # what the Static was last given
    return getattr(content, "code", None) or str(widget.render())  # Syntax keeps it in .code


async def test_a_full_review_answer_rate_undo_finish(palace_home):
    app = ReviewApp(make_palace(), new_limit=3)
    async with app.run_test(size=(80, 24)) as pilot:
        screen = await _ready(pilot)
        assert screen.phase == "asking"
        assert "Room 1 · Table — Hopscotch" in _text(screen, "#cue")
        await pilot.press(*"four")  # the 'u' goes into the answer box, it does not undo
        await pilot.press("enter")
        assert screen.phase == "graded" and screen.selected == 3  # right ⇒ Good preselected
        assert "right" in _text(screen, "#result") and "robot hops" in _text(screen, "#result")
        await pilot.press("enter")  # accept Good
        screen = await _ready(pilot)
        assert _reviews() == [("table.hopscotch.skip", 3, "right")]  # committed already

        assert "Which frame is kept?" in _text(screen, "#question")
        await pilot.press("a", "enter")
        assert screen.selected == 1 and "wrong" in _text(screen, "#result")
        await pilot.press("2")  # overrule the suggestion: Hard
        screen = await _ready(pilot)
        assert [r[1] for r in _reviews()] == [3, 2]

        await pilot.press("ctrl+z")  # undo the Hard: the choice prompt is asked again
        screen = await _ready(pilot)
        assert "Which frame is kept?" in _text(screen, "#question")
        assert len(_reviews()) == 1
        await pilot.press("b", "enter", "enter")
        screen = await _ready(pilot)
        assert _reviews()[-1] == ("table.hopscotch.which", 3, "right")

        await pilot.press("escape")
        summary = _text(screen, "#summary")
        assert "Reviewed: 2" in summary and "Right: 2 (100%)" in summary
        assert "Time: 0:" in summary

        await pilot.press("u")  # undo works from the summary too
        screen = await _ready(pilot)
        assert "Which frame is kept?" in _text(screen, "#question")
        await pilot.press("escape")
        assert "Reviewed: 1" in _text(screen, "#summary")
        await pilot.press("escape")
    assert app.return_code == 0
    assert _reviews() == [("table.hopscotch.skip", 3, "right")]


async def test_a_close_answer_preselects_hard_and_shows_a_diff(palace_home):
    app = ReviewApp(make_palace(), scope="stone.shaper")
    async with app.run_test(size=(80, 24)) as pilot:
        screen = await _ready(pilot)
        assert "▁" in _text(screen, "#lines")  # the cloze blank in the live source
        await pilot.press(*"epsilon * epsilon_decy", "enter")
        assert screen.selected == 2
        assert "close" in _text(screen, "#result") and "yours vs expected" in _text(
            screen, "#result")
        await pilot.resize_terminal(50, 14)  # survives a small terminal and growing back
        await pilot.pause()
        assert screen.query_one("#rating").region.height >= 1
        await pilot.resize_terminal(120, 40)
        await pilot.pause()
        await pilot.press("enter")
        screen = await _ready(pilot)
        await pilot.press(*"0.99", "enter", "enter")
        screen = await _ready(pilot)
        assert screen.phase in ("asking", "done")
    conn = store.connect()
    assert scheduler.load_state(conn, "stone.shaper.cloze").reps == 1
    assert [r[1:] for r in _reviews()] == [(2, "close"), (3, "right")]


async def test_the_palace_app_opens_a_scoped_review_and_returns(palace_home):
    from palace.app import PalaceApp

    app = PalaceApp(make_palace())
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        base = type(app.screen)
        app.open_review(scope="stone.robot")
        screen = await _ready(pilot)
        assert screen.scope == "stone.robot"
        await pilot.press(*"3", "enter")  # predict: map_env_action(5), computed by real code
        assert "right" in _text(screen, "#result")
        await pilot.press("enter")
        screen = await _ready(pilot)
        # its only prompt is now a 10-minute learning step: it comes back within the sitting
        assert screen.phase == "asking" and screen.session.current.id == "stone.robot.leftfire"
        await pilot.press("escape")
        assert "Reviewed: 1" in _text(screen, "#summary")
        await pilot.press("escape")
        await pilot.pause()
        assert type(app.screen) is base
        app.open_review(scope="stone.robot")  # again: its prompt is not due, so it is quizzed
        screen = await _ready(pilot)
        await pilot.press(*"3", "enter", "enter")
        screen = await _ready(pilot)
        await pilot.press("escape")
        await pilot.pause()
        assert type(app.screen) is base
