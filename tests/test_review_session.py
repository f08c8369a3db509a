"""Scheduling through the real fsrs, undo, leeches, queue order, the daily limit and scopes."""

from __future__ import annotations

from datetime import timedelta

import pytest
from test_review_fixtures import make_palace

from palace.errors import PalaceError
from palace.review import scheduler, store
from palace.review.session import ReviewSession, build_queue, prepare


@pytest.fixture
def conn():
    connection = store.connect()
    yield connection
    connection.close()


def test_good_on_a_new_prompt_schedules_it_in_the_future(conn):
    now = scheduler.now_utc()
    result = scheduler.rate(conn, scheduler.make_scheduler(conn), "p.q.r", 3, when=now)
    assert result.due > now + timedelta(minutes=5)
    # a second Good graduates it out of the learning steps: days away
    later = result.due
    second = scheduler.rate(conn, scheduler.make_scheduler(conn), "p.q.r", 3, when=later)
    assert second.due >= later + timedelta(days=1)


def test_again_brings_a_prompt_back_soon(conn):
    sched = scheduler.make_scheduler(conn)
    now = scheduler.now_utc()
    for _ in range(3):  # learn it until it is days away
        last = now
        now = scheduler.rate(conn, sched, "p.q.r", 3, when=now).due
    assert now - last > timedelta(days=1)
    again = scheduler.rate(conn, sched, "p.q.r", 1, when=now)
    assert again.due - now <= timedelta(minutes=10)
    assert scheduler.load_state(conn, "p.q.r").lapses == 1


def test_desired_retention_is_a_stored_setting(conn):
    assert scheduler.make_scheduler(conn).desired_retention == 0.9
    scheduler.set_desired_retention(conn, 0.85)
    assert scheduler.make_scheduler(conn).desired_retention == 0.85
    with pytest.raises(PalaceError):
        scheduler.set_desired_retention(conn, 1.5)


def test_undo_restores_the_row_and_the_fsrs_state_exactly(conn):
    sched = scheduler.make_scheduler(conn)
    now = scheduler.now_utc()
    first = scheduler.rate(conn, sched, "p.q.r", 3, when=now)
    before = scheduler.load_state(conn, "p.q.r")
    second = scheduler.rate(conn, sched, "p.q.r", 1, when=now + timedelta(minutes=11))
    assert scheduler.undo(conn, second.review_id) == "p.q.r"
    assert scheduler.load_state(conn, "p.q.r") == before
    assert conn.execute("SELECT count(*) FROM reviews").fetchone()[0] == 1
    scheduler.undo(conn, first.review_id)  # undoing the first rating makes it new again
    assert scheduler.load_state(conn, "p.q.r") is None
    assert conn.execute("SELECT count(*) FROM reviews").fetchone()[0] == 0


def test_eight_lapses_make_a_leech(conn):
    sched = scheduler.make_scheduler(conn, fuzz=False)
    now = scheduler.now_utc()
    for _ in range(scheduler.LEECH_LAPSES):
        while scheduler.load_state(conn, "bad.story.x") is None or \
                scheduler.load_state(conn, "bad.story.x").card.state != scheduler.State.Review:
            now = scheduler.rate(conn, sched, "bad.story.x", 3, when=now).due
        result = scheduler.rate(conn, sched, "bad.story.x", 1, when=now)
        now = result.due
    assert result.leech
    assert scheduler.leeches(conn) == [("bad.story.x", scheduler.LEECH_LAPSES)]  # not "other"


def test_queue_due_first_oldest_first_then_new_in_route_order(conn):
    palace = make_palace()
    ids = [p.id for p in palace.prompts()]
    sched = scheduler.make_scheduler(conn)
    past = scheduler.now_utc() - timedelta(days=30)
    # the last two prompts were learned long ago; ids[-1] fell due before ids[-2]
    for prompt_id, days in ((ids[-2], 3), (ids[-1], 1)):
        when = past + timedelta(days=days)
        scheduler.rate(conn, sched, prompt_id, 3, when=when)
    queue = [p.id for p in build_queue(palace, conn, new_limit=100)]
    assert queue[:2] == [ids[-1], ids[-2]]
    assert queue[2:] == ids[:-2]


def test_the_daily_new_limit_counts_prompts_introduced_today(conn):
    palace = make_palace(extra_recall=10)
    scheduler.set_new_limit(conn, 4)
    session = ReviewSession(palace, conn)
    assert len(session.queue) == 4
    for _ in range(2):
        session.answer("a")
        session.rate(3)
    # two new ones seen today: a fresh sitting offers the two left of today's four
    again = ReviewSession(palace, conn)
    assert [p.id for p in again.queue if scheduler.load_state(conn, p.id) is None] == \
        [p.id for p in palace.prompts()][2:4]
    tomorrow = scheduler.now_utc() + timedelta(days=1)
    assert len([p for p in build_queue(palace, conn, now=tomorrow)
                if scheduler.load_state(conn, p.id) is None]) == 4
    assert len(ReviewSession(palace, conn, new_limit=0).queue) == 2  # only the learning ones


def test_removed_prompts_keep_history_but_stop_showing_new_ones_arrive(conn):
    sched = scheduler.make_scheduler(conn)
    scheduler.rate(conn, sched, "gone.card.prompt", 1)
    palace = make_palace(extra_recall=1)
    queue = build_queue(palace, conn, new_limit=100)
    assert "gone.card.prompt" not in [p.id for p in queue]
    assert len(queue) == len(palace.prompts())
    assert conn.execute("SELECT count(*) FROM reviews WHERE prompt_id = 'gone.card.prompt'"
                        ).fetchone()[0] == 1


