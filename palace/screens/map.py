"""The palace map: five rooms on a winding route, what `palace` opens."""

from __future__ import annotations

from typing import Any

from textual import work
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Container, Vertical
from textual.events import Click, Resize
from textual.markup import escape
from textual.screen import Screen
from textual.widgets import Footer, Header, Static

# Where each route position sits on the 5×3 grid, and which room an arrow key walks to.
# The route runs 1 → 2 → 3 along the top, turns down, and comes back 4 → 5 along the bottom.
_NEIGHBOURS: dict[str, dict[int, int]] = {
    "right": {1: 2, 2: 3, 5: 4},
    "left": {2: 1, 3: 2, 4: 5},
    "down": {1: 5, 2: 5, 3: 4},
    "up": {4: 3, 5: 2},
}

GUIDE = (
    "Walk the route 1 → 5: it follows one Atari frame through a DQN. "
    "Each object in a room is a card over the live code."
)


def progress_line(progress: Any | None) -> str:
    """'due 3 · new 12' and 'mastery 45%' on two lines, '—' for what is not known (yet)."""
    if progress is None:
        return "due — · new —\nmastery —"
    mastery = "—" if progress.mastery is None else f"{round(100 * progress.mastery)}%"
    return f"due {progress.due} · new {progress.new}\nmastery {mastery}"


_DANGLING = {"a", "an", "and", "the", "its", "of", "to", "in", "on", "or", "per", "with", "one"}


def fit_text(text: str, width: int, height: int) -> str:
    """`text` wrapped to `width`, at most `height` lines; a cut ends in "…" at a word break."""
    import textwrap

    if width <= 0 or height <= 0:
        return ""
    lines = textwrap.wrap(" ".join(text.split()), width) or [""]
    if len(lines) <= height:
        return "\n".join(lines)
    kept = lines[:height]
    words = kept[-1].split(" ")
    # Room for the ellipsis, and no dangling little word before it ("and its…" → "out…").
    while len(words) > 1 and (len(" ".join(words).rstrip(" ,;:·—-")) + 1 > width
                              or words[-1].lower().strip(",;:") in _DANGLING):
        words = words[:-1]
    last = " ".join(words).rstrip(" ,;:·—-")[: max(0, width - 1)] + "…"
    kept[-1] = last
    return "\n".join(kept)


class FittedText(Static):
    """A paragraph that fits its box: when it cannot, it ends in an ellipsis, never mid-line."""

    def __init__(self, text: str, **kwargs: Any) -> None:
        super().__init__(escape(text), **kwargs)
        self.full_text = text

    def on_resize(self, event: Resize) -> None:
        self.update(escape(fit_text(self.full_text, event.size.width, event.size.height)))


class RoomBox(Vertical, can_focus=True):
    """One room on the map: number, name, topic, objects, review progress."""

    def __init__(self, room: Any) -> None:
        super().__init__(id=f"room-{room.number}", classes="room-box")
        self.room = room
        self.border_title = escape(f"{room.number} {room.name}")

    def compose(self) -> ComposeResult:
        count = len(self.room.cards)
        yield FittedText(self.room.topic, classes="topic")
        yield Static(f"{count} object{'s' if count != 1 else ''}", classes="objects")
        yield Static(progress_line(None), classes="progress")

    def show_progress(self, progress: Any | None) -> None:
        self.query_one(".progress", Static).update(progress_line(progress))

    def on_click(self, event: Click) -> None:
        self.app.open_room(self.room.id)


