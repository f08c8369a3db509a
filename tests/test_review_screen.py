"""Pilot tests of a full review sitting: answer, rate, undo, finish, summary numbers right;
the rating bar on screen with its intervals; choices shuffled; odd letters asked again."""

from __future__ import annotations

import pytest
from test_review_fixtures import make_palace
from textual.widgets import Footer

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


def _letter_of(screen: ReviewScreen, option: str) -> str:
    """The letter the option is shown with now (the options are shuffled on every showing)."""
    for line in _text(screen, "#lines").splitlines():
        letter, _, text = line.partition(") ")
        if text == option:
            return letter
    raise AssertionError(f"{option!r} is not shown: {_text(screen, '#lines')!r}")


def _assert_rating_bar_in_view(screen: ReviewScreen) -> None:
    """The rating bar is drawn inside the screen, above the footer, not covered by it."""
    bar = screen.query_one("#rating").region
    footer = screen.query_one(Footer).region
    width, height = screen.app.size
    assert bar.height >= 1 and bar.width > 0
    assert bar.y >= 0 and bar.bottom <= height and bar.right <= width
    assert not bar.overlaps(footer), (bar, footer)
    assert bar.bottom <= footer.y
    assert not bar.overlaps(screen.query_one("#review-body").region)


async def test_a_full_review_answer_rate_undo_finish(palace_home):
    app = ReviewApp(make_palace(), new_limit=3)
    async with app.run_test(size=(80, 24)) as pilot:
        screen = await _ready(pilot)
        assert screen.phase == "asking"
        assert "Room 1 · Table — Hopscotch" in _text(screen, "#cue")
        assert "New 3 · Learning 0 · Due 0" in screen.sub_title
        await pilot.press(*"four")  # the 'u' goes into the answer box, it does not undo
        await pilot.press("enter")
        assert screen.phase == "graded" and screen.selected == 3  # right ⇒ Good preselected
        assert "right" in _text(screen, "#result") and "robot hops" in _text(screen, "#result")
        assert "3 Good · 10m" in _text(screen, "#rating")  # fsrs's learning step, as Anki says
        await pilot.press("enter")  # accept Good
        screen = await _ready(pilot)
        assert _reviews() == [("table.hopscotch.skip", 3, "right")]  # committed already
        assert "New 2 · Learning 1 · Due 0" in screen.sub_title

        assert "Which frame is kept?" in _text(screen, "#question")
        await pilot.press(_letter_of(screen, "the first"), "enter")
        assert screen.selected == 1 and "wrong" in _text(screen, "#result")
        await pilot.press("2")  # overrule the suggestion: Hard
        screen = await _ready(pilot)
        assert [r[1] for r in _reviews()] == [3, 2]

        await pilot.press("ctrl+z")  # undo the Hard: its answer and verdict come back
        screen = await _ready(pilot)
        assert screen.phase == "graded"
        assert "Which frame is kept?" in _text(screen, "#question")
        assert "wrong" in _text(screen, "#result") and "you chose" in _text(screen, "#result")
        assert len(_reviews()) == 1
        await pilot.press("3")  # rated again, not asked again
        screen = await _ready(pilot)
        assert _reviews()[-1] == ("table.hopscotch.which", 3, "wrong")

        await pilot.press("escape")
        summary = _text(screen, "#summary")
        assert "Reviewed: 2" in summary and "Right: 1 (50%)" in summary
        assert "Time: 0:" in summary

        await pilot.press("u")  # undo works from the summary too
        screen = await _ready(pilot)
        assert screen.phase == "graded" and "Which frame is kept?" in _text(screen, "#question")
        await pilot.press("escape")
        assert "Reviewed: 1" in _text(screen, "#summary")
        await pilot.press("escape")
    assert app.return_code == 0
    assert _reviews() == [("table.hopscotch.skip", 3, "right")]


