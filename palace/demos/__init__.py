"""Room demos: small experiments on the real `dqn` code, one module per room.

A demo is a plain function decorated with `@demo`, whose parameters are typed, defaulted and
bounded, and which returns a list of blocks (`palace.demos.blocks`). The TUI and `palace demo`
render the same blocks. See `palace.demos.base` for the contract.

Which module holds a room's demos follows content/palace.toml: `palace.demos.<room id>` (dashes
as underscores), or the module a room file names with `demos = "..."`.
"""

from __future__ import annotations

from typing import Any


def room_modules(palace: Any | None = None) -> dict[str, str]:
    """{room id: module of its demos}, in route order, for `palace` (default: the palace of
    content/). Broken content still gives the route of its palace.toml, with each room's
    module by name, so `palace demo` runs while `palace check` reports the content."""
    from palace.content import default_demos_module, load_palace
    from palace.errors import PalaceError

    if palace is None:
        try:
            palace = load_palace()
        except PalaceError:
            return {room_id: default_demos_module(room_id) for room_id in _route()}
    return {room.id: room.demos or default_demos_module(room.id) for room in palace.rooms}


def _route() -> list[str]:
    """The room ids palace.toml lists (only the valid ones), or none when it is unreadable."""
    import tomllib

    from palace.content import SLUG, content_root
    from palace.errors import PalaceError

    try:
        rooms = tomllib.loads((content_root() / "palace.toml").read_text(encoding="utf-8"))["rooms"]
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, KeyError, PalaceError):
        return []
    return [r for r in rooms if isinstance(r, str) and SLUG.match(r)] if isinstance(rooms, list) else []
