"""Help (?): every key of the screen underneath, generated from its BINDINGS.

Enter on a row closes help and presses that key on the screen, so the list is also a menu.
"""

from __future__ import annotations

from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Vertical
from textual.screen import ModalScreen, Screen
from textual.widgets import DataTable, Static

# Keys the app itself answers on every screen.
APP_KEYS = [
    ("ctrl+p", "Commands: find a room or a card (object or concept), review, play"),
    ("ctrl+q", "Quit the palace"),
]


def screen_keys(screen: Screen) -> list[tuple[str, str, str]]:
    """(key as shown, what it does, key name) for every binding of a screen, in its order."""
    keys: list[tuple[str, str, str]] = []
    seen: set[str] = set()
    for item in type(screen).BINDINGS:
        binding = item if isinstance(item, Binding) else Binding(*item)
        if screen.check_action(binding.action, ()) is False:
            continue  # a key the screen ignores now (Pong's other mode): not listed
        for key in binding.key.split(","):
            key = key.strip()
            if key in seen:
                continue
            seen.add(key)
            shown = binding.key_display or screen.app.get_key_display(Binding(key, binding.action))
            keys.append((shown, binding.tooltip or binding.description or binding.action, key))
    return keys


class HelpScreen(ModalScreen[str | None]):
    """The keys of one screen; Escape or ? closes, Enter runs the highlighted key."""

    CSS_PATH = "help.tcss"

    BINDINGS = [
        Binding("escape", "close", "Close help"),
        Binding("question_mark", "close", "Close help", key_display="?"),
    ]

    def __init__(self, for_screen: Screen) -> None:
        super().__init__()
        self.for_screen = for_screen
        self.keys = screen_keys(for_screen)

    def compose(self) -> ComposeResult:
        name = type(self.for_screen).__name__.removesuffix("Screen") or "this screen"
        with Vertical(id="help"):
            yield Static(f"[b]Keys — {name}[/b]   (Enter presses the highlighted key, Escape closes)",
                         id="help-title")
            table: DataTable = DataTable(id="help-keys", cursor_type="row", zebra_stripes=True)
            table.add_columns("key", "what it does")
            for shown, description, key in self.keys:
                table.add_row(shown, description, key=key)
            for key, description in APP_KEYS:
                table.add_row(self.app.get_key_display(Binding(key, "")), description, key=key)
            yield table

    def on_mount(self) -> None:
        # A help screen closed before it was mounted (Enter then ? typed fast) has no table left.
        for table in self.query(DataTable):
            table.focus()

    def on_data_table_row_selected(self, event: DataTable.RowSelected) -> None:
        event.stop()
        key = event.row_key.value
        self.dismiss(key)
        if key and key not in ("question_mark", "escape"):
            # Press the key on the screen underneath once help is gone.
            self.app.call_later(self.app.simulate_key, key)

    def action_close(self) -> None:
        self.dismiss(None)
