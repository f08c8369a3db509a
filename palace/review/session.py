"""A review session: which prompts, in which order, and what happens on answer, rate and undo.

The screen (palace/screens/review.py) only draws this; tests drive it directly too.
Order: prompts that are due (oldest due first), then new prompts in route order, up to the
daily new-prompt limit. A session scoped to a room, card or prompt ("quiz me on this") takes
all of its prompts: due first, then new (no daily limit: the learner asked for them), then the
rest, soonest due first.
"""

from __future__ import annotations

import random
import sqlite3
import time
from dataclasses import dataclass, field, replace
from datetime import datetime, timedelta
from typing import Any

from palace.errors import PalaceError
from palace.review import graders, kinds, scheduler, store
from palace.review.graders import Grade
from palace.review.kinds.cloze import BLANK as CLOZE_BLANK  # noqa: F401 - re-exported
from palace.review.scheduler import RatingResult

# Learning steps (1 and 10 minutes in fsrs) come back inside the same sitting, as in Anki.
LEARN_AHEAD = timedelta(minutes=20)


def local_midnight_utc(now: datetime) -> datetime:
    """The start of the learner's local day, as a UTC moment."""
    local = now.astimezone()
    return local.replace(hour=0, minute=0, second=0, microsecond=0)


def scope_prompts(palace: Any, scope: str | None) -> list[Any]:
    """The prompts a scope names: everything, a room id, a card id or a prompt id."""
    prompts = list(palace.prompts())
    if scope is None:
        return prompts
    chosen = [p for p in prompts if scope in (p.room_id, p.card_id, p.id)]
    if not chosen:
        raise PalaceError(f"nothing to review for {scope!r}: no room, card or prompt has that id")
    return chosen


def introduced_today(conn: sqlite3.Connection, now: datetime) -> int:
    start = scheduler.to_text(local_midnight_utc(now))
    return conn.execute("SELECT count(*) FROM prompt_state WHERE first_review >= ?",
                        (start,)).fetchone()[0]


def build_queue(palace: Any, conn: sqlite3.Connection, *, scope: str | None = None,
                new_limit: int | None = None, now: datetime | None = None) -> list[Any]:
    now = scheduler.now_utc() if now is None else now
    prompts = scope_prompts(palace, scope)
    due_at = {row[0]: row[1] for row in conn.execute("SELECT prompt_id, due FROM prompt_state")}
    horizon = scheduler.to_text(now + LEARN_AHEAD)
    due = sorted((p for p in prompts if p.id in due_at and due_at[p.id] <= horizon),
                 key=lambda p: due_at[p.id])
    new = [p for p in prompts if p.id not in due_at]
    if scope is None:
        limit = scheduler.new_limit(conn) if new_limit is None else new_limit
        return due + new[: max(0, limit - introduced_today(conn, now))]
    rest = sorted((p for p in prompts if p.id in due_at and due_at[p.id] > horizon),
                  key=lambda p: due_at[p.id])
    return due + new + rest


@dataclass
class PromptView:
    """What the screen shows for a prompt, and what its grader needs (prepared in a worker:
    predict and cloze run or read project code)."""

    prompt: Any
    room_name: str
    object_name: str
    story: str
    lines: list[str] = field(default_factory=list)  # options, items or code under the question
    grade_context: dict[str, Any] = field(default_factory=dict)
    problem: str = ""  # set when the prompt cannot be asked (its code is broken): it is skipped


def shuffled_order(prompt_id: str, n: int) -> list[int]:
    """A fixed shuffle per prompt (the learner sees the same shuffled list each time)."""
    order = list(range(n))
    rng = random.Random(prompt_id)
    while n > 1 and order == list(range(n)):
        rng.shuffle(order)
    return order


def shuffle_options(view: PromptView, rng: random.Random | None = None) -> None:
    """Each time the prompt is shown: its kind may change the view (a choice shuffles its
    options afresh, so the position of the right option is never something to remember)."""
    if not view.problem:
        kinds.of(view.prompt).on_show(view, rng)


def prepare(palace: Any, prompt: Any) -> PromptView:
    """Build the view of one prompt. May import project code (torch): call it in a worker."""
    card = palace.card(prompt.card_id)
    room = palace.room(prompt.room_id)
    view = PromptView(prompt, room.name, card.object, card.story)
    try:
        kinds.of(prompt).prepare(prompt, view)
    except Exception as exc:  # broken project code must not end the session: skip the prompt
        view.problem = f"{prompt.id}: cannot be asked ({type(exc).__name__}: {exc})"
    return view


@dataclass(frozen=True)
class Rated:
    prompt: Any
    result: RatingResult
    grade: Grade | None
    answer: str = ""


@dataclass(frozen=True)
class Counts:
    """What is left in the sitting, as Anki counts it: never seen, in a learning step, due."""

    new: int
    learning: int
    due: int


@dataclass(frozen=True)
class Summary:
    reviewed: int
    right: int
    seconds: float
    remaining: int
    self_rated: int = 0  # flip cards: rated by the learner, not graded