class MapScreen(Screen):
    """The five rooms in route order."""

    # Its styles, screens/map.tcss, are loaded by PalaceApp (the map is the base screen).

    BINDINGS = [
        Binding("1", "open_number(1)", "Room 1", show=False, tooltip="Open room 1"),
        Binding("2", "open_number(2)", "Room 2", show=False, tooltip="Open room 2"),
        Binding("3", "open_number(3)", "Room 3", show=False, tooltip="Open room 3"),
        Binding("4", "open_number(4)", "Room 4", show=False, tooltip="Open room 4"),
        Binding("5", "open_number(5)", "Room 5", show=False, tooltip="Open room 5"),
        Binding("enter", "open_focused", "Open", tooltip="Open the highlighted room"),
        Binding("left", "walk('left')", "Walk left", show=False),
        Binding("right", "walk('right')", "Walk right", show=False),
        Binding("up", "walk('up')", "Walk up", show=False),
        Binding("down", "walk('down')", "Walk down", show=False),
        Binding("r", "review", "Review", tooltip="Review what is due, then new prompts"),
        Binding("p", "play", "Play Pong", tooltip="Play Pong yourself: w up, s down"),
        Binding("w", "watch", "Watch", tooltip="Watch an agent play Pong, with its Q-values"),
        Binding("s", "stats", "Stats", tooltip="Due forecast, retention, mastery per room"),
        Binding("e", "workshop", "Workshop", show=False, tooltip="Write and repair the DQN's own functions"),
        Binding("question_mark", "app.help", "Help", key_display="?"),
        Binding("q", "app.quit", "Quit"),
    ]

    def compose(self) -> ComposeResult:
        rooms = {room.number: room for room in self.app.rooms}
        yield Header()
        with Container(id="map"):
            title = getattr(self.app.palace, "title", "DQN Palace")
            yield Static(f"[b]{escape(title)}[/b] — press 1–5, or walk with the arrows "
                         "and Enter", id="map-title")
            with Container(id="route"):
                # Row 1: rooms 1 → 2 → 3
                yield self._box(rooms, 1)
                yield Static("─▶", classes="arrow")
                yield self._box(rooms, 2)
                yield Static("─▶", classes="arrow")
                yield self._box(rooms, 3)
                # Row 2: the turn down from 3 to 4
                for _ in range(4):
                    yield Static("", classes="gap")
                yield Static("▼", classes="turn")
                # Row 3: the guide, then rooms 5 ◀ 4
                yield Static(GUIDE, id="guide")
                yield Static("", classes="gap")
                yield self._box(rooms, 5)
                yield Static("◀─", classes="arrow")
                yield self._box(rooms, 4)
        yield Footer()

    def _box(self, rooms: dict[int, Any], number: int) -> Static | RoomBox:
        if number in rooms:
            return RoomBox(rooms[number])
        return Static("", classes="gap")

    def on_mount(self) -> None:
        boxes = list(self.query(RoomBox))
        if boxes:
            min(boxes, key=lambda box: box.room.number).focus()

    def on_screen_resume(self) -> None:
        # Shown first, or back from a review (the due counts have changed). After the paint:
        # the review store (fsrs, SQLite) is not needed to draw the map.
        self.call_after_refresh(self.load_progress)

    @work(thread=True, exclusive=True, group="progress")
    def load_progress(self) -> None:
        """Due counts and mastery per room, from the review store (it opens SQLite)."""
        try:
            from palace.review.progress import room_progress
        except ImportError:
            return  # review not built yet: the map keeps showing "—"
        try:
            progress = room_progress(self.app.palace)
        except Exception as exc:  # a broken database must not hide the map
            self.app.call_from_thread(
                self.notify, f"Review progress unavailable: {exc}", severity="warning"
            )
            return
        self.app.call_from_thread(self._show_progress, progress)

    def _show_progress(self, progress: dict[str, Any]) -> None:
        for box in self.query(RoomBox):
            box.show_progress(progress.get(box.room.id))

    # -- actions ---------------------------------------------------------------------------

    def _box_for(self, number: int) -> RoomBox | None:
        for box in self.query(RoomBox):
            if box.room.number == number:
                return box
        return None

    def action_open_number(self, number: int) -> None:
        box = self._box_for(number)
        if box is not None:
            self.app.open_room(box.room.id)

    def action_open_focused(self) -> None:
        if isinstance(self.focused, RoomBox):
            self.app.open_room(self.focused.room.id)

    def action_walk(self, direction: str) -> None:
        current = self.focused.room.number if isinstance(self.focused, RoomBox) else 1
        target = _NEIGHBOURS[direction].get(current)
        box = self._box_for(target) if target else None
        if box is not None:
            box.focus()

    def action_review(self) -> None:
        self.app.open_review()

    def action_play(self) -> None:
        self.app.open_play()

    def action_watch(self) -> None:
        self.app.open_watch()

    def action_stats(self) -> None:
        self.app.open_stats()

    def action_workshop(self) -> None:
        from palace.screens.workshop import WorkshopScreen

        self.app.push_screen(WorkshopScreen())