def test_a_scoped_session_quizzes_every_prompt_of_the_room_or_card(conn):
    palace = make_palace(extra_recall=20)
    scheduler.set_new_limit(conn, 1)
    room = ReviewSession(palace, conn, scope="stone")
    assert {p.room_id for p in room.queue} == {"stone"} and len(room.queue) == 23
    card = ReviewSession(palace, conn, scope="table.hopscotch")
    assert [p.id for p in card.queue] == [p.id for p in palace.card("table.hopscotch").prompts]
    with pytest.raises(PalaceError, match="no-such-room"):
        ReviewSession(palace, conn, scope="no-such-room")


def test_a_session_answer_rate_undo_and_summary(conn):
    palace = make_palace()
    session = ReviewSession(palace, conn, new_limit=2)
    first, second = session.queue
    assert session.answer("four").right  # table.hopscotch.skip
    session.rate(session.grade.suggested_rating)
    assert session.current is second
    view = prepare(palace, second)
    assert view.room_name == "Table" and view.object_name == "Hopscotch"
    assert session.answer("a", view).verdict == "wrong"
    session.rate(1)
    assert session.summary().reviewed == 2 and session.summary().right == 1
    assert session.undo().prompt is second
    assert session.current is second
    assert session.grade.verdict == "wrong" and session.answer_text == "a"  # as it was
    assert session.summary().reviewed == 1
    assert conn.execute("SELECT count(*) FROM reviews").fetchone()[0] == 1
    # Good on a new prompt is a 10-minute learning step: it comes back in this sitting, once
    assert [p.id for p in session.queue].count(first.id) == 1
    row = conn.execute("SELECT answer, verdict, rating FROM reviews").fetchone()
    assert tuple(row) == ("four", "right", 3)


def test_prepare_builds_what_each_kind_shows(conn):
    palace = make_palace()
    views = {p.kind + p.id[-3:]: prepare(palace, p) for p in palace.prompts()}
    assert all(not v.problem for v in views.values()), [v.problem for v in views.values()]
    cloze = next(v for v in views.values() if v.prompt.kind == "cloze")
    assert "epsilon * epsilon_decay" not in "\n".join(cloze.lines)
    assert any("▁" in line for line in cloze.lines)
    order = next(v for v in views.values() if v.prompt.kind == "order")
    assert sorted(order.grade_context["shown_order"]) == [0, 1, 2, 3]
    assert order.grade_context["shown_order"] != [0, 1, 2, 3]
    predict = next(v for v in views.values() if v.prompt.kind == "predict")
    assert predict.grade_context["expected_value"] == 3
    peg = next(v for v in views.values() if v.prompt.kind == "peg")
    assert peg.grade_context["word_to_number"]("fire") == "84"


def test_next_due_after_an_easy_rating(conn):
    from palace.screens.review import describe_due

    palace = make_palace()
    session = ReviewSession(palace, conn, scope="table.hopscotch.skip")
    assert session.next_due() is None
    session.answer("4")
    session.rate(4)  # Easy on a new prompt: days away, not back in this sitting
    assert session.current is None
    due = session.next_due()
    assert due is not None and due - scheduler.now_utc() > timedelta(days=1)
    assert describe_due(due).endswith("days")
    assert describe_due(scheduler.now_utc() + timedelta(minutes=9, seconds=50)) == "in 10 min"


def test_i_was_right_is_recorded_and_listed_by_palace_check_overrides(palace_home, capsys):
    from palace.cli import main
    from palace.content import load_palace

    palace = load_palace()
    conn = store.connect()
    session = ReviewSession(palace, conn, scope="drawing-table.bottomless-ledger.outputs")
    assert session.answer("a trio of actions").verdict == "wrong"
    assert session.override().right
    session.rate(3)
    row = conn.execute("SELECT answer, verdict, rating FROM reviews").fetchone()
    assert tuple(row) == ("a trio of actions", "overridden", 3)
    conn.close()
    assert main(["check", "--overrides"]) == 0
    out = capsys.readouterr().out
    assert "content/rooms/drawing-table.toml:" in out
    assert "drawing-table.bottomless-ledger.outputs: 'a trio of actions' marked right 1×" in out
    assert out.rstrip().endswith("1 overridden answer")


@pytest.mark.slow  # a fresh interpreter, so that nothing heavy is imported yet
def test_preparing_a_cloze_imports_what_grading_it_needs():
    """A cloze is prepared in a worker and graded on the UI thread: the first grade must not
    import torch (seconds of a frozen screen)."""
    import subprocess
    import sys

    code = ("import sys\n"
            "from palace.content import load_palace\n"
            "from palace.review import graders\n"
            "from palace.review.session import prepare\n"
            "palace = load_palace()\n"
            "prompt = next(p for p in palace.prompts() if p.kind == 'cloze')\n"
            "view = prepare(palace, prompt)\n"
            "before = set(sys.modules)\n"
            "graders.grade(prompt, 'foo(bar)', **view.grade_context)\n"
            "print(sorted(m for m in set(sys.modules) - before\n"
            "             if m.split('.')[0] in ('torch', 'numpy', 'gymnasium')))\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "[]", done.stdout[-500:]
