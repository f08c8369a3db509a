"""A room: its introduction and its objects in route order."""

from __future__ import annotations

from typing import Any

from textual import work
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Vertical, VerticalScroll
from textual.css.query import NoMatches
from textual.markup import escape
from textual.screen import Screen
from textual.widgets import Footer, Header, Markdown, OptionList, Static
from textual.widgets.option_list import Option


class RoomScreen(Screen):
    """One room of the palace; Enter opens the highlighted object's card."""

    CSS_PATH = "room.tcss"

    BINDINGS = [
        Binding("enter", "open_card", "Open object", show=False),
        # priority: the object list would otherwise take ←/→ for horizontal scrolling
        Binding("left", "walk(-1)", "Previous room", key_display="←", priority=True),
        Binding("right", "walk(1)", "Next room", key_display="→", priority=True),
        Binding("r", "quiz", "Quiz me", tooltip="Quiz me on this room's prompts"),
        Binding("escape", "back", "Back", tooltip="Back to the map"),
        Binding("question_mark", "app.help", "Help", key_display="?"),
    ]

    def __init__(self, room_id: str) -> None:
        super().__init__(name=room_id)
        self.room_id = room_id

    @property
    def room(self) -> Any:
        return self.app.room(self.room_id)

    def compose(self) -> ComposeResult:
        room = self.room
        rooms = self.app.rooms
        yield Header()
        with Vertical(id="room"):
            yield Static(
                f"[b]Room {room.number} of {len(rooms)} · {escape(room.name)}[/b]\n[i]{escape(room.topic)}[/i]",
                id="room-title",
            )
            with VerticalScroll(id="room-intro"):
                yield Markdown(room.intro)
            count = len(room.cards)
            yield Static(f"[b]Objects in this room[/b] ({count}) — Enter opens one", id="objects-title")
            options = [Option(escape(object_line(i, card)), id=card.id)
                       for i, card in enumerate(room.cards, 1)]
            yield OptionList(*options, id="objects")
            # For the command line: `palace review CARD`, `palace demo ROOM NAME`
            yield Static("", id="object-ids")
            yield Static(escape(self._route_hint()), id="route-hint")
        yield Footer()

    def _route_hint(self) -> str:
        rooms = self.app.rooms
        index = [r.id for r in rooms].index(self.room_id)
        before = f"← {rooms[index - 1].number} {rooms[index - 1].name}" if index > 0 else ""
        after = f"{rooms[index + 1].number} {rooms[index + 1].name} →" if index + 1 < len(rooms) else ""
        return "   ".join(part for part in (before, after) if part)

    def on_mount(self) -> None:
        self.title = f"Room {self.room.number}: {self.room.name}"
        objects = self.query_one("#objects", OptionList)
        objects.focus()
        if objects.option_count:
            objects.highlighted = 0

    def on_screen_resume(self) -> None:
        # Shown first, or back from a card whose Workshop may have passed an exercise; after
        # the paint: the list is drawn without the review database.
        self.call_after_refresh(self.load_workshop)

    @work(thread=True, exclusive=True, group="room-workshop")
    def load_workshop(self) -> None:
        """Each card's Workshop passes, read from the review database off the UI thread."""
        try:
            from palace.workshop.progress import workshop_counts

            _, by_card = workshop_counts(self.app.palace)
        except Exception:  # noqa: BLE001 - the list keeps its plain lines without them
            return
        self.app.call_from_thread(self._show_workshop, by_card)

    def _show_workshop(self, by_card: dict[str, tuple[int, int]]) -> None:
        # The worker may finish after this room left the screen stack (`n` walked the card into
        # the next room, which replaces this one): then there is nothing to mark.
        if not self.is_attached:
            return
        try:
            objects = self.query_one("#objects", OptionList)
        except NoMatches:
            return
        for i, card in enumerate(self.room.cards, 1):
            if card.id in by_card:
                objects.replace_option_prompt(card.id, escape(object_line(i, card, by_card[card.id])))

    def on_option_list_option_highlighted(self, event: OptionList.OptionHighlighted) -> None:
        self.query_one("#object-ids", Static).update(escape(object_ids_line(
            self.app.palace.card(event.option.id), self.room)))

    def on_option_list_option_selected(self, event: OptionList.OptionSelected) -> None:
        event.stop()
        self.app.open_card(event.option.id)

    def action_open_card(self) -> None:
        objects = self.query_one("#objects", OptionList)
        if objects.highlighted is not None:
            self.app.open_card(objects.get_option_at_index(objects.highlighted).id)

    def action_walk(self, step: int) -> None:
        """Walk to the previous/next room along the route (replacing this one on the stack)."""
        ids = [r.id for r in self.app.rooms]
        index = ids.index(self.room_id) + step
        if 0 <= index < len(ids):
            self.app.switch_screen(RoomScreen(ids[index]))
        else:
            self.notify("That is the end of the route." if step > 0 else
                        "This is the first room of the route.")

    def action_quiz(self) -> None:
        self.app.open_review(scope=self.room_id)

    def action_back(self) -> None:
        self.app.pop_screen()


def object_line(number: int, card: Any, workshop: tuple[int, int] | None = None) -> str:
    """'3. Kaa the fat snake — the replay buffer · workshop 1/2' (exercises passed once)."""
    from palace.workshop.progress import workshop_mark

    mark = workshop_mark(workshop)
    return f"{number}. {card.object} — {card.concept}" + (f" · {mark}" if mark else "")


def object_ids_line(card: Any, room: Any) -> str:
    """'card drawing-table.hopscotch · demo: palace demo 1 skip_frames' (the CLI's names)."""
    line = f"card {card.id}"
    module, _, name = (card.demo or "").partition(":")
    if module and module == room.demos:
        line += f" · demo: palace demo {room.number} {name}"
    elif card.demo:
        line += f" · demo {name}"
    return line
