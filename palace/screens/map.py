"""The palace map: the rooms of content/palace.toml on a winding route, what `palace` opens."""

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

COLUMNS = 3  # rooms per row of the map; the route winds through the rows like a snake


def route_cells(count: int) -> dict[int, tuple[int, int]]:
    """Route number → (row, column) of its box. The route runs left to right along the first
    row, turns down, comes back right to left, turns down again…: for five rooms 1 → 2 → 3
    along the top and 4 → 5 back along the bottom."""
    cells = {}
    for index in range(count):
        row, column = divmod(index, COLUMNS)
        cells[index + 1] = (row, COLUMNS - 1 - column if row % 2 else column)
    return cells


def neighbours(cells: dict[int, tuple[int, int]]) -> dict[str, dict[int, int]]:
    """Which room each arrow key walks to: the next box that way in the same row, or in the
    row above or below the box nearest the same column (the left one on a tie)."""
    at = {cell: number for number, cell in cells.items()}
    walk: dict[str, dict[int, int]] = {"left": {}, "right": {}, "up": {}, "down": {}}
    for number, (row, column) in cells.items():
        for direction, step in (("left", -1), ("right", 1)):
            beside = sorted((abs(c - column), n) for (r, c), n in at.items()
                            if r == row and (c - column) * step > 0)
            if beside:
                walk[direction][number] = beside[0][1]
        for direction, step in (("up", -1), ("down", 1)):
            near = sorted((abs(c - column), c, n) for (r, c), n in at.items() if r == row + step)
            if near:
                walk[direction][number] = near[0][2]
    return walk