@pytest.mark.slow  # a Pilot review (the fast loop keeps the full answer-rate-undo-finish walk)
async def test_u_after_a_rating_while_typing_is_text_and_ctrl_z_undoes(palace_home):
    app = ReviewApp(make_palace(), scope="table.hopscotch")
    async with app.run_test(size=(80, 24)) as pilot:
        screen = await _ready(pilot)
        await pilot.press(*"4", "enter", "enter")
        screen = await _ready(pilot)
        await pilot.press("u")  # the focus is in the next answer box: a letter of an answer
        assert screen.query_one("#answer").value == "u" and len(_reviews()) == 1
        footer_keys = {b.key for _, b, enabled, _ in screen.active_bindings.values()
                       if b.show and enabled}
        assert "ctrl+z" in footer_keys  # the footer shows the key that undoes while typing
        await pilot.press("ctrl+z")
        screen = await _ready(pilot)
        assert len(_reviews()) == 0 and screen.phase == "graded"
        assert "You: 4" in _text(screen, "#result")


@pytest.mark.slow  # a Pilot review (the fast loop keeps the full answer-rate-undo-finish walk)
@pytest.mark.parametrize("size", [(100, 32), (80, 24)])
async def test_the_rating_bar_is_on_screen_with_intervals_after_an_answer(palace_home, size):
    app = ReviewApp(make_palace(), scope="stone.shaper")
    async with app.run_test(size=size) as pilot:
        screen = await _ready(pilot)
        assert not screen.query_one("#rating").display  # nothing to rate before an answer
        await pilot.press(*"no idea", "enter")
        await pilot.pause()
        _assert_rating_bar_in_view(screen)
        bar = _text(screen, "#rating")
        for label in ("1 Again · 1m", "2 Hard · 6m", "3 Good · 10m", "4 Easy · "):
            assert label in bar, bar
        assert "▸1 Again" in bar  # wrong ⇒ Again, marked
        # the story is on screen without scrolling, above the bar
        result = screen.query_one("#result").region
        assert result.bottom <= screen.query_one("#rating").region.y
        assert screen.query_one("#review-body").max_scroll_y == 0


@pytest.mark.slow  # a Pilot review (the fast loop keeps the full answer-rate-undo-finish walk)
async def test_the_rating_bar_is_in_view_in_the_palace_review_too(palace_home):
    from palace.app import PalaceApp

    app = PalaceApp(make_palace())
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        app.open_review(scope="table.hopscotch.skip")
        screen = await _ready(pilot)
        await pilot.press(*"five", "enter")
        await pilot.pause()
        assert "wrong" in _text(screen, "#result")
        _assert_rating_bar_in_view(screen)
        assert "3 Good · 10m" in _text(screen, "#rating")


@pytest.mark.slow  # a Pilot review (the fast loop keeps the full answer-rate-undo-finish walk)
async def test_a_letter_that_is_not_an_option_is_asked_again(palace_home):
    app = ReviewApp(make_palace(), scope="table.hopscotch.which")
    async with app.run_test(size=(80, 24)) as pilot:
        screen = await _ready(pilot)
        await pilot.press("e", "enter")  # three options: a–c
        assert screen.phase == "asking" and "not one of the options" in _text(screen, "#result")
        assert not screen.query_one("#rating").display
        answer = screen.query_one("#answer")  # kept and selected: typing replaces it
        assert answer.value == "e" and answer.selected_text == "e" and answer.has_focus
        await pilot.press("end")  # an arrow key keeps it, to be edited
        assert answer.value == "e" and answer.selected_text == ""
        await pilot.press("backspace")
        await pilot.press(_letter_of(screen, "the last"))
        assert answer.value == _letter_of(screen, "the last")
        await pilot.press("enter")
        assert screen.phase == "graded" and "right" in _text(screen, "#result")
        await pilot.press("enter")
        await _ready(pilot)
    assert _reviews() == [("table.hopscotch.which", 3, "right")]


