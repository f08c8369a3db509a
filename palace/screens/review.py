"""The Review screen: type an answer, see it graded, rate it 1–4, and on to the next prompt.

The palace location (room and object) is the cue above every question. After Enter the
grader's verdict, a diff for near misses, the answer and the card's story are shown above the
rating bar: the four ratings, each with the interval fsrs would give ("3 Good · 10m"), the
grader's suggestion preselected (Enter accepts it). `o` ("I was right") overrules a wrong
verdict. Each rating is committed to SQLite before the next prompt appears. ctrl+z (or `u`
when the answer box is not focused) undoes the last rating and shows its answer and verdict
again; Escape ends the sitting with a summary.
"""

from __future__ import annotations

import sqlite3
import threading
from datetime import UTC, datetime
from typing import Any

from rich.syntax import Syntax
from rich.text import Text
from textual import on, work
from textual.app import App, ComposeResult
from textual.binding import Binding
from textual.containers import VerticalScroll
from textual.screen import Screen
from textual.widgets import Footer, Header, Input, Static

from palace.errors import OneLineCrash, PalaceError
from palace.review import flip as flip_setting
from palace.review import kinds
from palace.review.graders import AskAgain, Grade
from palace.review.scheduler import RATING_NAMES
from palace.review.session import (
    PromptView,
    ReviewSession,
    prepare,
    shuffle_options,
)
from palace.review.store import DatabaseBusy

RETRY_S = 2.0  # a rating refused as busy is tried again this often
MAX_ANSWER = 500  # characters an answer may have

VERDICT_STYLE = {"right": ("✓ right", "bold green"), "close": ("≈ close", "bold yellow"),
                 "wrong": ("✗ wrong", "bold red")}


def diff_text(grade: Grade) -> Text:
    """The near miss against the expected answer: extra letters struck red, missing green."""
    text = Text("  yours vs expected: ")
    for op, part in grade.diff:
        style = {"=": "", "-": "bold green underline", "+": "red strike"}[op]
        text.append(part, style=style)
    return text


def format_seconds(seconds: float) -> str:
    minutes, secs = divmod(int(round(seconds)), 60)
    return f"{minutes}:{secs:02d}"


def describe_due(due: datetime) -> str:
    """'now', 'in 9 min', 'in 5 h', 'in 3 days' (rounded, for the summary)."""
    seconds = (due - datetime.now(UTC)).total_seconds()
    if seconds <= 60:
        return "now"
    if seconds < 3600:
        return f"in {round(seconds / 60)} min"
    if seconds < 86400:
        return f"in {round(seconds / 3600)} h"
    days = round(seconds / 86400)
    return f"in {days} day{'s' if days != 1 else ''}"


