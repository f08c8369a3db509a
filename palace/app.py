"""The DQN Palace TUI: `PalaceApp` and `run_app()` (what plain `palace` opens).

Start-up stays light: the map needs only the content (TOML) and Textual. torch, gymnasium and
the demo modules are imported by the card screen, the demo panel and the game screens when the
learner opens them, in thread workers, so the palace opens in well under a second.
"""

from __future__ import annotations

import contextlib
import importlib
import os
import sys
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

from textual import events
from textual.app import App
from textual.binding import Binding
from textual.screen import Screen

from palace.errors import OneLineCrash
from palace.screens.palette import PalaceCommands

if TYPE_CHECKING:
    from palace.content import Palace, Room

# The screens other parts of the palace build; imported only when the learner asks for them.
REVIEW_SCREEN = "palace.screens.review:ReviewScreen"
STATS_SCREEN = "palace.screens.stats:StatsScreen"
PLAY_SCREEN = "palace.screens.play:PlayScreen"


class PalaceApp(OneLineCrash, App):
    """The rooms of content/palace.toml on a route; each room's objects are cards over the
    live DQN code."""

    TITLE = "DQN Palace"
    SUB_TITLE = "Deep Q-Networks as a memory palace"
    # The map is the base screen (get_default_screen), and Textual loads a screen's own CSS_PATH
    # only when the screen is pushed, so the map's styles are loaded by the app.
    CSS_PATH = ["app.tcss", "screens/map.tcss"]
    COMMANDS = App.COMMANDS | {PalaceCommands}
    BINDINGS = [
        Binding("question_mark", "help", "Help", key_display="?"),
        Binding("ctrl+p", "command_palette", "Commands", show=False),
    ]

    def __init__(self, palace: Palace | None = None) -> None:
        """`palace` is a loaded palace (tests pass a small one); None loads `content/`."""
        super().__init__()
        if palace is None:
            from palace.content import load_palace

            palace = load_palace()
        self.palace = palace

    # -- finding things on the route -------------------------------------------------------

    @property
    def rooms(self) -> list[Room]:
        return list(self.palace.rooms)

    def room(self, room_id: str) -> Room:
        for room in self.palace.rooms:
            if room.id == room_id:
                return room
        raise KeyError(room_id)

    def find_card(self, card_id: str) -> tuple[Room, int]:
        """(room, index of the card in its room) for a card id."""
        for room in self.palace.rooms:
            for index, card in enumerate(room.cards):
                if card.id == card_id:
                    return room, index
        raise KeyError(card_id)

    # -- navigation ------------------------------------------------------------------------

    def get_default_screen(self) -> Screen:
        # The map is the app's base screen: no empty default screen is drawn first.
        from palace.screens.map import MapScreen

        return MapScreen()

    def open_room(self, room_id: str) -> None:
        from palace.screens.room import RoomScreen

        self.push_screen(RoomScreen(room_id))

    def open_card(self, card_id: str) -> None:
        from palace.screens.card import CardScreen

        self.push_screen(CardScreen(card_id))

    def open_review(self, scope: str | None = None) -> None:
        """The review session: everything due, or only one room's or one card's prompts."""
        kwargs = {"scope": scope} if scope else {}
        self._open_other(REVIEW_SCREEN, "Review", **kwargs)

    def open_stats(self) -> None:
        self._open_other(STATS_SCREEN, "Stats")

    def open_play(self) -> None:
        self._open_other(PLAY_SCREEN, "Pong")

    def open_watch(self) -> None:
        """The shipped agent plays Pong (the screen says so when this install has none)."""
        self._open_other(PLAY_SCREEN, "Watch", mode="watch")

    def _open_other(self, ref: str, label: str, **kwargs: Any) -> None:
        module_name, _, class_name = ref.partition(":")
        try:
            screen_class = getattr(importlib.import_module(module_name), class_name)
        except (ModuleNotFoundError, AttributeError):
            self.notify(f"{label} is not built yet in this version of the palace.",
                        title=label, severity="warning")
            return
        try:
            screen = screen_class(**kwargs)
        except Exception as exc:  # a broken screen must not take the palace down with it
            self.notify(f"{label} could not open: {exc}", title=label, severity="error")
            return
        self.push_screen(screen)

    # The palace is laid out for 80×24; below that, say so once (then again if it shrinks back).
    MIN_SIZE = (80, 24)
    _warned_small = False

    def on_resize(self, event: events.Resize) -> None:
        width, height = event.size
        small = width < self.MIN_SIZE[0] or height < self.MIN_SIZE[1]
        if small and not self._warned_small:
            self.notify(f"The terminal is {width}×{height}: the palace needs at least "
                        f"{self.MIN_SIZE[0]}×{self.MIN_SIZE[1]}, enlarge the window.",
                        title="Terminal too small", severity="warning", timeout=8)
        elif not small and self._warned_small:
            # Resized back to a size that fits: the notice goes at once (it stayed its 8 s).
            for note in [n for n in self._notifications if n.title == "Terminal too small"]:
                self._unnotify(note)
        self._warned_small = small

    def action_help(self) -> None:
        from palace.screens.help import HelpScreen

        if isinstance(self.screen, HelpScreen):
            self.pop_screen()
            return
        self.push_screen(HelpScreen(self.screen))


def run_app() -> int:
    """Open the palace in the terminal; returns the process exit status."""
    app = PalaceApp()
    with native_stderr_to_log():
        app.run()
    return app.return_code or 0  # 1 when the app stopped on an error


@contextlib.contextmanager
def native_stderr_to_log() -> Iterator[None]:
    """Send what C/C++ libraries write to file descriptor 2 into a log while the app runs.

    ALE prints its banner straight to fd 2 when an environment is made (a demo, the game). Textual
    draws on that same terminal, and the stray text (with its newline, which can scroll the
    screen) leaves the display garbled. So fd 2 goes to `native-output.log` in the data folder,
    and Textual keeps drawing on a duplicate of the real terminal.
    """
    original = sys.__stderr__
    if original is None or not original.isatty():
        yield
        return
    from palace.paths import data_dir

    original.flush()
    terminal_fd = os.dup(2)
    terminal = os.fdopen(terminal_fd, "w", buffering=1, encoding=original.encoding,
                         errors=original.errors)
    try:  # O_NOFOLLOW: a link planted in the data folder is not written through
        log = os.fdopen(os.open(data_dir() / "native-output.log",
                                os.O_WRONLY | os.O_CREAT | os.O_APPEND | os.O_NOFOLLOW, 0o600), "ab")
    except OSError:
        log = open(os.devnull, "ab")  # noqa: SIM115 — closed below, as the log is
    os.dup2(log.fileno(), 2)
    sys.__stderr__ = sys.stderr = terminal
    try:
        yield
    finally:
        terminal.flush()
        os.dup2(terminal_fd, 2)
        sys.__stderr__ = sys.stderr = original
        terminal.close()
        log.close()