GUIDE = (
    "Walk the route 1 → {last}: it follows one Atari frame through a DQN. "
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


def objects_line(count: int, workshop: tuple[int, int] | None, width: int) -> str:
    """'10 objects · workshop 2/5' (exercises passed once), '10 objects · ⚒ 2/5' when narrow."""
    from palace.workshop.progress import workshop_mark

    line = f"{count} object{'s' if count != 1 else ''}"
    for short in (False, True):
        mark = workshop_mark(workshop, short=short)
        if mark and len(f"{line} · {mark}") <= width:
            return f"{line} · {mark}"
    return line


class ObjectsLine(Static):
    """The room's object count and, where it has exercises, how many have passed."""

    def __init__(self, count: int, **kwargs: Any) -> None:
        super().__init__(objects_line(count, None, 0), **kwargs)
        self.count = count
        self.workshop: tuple[int, int] | None = None

    def show(self, workshop: tuple[int, int] | None) -> None:
        self.workshop = workshop
        self.update(escape(objects_line(self.count, workshop, self.size.width)))

    def on_resize(self, event: Resize) -> None:
        self.update(escape(objects_line(self.count, self.workshop, event.size.width)))


class RoomBox(Vertical, can_focus=True):
    """One room on the map: number, name, topic, objects (and Workshop passes), review progress."""

    def __init__(self, room: Any) -> None:
        super().__init__(id=f"room-{room.number}", classes="room-box")
        self.room = room
        self.border_title = escape(f"{room.number} {room.name}")

    def compose(self) -> ComposeResult:
        count = len(self.room.cards)
        yield FittedText(self.room.topic, classes="topic")
        yield ObjectsLine(count, classes="objects")
        yield Static(progress_line(None), classes="progress")

    def show_progress(self, progress: Any | None) -> None:
        self.query_one(".progress", Static).update(progress_line(progress))

    def show_workshop(self, workshop: tuple[int, int] | None) -> None:
        self.query_one(ObjectsLine).show(workshop)

    def on_click(self, event: Click) -> None:
        self.app.open_room(self.room.id)


class MapScreen(Screen):
    """The rooms in route order (as many as content/palace.toml lists; keys 1–9 open them)."""

    # Its styles, screens/map.tcss, are loaded by PalaceApp (the map is the base screen).

    BINDINGS = [
        *(Binding(str(n), f"open_number({n})", f"Room {n}", show=False,
                  tooltip=f"Open room {n}") for n in range(1, 10)),
        Binding("enter", "open_focused", "Open", tooltip="Open the highlighted room"),
        Binding("left", "walk('left')", "Walk left", show=False),
        Binding("right", "walk('right')", "Walk right", show=False),
        Binding("up", "walk('up')", "Walk up", show=False),
        Binding("down", "walk('down')", "Walk down", show=False),
        Binding("r", "review", "Review", tooltip="Review what is due, then new prompts"),
        Binding("p", "play", "Play Pong", tooltip="Play Pong yourself: w up, s down"),
        Binding("w", "watch", "Watch", tooltip="Watch the trained agent play Pong, with its Q-values"),
        Binding("s", "stats", "Stats", tooltip="Due forecast, retention, mastery per room"),
        Binding("e", "workshop", "Workshop", show=False, tooltip="Write and repair the DQN's own functions"),
        Binding("question_mark", "app.help", "Help", key_display="?"),
        Binding("q", "app.quit", "Quit"),
    ]

    def compose(self) -> ComposeResult:
        rooms = {room.number: room for room in self.app.rooms}
        count = max(rooms, default=0)
        yield Header()
        with Container(id="map"):
            title = getattr(self.app.palace, "title", "DQN Palace")
            keys = "1" if count <= 1 else f"1–{min(count, 9)}"
            yield Static(f"[b]{escape(title)}[/b] — press {keys}, or walk with the arrows "
                         "and Enter", id="map-title")
            route = Container(id="route")
            rows = max(1, -(-count // COLUMNS))
            if rows != 2:  # map.tcss lays out two rows of rooms with one turn between them
                route.styles.grid_size_rows = 2 * rows - 1
                route.styles.grid_rows = " ".join(["1fr"] + ["1 1fr"] * (rows - 1))
                route.styles.min_height = 8 * rows + rows - 1
                route.styles.max_height = 12 * rows + rows - 1
            with route:
                yield from self._cells(rooms, count, rows)
        yield Footer()

    def _cells(self, rooms: dict[int, Any], count: int, rows: int) -> ComposeResult:
        """The route grid row by row: boxes with arrows between them along each row (─▶ on
        the way out, ◀─ on the way back), a row with the turn (▼) between rows, and the guide
        in the first free box of the last row."""
        at = {cell: number for number, cell in route_cells(count).items()}
        guide_placed = False
        for row in range(rows):
            if row:
                turn = 0 if row % 2 == 0 else 2 * (COLUMNS - 1)  # below the row's last box
                for grid_column in range(2 * COLUMNS - 1):
                    yield (Static("▼", classes="turn") if grid_column == turn
                           else Static("", classes="gap"))
            for column in range(COLUMNS):
                number = at.get((row, column))
                if number is not None:
                    yield self._box(rooms, number)
                elif row == rows - 1 and not guide_placed:
                    guide_placed = True
                    yield Static(GUIDE.format(last=count), id="guide")
                else:
                    yield Static("", classes="gap")
                if column < COLUMNS - 1:
                    pair = (number, at.get((row, column + 1)))
                    arrow = "◀─" if row % 2 else "─▶"
                    yield (Static(arrow, classes="arrow") if None not in pair
                           else Static("", classes="gap"))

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
        try:
            from palace.workshop.progress import workshop_counts

            by_room, _ = workshop_counts(self.app.palace)
        except Exception:  # noqa: BLE001 - the map shows the object count without it
            return
        self.app.call_from_thread(self._show_workshop, by_room)

    def _show_progress(self, progress: dict[str, Any]) -> None:
        for box in self.query(RoomBox):
            box.show_progress(progress.get(box.room.id))

    def _show_workshop(self, by_room: dict[str, tuple[int, int]]) -> None:
        for box in self.query(RoomBox):
            box.show_workshop(by_room.get(box.room.id))

    # -- actions ---------------------------------------------------------------------------

    def _box_for(self, number: int) -> RoomBox | None:
        for box in self.query(RoomBox):
            if box.room.number == number:
                return box
        return None

    def check_action(self, action: str, parameters: tuple[object, ...]) -> bool | None:
        """A number key works (and `?` lists it) only for a room on the route."""
        if action.startswith("open_number"):
            if not parameters and "(" in action:  # the help screen asks with "open_number(6)"
                parameters = (action[action.index("(") + 1:-1],)
            numbers = {str(room.number) for room in self.app.rooms}
            return bool(parameters) and str(parameters[0]) in numbers
        return True

    def action_open_number(self, number: int) -> None:
        box = self._box_for(number)
        if box is not None:
            self.app.open_room(box.room.id)

    def action_open_focused(self) -> None:
        if isinstance(self.focused, RoomBox):
            self.app.open_room(self.focused.room.id)

    def action_walk(self, direction: str) -> None:
        current = self.focused.room.number if isinstance(self.focused, RoomBox) else 1
        target = neighbours(route_cells(len(self.app.rooms)))[direction].get(current)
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