class ReviewScreen(Screen):
    """A review sitting: everything due (scope None), or one room's or card's prompts."""

    DEFAULT_CSS = """
    ReviewScreen #review-body { padding: 0 1; height: 1fr; }
    ReviewScreen #cue { color: $accent; text-style: bold; height: auto; }
    ReviewScreen #question { margin-top: 1; height: auto; }
    ReviewScreen #lines-box { height: auto; max-height: 12; margin-top: 1; }
    ReviewScreen #lines { height: auto; color: $text-muted; }
    ReviewScreen #answer { margin-top: 1; }
    ReviewScreen #result { height: auto; margin-top: 1; }
    ReviewScreen #rating { height: auto; padding: 0 1; background: $boost; }
    ReviewScreen #summary { height: auto; padding: 1 2; border: round $accent; }
    """

    BINDINGS = [
        Binding("escape", "finish", "End session"),
        Binding("1", "rate(1)", "Again", show=False),
        Binding("2", "rate(2)", "Hard", show=False),
        Binding("3", "rate(3)", "Good", show=False),
        Binding("4", "rate(4)", "Easy", show=False),
        Binding("enter", "accept", "Accept rating", show=False),
        Binding("o", "override", "I was right", show=False),
        Binding("space", "accept", "Show / accept", show=False),
        Binding("ctrl+f", "toggle_flip", "Flip this kind", priority=True),
        Binding("u", "undo", "Undo", show=False),
        Binding("ctrl+z", "undo", "Undo", priority=True),  # works while typing, too
    ]

    def __init__(self, scope: str | None = None, *, new_limit: int | None = None,
                 flip: bool | frozenset[str] | None = None) -> None:
        super().__init__()
        self.scope = scope
        self.new_limit = new_limit
        # Flip-card mode (Anki's way): True for every prompt, or the kinds named; None: the
        # setting saved in the review database (palace/review/flip.py), read on mount
        self.flip: bool | frozenset[str] | None = flip
        self.session: ReviewSession | None = None
        self.view: PromptView | None = None
        self.phase = "loading"  # loading → asking → graded → … → done
        self.selected = 3
        self._queued_rating: tuple[str, int] | None = None  # (prompt id, rating) while busy
        self._pending: str | None = None  # an answer submitted while the prompt was preparing
        self._views: dict[str, PromptView] = {}
        self._prepare_lock = threading.Lock()  # project code (predict) runs one at a time

    def compose(self) -> ComposeResult:
        yield Header()
        with VerticalScroll(id="review-body"):
            yield Static("", id="cue")
            yield Static("Opening the review…", id="question")
            with VerticalScroll(id="lines-box"):
                yield Static("", id="lines")
            # max_length: 10,000 typed characters froze the screen for 12 s; no answer is long.
            yield Input(placeholder="type your answer, Enter to check", id="answer",
                        max_length=MAX_ANSWER)
            yield Static("", id="result")
            yield Static("", id="summary")
        yield Static("", id="rating")  # outside the scroll: the 1–4 choice is always in view
        yield Footer()

    def on_mount(self) -> None:
        self.sub_title = "Review" + (f" · {self.scope}" if self.scope else "")
        self.query_one("#rating").display = False
        self.query_one("#summary").display = False
        self.query_one("#rating").display = False
        try:
            self.session = ReviewSession(self.app.palace, scope=self.scope,
                                         new_limit=self.new_limit)
        except PalaceError as exc:
            self.phase = "done"
            self.query_one("#answer").display = False
            self.query_one("#question", Static).update(Text(f"Review unavailable: {exc}",
                                                            style="bold red"))
            return
        if self.flip is None:
            self.flip = flip_setting.load(self.session.conn)
        if getattr(self.session.conn, "read_only", False):
            self.notify("The review database is read-only (its file or folder is not "
                        "writable): you can review, but no rating is saved.",
                        title="Read-only", severity="warning", timeout=15)
        self.next_prompt()

    def on_unmount(self) -> None:
        if self.session is not None:
            self.session.conn.close()

    # -- showing a prompt ------------------------------------------------------------------

    def next_prompt(self) -> None:
        session = self.session
        assert session is not None
        prompt = session.current
        if prompt is None:
            self.show_summary(finished=True)
            return
        self.phase = "loading"
        self._pending = None
        answer = self.query_one("#answer", Input)
        answer.value = ""
        answer.disabled = False  # typing ahead is kept; Enter is graded once it is ready
        answer.display = True
        answer.placeholder = kinds.of(prompt).placeholder
        answer.focus()
        self.query_one("#result", Static).update("")
        self.query_one("#rating", Static).display = False
        self.query_one("#lines-box").display = True
        self.query_one("#lines-box").styles.max_height = 12
        for selector in ("#question", "#result"):
            self.query_one(selector).styles.margin = (1, 0, 0, 0)
        self._show_cue(prompt)
        self.query_one("#question", Static).update(Text(prompt.question))
        self.query_one("#lines", Static).update("")
        if prompt.id in self._views:  # prepared ahead (or shown before an undo)
            self.show_view(self._views[prompt.id])
        else:
            self.query_one("#lines", Static).update("preparing… (type ahead: your answer is "
                                                    "checked once it is ready)")
            self.prepare_view(prompt)

    def _show_cue(self, prompt: Any) -> None:
        assert self.session is not None
        counts = self.session.counts()  # as Anki counts them, in the header
        # the counts first: a narrow header cuts the end, and the scope matters least
        self.sub_title = (f"New {counts.new} · Learning {counts.learning} · Due {counts.due}"
                          f" — Review{f' · {self.scope}' if self.scope else ''}")
        if getattr(self.session.conn, "read_only", False):  # the banner stays in the header
            self.sub_title += " · READ-ONLY: ratings are not saved"
        self.query_one("#cue", Static).update(self._place(prompt))

    def _place(self, prompt: Any) -> str:
        palace = self.app.palace
        room = palace.room(prompt.room_id)
        return f"Room {room.number} · {room.name} — {palace.card(prompt.card_id).object}"

    def _prepared(self, prompt: Any) -> PromptView:
        with self._prepare_lock:
            if prompt.id not in self._views:
                self._views[prompt.id] = prepare(self.app.palace, prompt)
            return self._views[prompt.id]

    @work(thread=True, exclusive=True, group="prepare")
    def prepare_view(self, prompt: Any) -> None:
        """predict and cloze prompts run or read project code: keep it off the UI thread."""
        view = self._prepared(prompt)
        self.app.call_from_thread(self.show_view, view)

    @work(thread=True, exclusive=True, group="prefetch")
    def prefetch(self, prompts: list[Any]) -> None:
        """Prepare the next prompts while the learner answers this one (a predict can take
        seconds the first time torch and the environment load)."""
        for prompt in prompts:
            self._prepared(prompt)

    def show_view(self, view: PromptView) -> None:
        session = self.session
        if (session is None or self.phase == "done" or session.current is None
                or session.current.id != view.prompt.id):
            return  # the learner moved on (undo, finish) while it was being prepared
        self._views[view.prompt.id] = view
        if view.problem:
            self.notify(view.problem, severity="warning", title="Skipped")
            session.skip()
            self.next_prompt()
            return
        self.view = view
        shuffle_options(view)  # a choice's options in a fresh order every time it is shown
        code = "\n".join(view.lines)
        kind = kinds.of(view.prompt)
        if kind.shows_code:
            self.query_one("#lines", Static).update(Syntax(code, "python", theme="ansi_dark",
                                                           background_color="default"))
            blank = kind.focus_line(view)
            box = self.query_one("#lines-box", VerticalScroll)  # the blank and the code around
            self.call_after_refresh(box.scroll_to, y=max(0, blank - 4), animate=False)
        else:
            self.query_one("#lines", Static).update(Text(code))
        answer = self.query_one("#answer", Input)
        answer.display = True
        answer.disabled = False
        answer.focus()
        session.shown()
        self.phase = "asking"
        if self._flips(view.prompt):
            answer.display = False
            self.set_focus(None)
            self.query_one("#result", Static).update(Text(
                "Flip card: say the answer to yourself, then Enter or space shows it "
                "(ctrl+f: type answers again)", style="dim"))
        self.prefetch(list(session.queue[1:3]))
        if self._pending is not None:  # Enter was pressed while it was preparing
            pending, self._pending = self._pending, None
            self._check(pending)

    # -- answering and rating --------------------------------------------------------------

    @on(Input.Submitted, "#answer")
    def check_answer(self, event: Input.Submitted) -> None:
        event.stop()
        if self.phase == "loading" and self.session is not None:
            if not event.value.strip():  # a reflex Enter before the question is on screen is
                return  # not "no answer": grading it would feed the schedule a false lapse
            self._pending = event.value
            self.query_one("#lines", Static).update("preparing… your answer is checked as "
                                                    "soon as the prompt is ready")
            return
        if self.phase != "asking" or self.session is None:
            return
        self._check(event.value)

    def _check(self, value: str) -> None:
        assert self.session is not None
        try:
            grade = self.session.answer(value, self.view)
        except AskAgain as exc:  # not an answer (a letter that is no option): ask again
            self.query_one("#result", Static).update(Text(f"? {exc}", style="bold yellow"))
            answer = self.query_one("#answer", Input)
            answer.focus()  # the answer stays, all of it selected: typing replaces it (a letter
            answer.select_all()  # that is no option), an arrow key keeps it to make it precise
            return
        self._show_graded(grade)

    def _show_graded(self, grade: Grade) -> None:
        self.phase = "graded"
        self.selected = grade.suggested_rating
        answer = self.query_one("#answer", Input)
        answer.disabled = True
        answer.display = False  # the answer is repeated in the verdict: room for the story
        self._fold_lines()
        self.query_one("#result", Static).update(self._result_text(grade))
        self._show_rating()
        self.set_focus(None)
        self.query_one("#review-body", VerticalScroll).scroll_to(y=0, animate=False)

    def _fold_lines(self) -> None:
        """Room for the verdict and the story: options and items go (the verdict names the
        answer); code (a cloze) keeps only the focus line (its blank) and one either side."""
        for selector in ("#question", "#result"):  # the blank rows go first
            self.query_one(selector).styles.margin = (0, 0, 0, 0)
        box = self.query_one("#lines-box", VerticalScroll)
        if self.view is None or not kinds.of(self.view.prompt).shows_code:
            box.display = False
            return
        blank = kinds.of(self.view.prompt).focus_line(self.view)
        box.styles.max_height = 3
        self.call_after_refresh(box.scroll_to, y=max(0, blank - 1), animate=False)

    def action_override(self) -> None:
        """"I was right": the answer counts as right; the learner still picks the rating."""
        if self.phase != "graded" or self.session is None or self.session.grade is None:
            return
        if self.session.grade.right:
            return
        grade = self.session.override()
        assert grade is not None
        self._show_graded(grade)
        self.notify("Counted as right. Your answer is listed by `palace check --overrides` so "
                    "the prompt can learn it.", title="I was right")

    def _result_text(self, grade: Grade) -> Text:
        label, style = VERDICT_STYLE[grade.verdict]
        typed = self.session.answer_text if self.session else ""
        text = Text("You: ", style="bold").append(typed[:200] or "(nothing)").append("   ")
        text.append(label, style=style)
        if grade.detail:
            text.append(f"  {grade.detail}")
        if grade.diff:
            text.append("\n").append_text(diff_text(grade))
        text.append("\nAnswer: ", style="bold").append(grade.expected)
        prompt = self.session.current if self.session else None
        if prompt is not None and prompt.explain:
            text.append("\n" + " ".join(prompt.explain.split()))
        if self.view is not None and self.view.story:
            story = " ".join(self.view.story.split())  # the TOML's line breaks are not the text's
            text.append("\nStory: ", style="bold").append(story, style="italic")
        return text

    def _show_rating(self) -> None:
        assert self.session is not None
        try:
            intervals = self.session.preview()
        except (ArithmeticError, ValueError):  # a stored state fsrs cannot schedule (stability 0)
            intervals = {}
        text = Text("Rate ")
        for number, name in RATING_NAMES.items():
            chosen = number == self.selected
            label = f"{number} {name} · {intervals.get(number, '?')}"
            style = "reverse bold" if chosen else ""
            text.append(f"▸{label}◂" if chosen else f" {label} ", style=style)
            text.append(" ")
        hints = ["Enter accepts"]
        grade = self.session.grade
        if grade is not None and not grade.right:
            hints.append("o I was right")
        text.append("\n" + " · ".join(hints), style="dim")
        rating = self.query_one("#rating", Static)
        rating.update(text)
        rating.display = True

    def action_rate(self, rating: int) -> None:
        if self.phase != "graded" or self.session is None:
            return
        try:
            result = self.session.rate(rating)  # committed before anything else happens
        except DatabaseBusy:  # another palace holds the lock: keep the rating and try again
            prompt = self.session.current
            self._queued_rating = (prompt.id if prompt else "", rating)
            self.notify("The review database is busy (another palace is writing): your "
                        f"rating is queued and retried in {RETRY_S:g} s.", title="Database busy",
                        severity="warning")
            self.set_timer(RETRY_S, self._retry_rating)
            return
        except (PalaceError, ValueError, ArithmeticError, sqlite3.DatabaseError) as exc:
            # Read-only database, or a stored state fsrs cannot schedule (a due date in year
            # 1): nothing was written (the transaction rolled back); say so, keep the screen.
            self.notify(f"Your rating was not saved: {' '.join(str(exc).split())[:160]}",
                        title="Not saved", severity="error")
            return
        self._queued_rating = None
        if result.leech:
            self.notify("This prompt has lapsed 8 times: the story is not working. Rewrite it "
                        "on its card.", title="Leech", severity="warning")
        self.next_prompt()

    def _retry_rating(self) -> None:
        queued = self._queued_rating
        current = self.session.current if self.session is not None else None
        if queued and self.phase == "graded" and current is not None and current.id == queued[0]:
            self.action_rate(queued[1])
            if self._queued_rating is None:
                self.notify("Your queued rating is saved.", title="Database free again")

    def _flips(self, prompt: Any) -> bool:
        return flip_setting.flips(self.flip or False, prompt.kind)

    def action_toggle_flip(self) -> None:
        """Flip cards on or off for the current prompt's kind (every kind when no prompt is
        shown), saved in the review database for the next review."""
        prompt = self.view.prompt if self.view is not None else None
        all_kinds = {p.kind for p in self.app.palace.prompts()}
        if prompt is None:
            self.flip = self.flip is not True
        else:
            self.flip = flip_setting.toggled(self.flip or False, prompt.kind, all_kinds)
        saved = " (saved)"
        conn = self.session.conn if self.session is not None else None
        try:
            if conn is None or getattr(conn, "read_only", False):
                saved = " (this review only: the database is read-only)"
            else:
                flip_setting.save(conn, self.flip)
        except (DatabaseBusy, sqlite3.Error):
            saved = " (not saved: the database is busy)"
        what = "every kind" if prompt is None else f"{prompt.kind} prompts"
        on = self.flip is True or (prompt is not None and self._flips(prompt))
        self.notify(f"Flip cards for {what}: " + ("show the answer and rate yourself" if on else
                    "typed answers, the grader checks them") + saved, title="Review mode")
        if self.phase == "asking" and self.view is not None:
            self.show_view(self.view)

    def reveal(self) -> None:
        """Flip mode: show the answer and the story; the learner rates (Good preselected)."""
        assert self.session is not None
        expected = self.session.reveal(self.view)
        self.phase = "graded"
        self.selected = 3
        self._fold_lines()
        text = Text("Answer: ", style="bold").append(expected)
        prompt = self.session.current
        if prompt is not None and prompt.explain:
            text.append("\n" + " ".join(prompt.explain.split()))
        if self.view is not None and self.view.story:
            text.append("\nStory: ", style="bold").append(" ".join(self.view.story.split()),
                                                           style="italic")
        self.query_one("#result", Static).update(text)
        self._show_rating()
        self.set_focus(None)

    def action_accept(self) -> None:
        if self.phase == "asking" and self.view is not None and self._flips(self.view.prompt):
            self.reveal()
            return
        if self.phase == "graded":
            self.action_rate(self.selected)
        elif self.phase == "done":
            self.dismiss_screen()

    def action_undo(self) -> None:
        if self.session is None:
            return
        try:
            last = self.session.undo()
        except PalaceError as exc:  # rated again elsewhere, busy or read-only: nothing undone
            self.notify(f"Nothing was undone: {exc}", title="Undo", severity="warning")
            return
        if last is None:
            self.notify("Nothing to undo in this session.")
            return
        self.query_one("#summary").display = False
        self.notify(f"Undid the rating of {last.prompt.id}: rate it again.")
        self.next_prompt()
        if last.grade is not None and last.prompt.id in self._views:
            self.view = self._views[last.prompt.id]
            self.session.grade, self.session.answer_text = last.grade, last.answer
            self._show_graded(last.grade)

    # -- the end ---------------------------------------------------------------------------

    def action_finish(self) -> None:
        if self.phase == "done":
            self.dismiss_screen()
        else:
            self.show_summary(finished=False)

    def show_summary(self, finished: bool) -> None:
        self.phase = "done"
        session = self.session
        assert session is not None
        summary = session.summary()
        graded = summary.reviewed - summary.self_rated
        share = f" ({summary.right / graded:.0%})" if graded else ""
        head = "All done for now." if finished else "Session ended."
        lines = [head, f"Reviewed: {summary.reviewed}", f"Right: {summary.right}{share}",
                 f"Time: {format_seconds(summary.seconds)}"]
        if summary.self_rated:
            lines.insert(3, f"Flip cards rated yourself: {summary.self_rated}")
        if summary.remaining:
            lines.append(f"Still waiting: {summary.remaining}")
        elif (due := session.next_due()) is not None:
            lines.append(f"Next prompt due: {describe_due(due)}")
        lines.append("\nEscape or Enter to leave · u undoes the last rating")
        self.query_one("#answer").display = False
        self.query_one("#result", Static).update("")
        self.query_one("#rating", Static).display = False
        summary_box = self.query_one("#summary", Static)
        summary_box.update("\n".join(lines))
        summary_box.display = True
        self.set_focus(None)

    def dismiss_screen(self) -> None:
        if len(self.app.screen_stack) > 2 or not isinstance(self.app, ReviewApp):
            self.app.pop_screen()
        else:
            self.app.exit()


class ReviewApp(OneLineCrash, App):
    """`palace review`: the palace opened straight on a review sitting."""

    TITLE = "DQN Palace"
    # The same footer label as the palace and `palace play` ("^p Commands", not Textual's
    # "palette").
    BINDINGS = [Binding("ctrl+p", "command_palette", "Commands", show=False)]

    def __init__(self, palace: Any, scope: str | None = None,
                 new_limit: int | None = None, flip: bool | frozenset[str] | None = None) -> None:
        super().__init__()
        self.palace = palace
        self.scope = scope
        self.new_limit = new_limit
        self.flip = flip

    def on_mount(self) -> None:
        self.push_screen(ReviewScreen(self.scope, new_limit=self.new_limit, flip=self.flip))