@pytest.mark.slow  # a Pilot review (the fast loop keeps the full answer-rate-undo-finish walk)
async def test_choice_options_are_shuffled_each_time_and_letters_follow(palace_home):
    app = ReviewApp(make_palace(), scope="table.hopscotch.which")
    orders = set()
    async with app.run_test(size=(80, 24)) as pilot:
        for _ in range(12):  # 3 options: 6 orders; 12 showings all alike would be 1 in 6^11
            screen = await _ready(pilot)
            orders.add(_text(screen, "#lines"))
            await pilot.press(_letter_of(screen, "the last"), "enter")
            assert "right" in _text(screen, "#result")
            await pilot.press("1")  # Again: it comes back in this sitting
    assert len(orders) > 1


@pytest.mark.slow  # a Pilot review (the fast loop keeps the full answer-rate-undo-finish walk)
async def test_i_was_right_overrules_a_wrong_verdict(palace_home):
    app = ReviewApp(make_palace(), scope="table.hopscotch.skip")
    async with app.run_test(size=(80, 24)) as pilot:
        screen = await _ready(pilot)
        await pilot.press(*"a handful of frames", "enter")
        assert screen.selected == 1 and "o I was right" in _text(screen, "#rating")
        await pilot.press("o")
        assert "right" in _text(screen, "#result") and screen.selected == 3
        await pilot.press("3")
        await _ready(pilot)
    assert _reviews() == [("table.hopscotch.skip", 3, "overridden")]


@pytest.mark.slow  # a Pilot review (the fast loop keeps the full answer-rate-undo-finish walk)
async def test_a_close_answer_shows_a_diff_and_preselects_no_pass(palace_home):
    app = ReviewApp(make_palace(), scope="stone.shaper")
    async with app.run_test(size=(80, 24)) as pilot:
        screen = await _ready(pilot)
        assert "▁" in _text(screen, "#lines")  # the cloze blank in the live source
        await pilot.press(*"epsilon * epsilon_decy", "enter")
        assert screen.selected == 1  # a near miss is not a pass: the learner decides
        assert "close" in _text(screen, "#result") and "yours vs expected" in _text(
            screen, "#result")
        await pilot.resize_terminal(50, 14)  # survives a small terminal and growing back
        await pilot.pause()
        assert screen.query_one("#rating").region.height >= 1
        await pilot.resize_terminal(120, 40)
        await pilot.pause()
        await pilot.press("2")
        screen = await _ready(pilot)
        await pilot.press(*"0.99", "enter", "enter")
        screen = await _ready(pilot)
        assert screen.phase in ("asking", "done")
    conn = store.connect()
    assert scheduler.load_state(conn, "stone.shaper.cloze").reps == 1
    assert [r[1:] for r in _reviews()] == [(2, "close"), (3, "right")]


@pytest.mark.slow  # a Pilot review (the fast loop keeps the full answer-rate-undo-finish walk)
async def test_an_answer_typed_while_preparing_is_graded_once_ready(palace_home):
    app = ReviewApp(make_palace(), scope="stone.robot")
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        screen = pilot.app.screen
        assert isinstance(screen, ReviewScreen)
        # the predict prompt runs real code in a worker; the box takes typing at once
        assert not screen.query_one("#answer").disabled
        await pilot.press("3", "enter")
        screen = await _ready(pilot)
        assert screen.phase == "graded" and "right" in _text(screen, "#result")


@pytest.mark.slow  # a Pilot review (the fast loop keeps the full answer-rate-undo-finish walk)
async def test_an_empty_enter_while_preparing_is_not_graded(palace_home, monkeypatch):
    import threading

    import palace.screens.review as review_screen

    gate = threading.Event()  # the real prepare runs only once the test opens the gate
    real_prepare = review_screen.prepare

    def gated(*args, **kwargs):
        assert gate.wait(60)
        return real_prepare(*args, **kwargs)

    monkeypatch.setattr(review_screen, "prepare", gated)
    app = ReviewApp(make_palace(), scope="stone.robot")
    async with app.run_test(size=(80, 24)) as pilot:
        try:
            await pilot.pause()
            screen = pilot.app.screen
            assert isinstance(screen, ReviewScreen) and screen.phase == "loading"
            await pilot.press("enter")  # a reflex Enter, before the question is ready
            await pilot.pause()
            assert screen._pending is None
        finally:
            gate.set()  # a failure above must not leave the worker waiting
        screen = await _ready(pilot)
        assert screen.phase == "asking"  # asked, not graded "no answer"
        await pilot.press("3", "enter")
        assert screen.phase == "graded" and "right" in _text(screen, "#result")
    assert _reviews() == []  # nothing rated yet, and no lapse stored


