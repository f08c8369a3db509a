"""A card: one object of a room — the scene first, then the idea, the live code, the experiment."""

from __future__ import annotations

from typing import Any

from textual import work
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import VerticalScroll
from textual.markup import escape
from textual.screen import Screen
from textual.widgets import Button, Footer, Header, Input, Markdown, Static, Switch

from palace.review import kinds
from palace.screens.room import RoomScreen
from palace.widgets.code_view import CodeView
from palace.widgets.demo_panel import DemoPanel


class CardScreen(Screen):
    """One object of a room, over the real code it stands for."""

    CSS_PATH = "card.tcss"

    BINDINGS = [
        # Short descriptions fit the footer at 80 columns (with t Workshop on a card with
        # exercises); the help screen shows the tooltips.
        Binding("n", "walk(1)", "Next", tooltip="Next object (into the next room at its end)"),
        Binding("b", "walk(-1)", "Previous", tooltip="Previous object"),
        Binding("d", "run_demo", "Run", tooltip="Run the experiment with the values typed"),
        Binding("r", "quiz", "Quiz", tooltip="Quiz me on this card's prompts"),
        Binding("w", "watch", "Watch", tooltip="Watch the shipped agent play Pong"),
        Binding("t", "workshop", "Workshop", tooltip="Write or repair this card's functions (the Workshop)"),
        Binding("escape", "back", "Back", tooltip="Back to the room (from a value box: leave the box)"),
        Binding("question_mark", "app.help", "Help", key_display="?"),
        # Jumps along the card; they are listed under the title and on the help screen.
        Binding("s", "jump('story')", "Story", show=False, tooltip="Jump to the scene (story)"),
        Binding("m", "jump('meaning')", "Meaning", show=False, tooltip="Jump to what it means"),
        Binding("c", "jump('code')", "Code", show=False, tooltip="Jump to the live code"),
        Binding("e", "jump('demo')", "Experiment", show=False, tooltip="Jump to the experiment"),
        Binding("p", "jump('prompts')", "Prompts", show=False, tooltip="Jump to the prompts"),
        Binding("f", "fold", "Fold code", show=False, tooltip="Show long code whole, or fold it again"),
        Binding("x", "reset_demo", "Reset values", show=False,
                tooltip="Put the experiment's values back to their defaults"),
    ]

    # section → the id of the widget a jump scrolls to the top
    JUMPS = {"story": "section-story", "meaning": "section-meaning", "code": "section-code",
             "demo": "section-demo", "prompts": "section-prompts"}

    def __init__(self, card_id: str) -> None:
        super().__init__(name=card_id)
        self.card_id = card_id

    @property
    def card(self) -> Any:
        return self.app.palace.card(self.card_id)

    def check_action(self, action: str, parameters: tuple[object, ...]) -> bool | None:
        """Keys of a card's own actions show (and work) only on the cards that have them."""
        if action == "watch":
            return "watch" in self.card.actions
        if action == "workshop":
            return bool(self.exercise_ids)
        return True

    def action_watch(self) -> None:
        self.app.open_watch()

    @property
    def exercise_ids(self) -> list[str]:
        """This card's Workshop exercises (TOML only, no torch; none for a broken folder)."""
        if not hasattr(self, "_exercise_ids"):
            from palace.workshop.progress import exercises_of

            self._exercise_ids = [e.id for e in exercises_of(self.app.palace) if e.card == self.card_id]
        return self._exercise_ids

    def action_workshop(self) -> None:
        from palace.screens.workshop import WorkshopScreen

        self.app.push_screen(WorkshopScreen(card_id=self.card_id))

    def compose(self) -> ComposeResult:
        card = self.card
        room, index = self.app.find_card(self.card_id)
        yield Header()
        with VerticalScroll(id="card"):
            jumps = ["s story", "m meaning"] + (["c code"] if card.code else []) + (
                ["e experiment"] if card.demo else []) + (["p prompts"] if card.prompts else []) + (
                ["t workshop"] if self.exercise_ids else [])
            yield Static(
                f"[b]{escape(card.object)}[/b] — {escape(card.concept)}\n"
                f"[dim]Room {room.number} · {escape(room.name)} · object {index + 1} of {len(room.cards)}"
                f" · card {escape(card.id)}[/dim]\n"
                f"[dim]jump: {' · '.join(jumps)}[/dim]",
                id="card-title",
            )
            yield from _section("The scene — picture it", "story", Markdown(card.story))
            yield from _section("What it means", "meaning", Markdown(card.meaning))
            yield from _section("Why DQN needs it", "why", Markdown(card.why))
            if card.formula:
                yield from _section("Formula", "formula", Static(escape(card.formula), id="formula"))
            if card.paper_check:
                yield from _section("Paper check", "paper-check", Markdown(card.paper_check))
            if card.code:
                yield Static("[b]Live code[/b] — read from the running project",
                             classes="section-title", id="section-code")
                for n, ref in enumerate(card.code):
                    yield CodeView(ref, focus=code_focus(card, ref), id=f"code-{n}")
            if card.demo:
                demo_name = card.demo.partition(":")[2]
                yield Static(f"[b]Experiment[/b] — change a value, then Run "
                             f"[dim](palace demo {room.number} {escape(demo_name)})[/dim]",
                             classes="section-title", id="section-demo")
                yield DemoPanel(card.demo, id="demo")
            if card.prompts:
                count = len(card.prompts)
                yield Static(f"[b]Test yourself[/b] — {count} prompt{'s' if count != 1 else ''}"
                             f" [dim](palace review {escape(card.id)})[/dim]",
                             classes="section-title", id="section-prompts")
                for prompt in card.prompts:
                    kind = kinds.of(prompt).label
                    yield Static(f"• {escape(prompt.question)} [dim]({kind})[/dim]", classes="prompt")
                yield Button("Quiz me on this card (r)", id="quiz")
        yield Footer()

    def on_mount(self) -> None:
        self.title = f"{self.card.object} — {self.card.concept}"
        self.query_one("#card", VerticalScroll).focus()
        self.load_leeches()

    @work(thread=True, group="leeches")
    def load_leeches(self) -> None:
        """Prompts of this card that keep lapsing: the story is not sticking (SQLite, a thread)."""
        try:
            from palace.review.progress import leech_ids
        except ImportError:
            return
        try:
            leeches = leech_ids()
        except Exception:  # a broken database is reported by the map and review, not here
            return
        mine = {p.id: leeches[p.id] for p in self.card.prompts if p.id in leeches}
        if mine:
            self.app.call_from_thread(self._show_leech_nudge, max(mine.values()))

    def _show_leech_nudge(self, lapses: int) -> None:
        nudge = Static(
            f"⚑ This card keeps slipping ({lapses} lapses). Its story is not sticking: "
            "rewrite it in your own words, with a stranger, louder, more personal picture.",
            id="leech-nudge",
        )
        self.query_one("#card", VerticalScroll).mount(nudge, after=self.query_one("#card-title"))

    def on_button_pressed(self, event: Button.Pressed) -> None:
        if event.button.id == "quiz":
            event.stop()
            self.action_quiz()

    def action_walk(self, step: int) -> None:
        """Next/previous object along the route, crossing into the next/previous room."""
        cards = self.app.palace.cards()
        ids = [c.id for c in cards]
        index = ids.index(self.card_id) + step
        if 0 <= index < len(ids):
            target = cards[index]
            stack = self.app.screen_stack
            if target.room_id != self.card.room_id and len(stack) >= 2 and isinstance(
                stack[-2], RoomScreen
            ):
                # Crossing into the next room: the room behind the card moves along too, so
                # Escape lands in the room this object belongs to.
                self.app.pop_screen()
                self.app.switch_screen(RoomScreen(target.room_id))
                self.app.push_screen(CardScreen(target.id))
            else:
                self.app.switch_screen(CardScreen(target.id))
        else:
            self.notify("That was the last object of the palace." if step > 0 else
                        "This is the first object of the palace.")

    def action_run_demo(self) -> None:
        panels = self.query(DemoPanel)
        if panels:
            panels.first().run()
        else:
            self.notify("This card has no experiment.")

    def action_quiz(self) -> None:
        self.app.open_review(scope=self.card_id)

    def action_back(self) -> None:
        if isinstance(self.focused, Input | Switch):
            # Escape in a value box leaves the box, not the card (and its results).
            self.query_one("#card", VerticalScroll).focus()
            return
        self.app.pop_screen()

    def action_jump(self, section: str) -> None:
        """Scroll the card so that a section's title is at the top."""
        targets = self.query(f"#{self.JUMPS[section]}")
        if not targets:
            self.notify(f"This card has no {section} section.")
            return
        self.query_one("#card", VerticalScroll).scroll_to_widget(targets.first(), top=True,
                                                                 animate=False)

    def action_fold(self) -> None:
        views = [v for v in self.query(CodeView) if v.folded or v.unfolded]
        if not views:
            self.notify("No code on this card is long enough to fold.")
        for view in views:
            view.toggle_fold()

    def action_reset_demo(self) -> None:
        panels = self.query(DemoPanel)
        if panels:
            panels.first().reset_params()
        else:
            self.notify("This card has no experiment.")


def code_focus(card: Any, ref: str) -> list[str]:
    """What the card says about one code ref: its clozes' hidden code and the `names` it cites."""
    import re

    focus = [piece for p in card.prompts for piece in kinds.of(p).code_focus(p, ref)]
    for name in ("story", "meaning", "why", "formula", "paper_check"):
        for quoted in re.findall(r"`([^`\n]+)`", getattr(card, name) or ""):
            quoted = quoted.strip()
            # `q_target`, `load_state_dict`, `x.mul_(1.0 / 255.0)`: names and short code
            if re.fullmatch(r"[A-Za-z_][\w.]*(\(.*\))?", quoted) and quoted not in focus:
                focus.append(quoted.removesuffix("()"))
    return focus


def _section(title: str, name: str, body: Any) -> list[Any]:
    body.add_class("section-body")
    body.add_class(f"section-{name}")
    return [Static(f"[b]{title}[/b]", classes="section-title", id=f"section-{name}"), body]