class ReviewSession:
    """The queue of one sitting, with answer → grade → rate → next, and undo."""

    def __init__(self, palace: Any, conn: sqlite3.Connection | None = None, *,
                 scope: str | None = None, new_limit: int | None = None,
                 now: datetime | None = None) -> None:
        self.palace = palace
        self.conn = conn if conn is not None else store.connect()
        self.scope = scope
        self.scheduler = scheduler.make_scheduler(self.conn)
        self.queue: list[Any] = build_queue(palace, self.conn, scope=scope, new_limit=new_limit,
                                            now=now)
        self.rated: list[Rated] = []
        self.grade: Grade | None = None
        self.answer_text = ""
        self.started = time.monotonic()
        self._shown_at = time.monotonic()
        self.flipped = False

    @property
    def current(self) -> Any | None:
        return self.queue[0] if self.queue else None

    def shown(self) -> None:
        """The current prompt is on screen now (its answer time starts)."""
        self._shown_at = time.monotonic()
        self.grade = None
        self.answer_text = ""
        self.flipped = False

    def reveal(self, view: PromptView | None = None) -> str:
        """Flip-card mode: the answer is shown, nothing is graded, the learner rates
        themself (recorded with verdict 'self'). Returns the answer as the grader shows it."""
        prompt = self.current
        if prompt is None:
            raise PalaceError("the session has no prompt left to show")
        context = view.grade_context if view is not None else {}
        expected = graders.grade(prompt, "", **context).expected
        self.grade, self.answer_text, self.flipped = None, "", True
        self._answered_at = time.monotonic()
        return expected

    def answer(self, text: str, view: PromptView | None = None) -> Grade:
        prompt = self.current
        if prompt is None:
            raise PalaceError("the session has no prompt left to answer")
        context = view.grade_context if view is not None else {}
        grade = graders.grade(prompt, text, **context)  # AskAgain: not an answer, nothing kept
        self.answer_text = graders.clean(text)
        self.grade = grade
        self._answered_at = time.monotonic()
        return self.grade

    def _verdict_text(self) -> str:
        if self.grade is None:
            return "self" if self.flipped else ""
        return "overridden" if self.grade.overridden else self.grade.verdict

    def skip(self) -> None:
        """Drop the current prompt from this sitting (it cannot be asked)."""
        if self.queue:
            self.queue.pop(0)

    def rate(self, rating: int, *, when: datetime | None = None) -> RatingResult:
        """Commit the rating of the current prompt, then move on (the commit comes first)."""
        prompt = self.current
        if prompt is None:
            raise PalaceError("the session has no prompt left to rate")
        duration = int((getattr(self, "_answered_at", time.monotonic()) - self._shown_at) * 1000)
        result = scheduler.rate(self.conn, self.scheduler, prompt.id, rating,
                                answer=self.answer_text,
                                verdict=self._verdict_text(),
                                duration_ms=max(0, duration), when=when)
        self.rated.append(Rated(prompt, result, self.grade, self.answer_text))
        self.queue.pop(0)
        moment = scheduler.now_utc() if when is None else when
        if result.due <= moment + LEARN_AHEAD:
            self.queue.append(prompt)  # a learning step: it comes back later in this sitting
        self.shown()
        return result

    def override(self) -> Grade | None:
        """"I was right": the learner's answer counts as right (recorded as 'overridden', so
        `palace check --overrides` can list it for the content to learn)."""
        if self.grade is None or self.grade.right:
            return self.grade
        self.grade = replace(self.grade, verdict="right", credit=1.0, diff=(),
                             detail="you marked your answer right", overridden=True)
        return self.grade

    def undo(self) -> Rated | None:
        """Take back the last rating (database row and fsrs state). Its prompt is current
        again with the answer and verdict it had, waiting for a new rating."""
        if not self.rated:
            return None
        last = self.rated[-1]
        # The database first: if it refuses (the prompt was rated again in another window,
        # busy, read-only), the rating stays in this session's list, nothing lost.
        scheduler.undo(self.conn, last.result.review_id)
        self.rated.pop()
        # A prompt is in the queue at most once (the learning-step copy a rating queued).
        self.queue = [p for p in self.queue if p.id != last.prompt.id]
        self.queue.insert(0, last.prompt)
        self.shown()
        self.grade, self.answer_text = last.grade, last.answer
        self._answered_at = self._shown_at
        return last

    def counts(self) -> Counts:
        """New / Learning / Due of what is still queued (the current prompt included)."""
        states = dict(self.conn.execute("SELECT prompt_id, state FROM prompt_state"))
        new = learning = due = 0
        for prompt in self.queue:
            state = states.get(prompt.id)
            if state is None:
                new += 1
            elif state == int(scheduler.State.Review):
                due += 1
            else:
                learning += 1
        return Counts(new, learning, due)

    def preview(self) -> dict[int, str]:
        """The interval each rating would give the current prompt: {3: '10m', 4: '3d', …}."""
        prompt = self.current
        if prompt is None:
            return {}
        return {r: scheduler.format_interval(t)
                for r, t in scheduler.preview(self.conn, self.scheduler, prompt.id).items()}

    def next_due(self) -> datetime | None:
        """When the soonest prompt of this scope falls due (None: nothing reviewed yet)."""
        ids = {p.id for p in scope_prompts(self.palace, self.scope)}
        dues = [row[1] for row in self.conn.execute("SELECT prompt_id, due FROM prompt_state")
                if row[0] in ids]
        return scheduler.from_text(min(dues)) if dues else None

    def summary(self) -> Summary:
        return Summary(reviewed=len(self.rated),
                       right=sum(1 for r in self.rated if r.grade is not None and r.grade.right),
                       seconds=time.monotonic() - self.started,
                       remaining=len(self.queue),
                       self_rated=sum(1 for r in self.rated if r.grade is None))
