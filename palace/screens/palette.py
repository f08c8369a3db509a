"""The command palette (ctrl+p): rooms, cards by object or concept, review, play, stats."""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

from textual.command import DiscoveryHit, Hit, Hits, Provider
from textual.content import Content


class PalaceCommands(Provider):
    """Every place in the palace, found by fuzzy search."""

    def _commands(self) -> list[tuple[str, Callable[[], None], str, bool]]:
        """(title, callback, help, shown before typing) for every command."""
        app = self.app
        commands: list[tuple[str, Callable[[], None], str, bool]] = [
            ("Review: what is due", app.open_review, "Spaced-repetition review of all rooms", True),
            ("Play Pong", app.open_play, "Play real ALE Pong with w / s", True),
            ("Watch the agent play Pong", app.open_watch, "An agent plays; see its Q-values", True),
            ("Stats", app.open_stats, "Due forecast, retention, mastery per room", True),
        ]
        for room in app.rooms:
            commands.append((
                f"Room {room.number}: {room.name}",
                partial(app.open_room, room.id),
                room.topic,
                True,
            ))
            for card in room.cards:
                commands.append((
                    f"{card.object} — {card.concept}",
                    partial(app.open_card, card.id),
                    f"card in room {room.number}, {room.name}",
                    False,
                ))
        return commands

    async def discover(self) -> Hits:
        for title, callback, help_text, shown in self._commands():
            if shown:
                # Content, not a str: an object such as "Q[s][a]" must not be read as markup
                yield DiscoveryHit(Content(title), callback, text=title, help=help_text)

    async def search(self, query: str) -> Hits:
        matcher = self.matcher(query)
        for title, callback, help_text, _ in self._commands():
            score = matcher.match(title)
            if score > 0:
                yield Hit(score, matcher.highlight(title), callback, text=title, help=help_text)