@pytest.mark.slow  # a Pilot review (the fast loop keeps the full answer-rate-undo-finish walk)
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


@pytest.mark.slow  # a Pilot review (the fast loop keeps the full answer-rate-undo-finish walk)
async def test_a_long_cloze_at_80x24_shows_its_blank_with_code_around(palace_home):
    from palace.content import load_palace
    from palace.review.session import CLOZE_BLANK

    app = ReviewApp(load_palace(), scope="drawing-compass.rmsprop.cloze")  # blank at line 41
    async with app.run_test(size=(80, 24)) as pilot:
        screen = await _ready(pilot)
        await pilot.pause()
        box = screen.query_one("#lines-box")
        lines = screen.view.lines
        blank = next(i for i, line in enumerate(lines) if CLOZE_BLANK in line)
        assert blank > box.size.height  # it would be out of view from the top
        assert box.scroll_y + 2 <= blank < box.scroll_y + box.size.height - 2
        answer = screen.query_one("#answer").region
        assert answer.bottom <= screen.query_one(Footer).region.y


@pytest.mark.slow  # a Pilot review (the fast loop keeps the full answer-rate-undo-finish walk)
async def test_flip_cards_show_the_answer_and_the_learner_rates(palace_home):
    app = ReviewApp(make_palace(), scope="table.hopscotch", flip=frozenset({"recall"}))
    async with app.run_test(size=(80, 24)) as pilot:
        screen = await _ready(pilot)
        assert not screen.query_one("#answer").display  # a recall prompt: a flip card
        await pilot.press("space")  # show the answer
        assert screen.phase == "graded" and screen.selected == 3
        assert "Answer: 4" in _text(screen, "#result") and "robot hops" in _text(
            screen, "#result")
        _assert_rating_bar_in_view(screen)
        await pilot.press("2")
        screen = await _ready(pilot)
        assert screen.query_one("#answer").display  # the choice prompt is typed as before
        await pilot.press("ctrl+f")  # flip mode for every kind in this sitting
        await pilot.pause()
        assert not screen.query_one("#answer").display
        await pilot.press("enter", "enter")
        await _ready(pilot)
        await pilot.press("escape")
        assert "Flip cards rated yourself: 2" in _text(screen, "#summary")
    assert [r[1:] for r in _reviews()] == [(2, "self"), (3, "self")]


def test_palace_review_flip_takes_kinds_and_refuses_unknown_ones():
    from palace.commands.review import flip_kinds
    from palace.errors import PalaceError

    assert flip_kinds(None) is False and flip_kinds("all") is True
    assert flip_kinds("recall, Order") == frozenset({"recall", "order"})
    with pytest.raises(PalaceError, match="unknown prompt kind flashcard"):
        flip_kinds("recall,flashcard")


@pytest.mark.slow  # a Pilot review (the fast loop keeps the full answer-rate-undo-finish walk)
async def test_a_graded_cloze_at_80x24_shows_the_story_without_scrolling(palace_home):
    from palace.content import load_palace

    app = ReviewApp(load_palace(), scope="plumb-line.swallowed-five.cloze-done")
    async with app.run_test(size=(80, 24)) as pilot:
        screen = await _ready(pilot)
        await pilot.press(*"done: int", "enter")
        await pilot.pause()
        await pilot.pause()
        assert "wrong" in _text(screen, "#result") and "Story:" in _text(screen, "#result")
        assert "▁" in _text(screen, "#lines")  # the blank's line stays in view
        assert screen.query_one("#review-body").max_scroll_y == 0
        _assert_rating_bar_in_view(screen)
