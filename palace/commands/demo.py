"""`palace demo ROOM [NAME] [KEY=VALUE ...]`: run a room's experiments and print them."""

from __future__ import annotations

import argparse
import time
from typing import Any

from palace.errors import PalaceError

HELP = "run a room's demos headless and print their tables, images and plots"

EPILOG = """\
ROOM is a room id (stone) or its number on the route (4). Without NAME every demo of the room
runs with its defaults. Set parameters as KEY=VALUE after NAME, or with -p KEY=VALUE:
  palace demo 1 skip_frames skip=6
  palace demo drawing-table skip_frames -p skip=6
`palace demo --list` shows every room's demos with their parameters, bounds and defaults.
Images are half-block cells coloured by the terminal; when the output is piped, colours are
dropped unless FORCE_COLOR=1 is set."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = EPILOG
    parser.add_argument("room", nargs="?", metavar="ROOM",
                        help="room id or number on the route (content/palace.toml)")
    parser.add_argument("name", nargs="?", metavar="NAME", help="one demo of the room (default: all)")
    parser.add_argument("assignments", nargs="*", metavar="KEY=VALUE", help="demo parameters")
    parser.add_argument("-p", "--param", action="append", default=[], metavar="KEY=VALUE",
                        help="a demo parameter (repeatable)")
    parser.add_argument("--list", action="store_true", help="list rooms, demos and parameters")
    parser.add_argument("--width", type=int, default=None, metavar="COLS",
                        help="output width (default: the terminal's, 80 when not a terminal)")


def rooms() -> list[tuple[int, str, str]]:
    """(number, id, name) of each room in route order; names from the content when it loads."""
    from palace.demos import room_modules

    names: dict[str, str] = {}
    try:
        from palace.content import load_palace

        names = {room.id: room.name for room in load_palace().rooms}
    except PalaceError:
        pass  # broken content must not stop the demos; `palace check` reports it
    return [(n, room_id, names.get(room_id, room_id))
            for n, room_id in enumerate(room_modules(), 1)]


def find_room(text: str) -> tuple[int, str, str]:
    """A room by number (1), id (drawing-table) or id as Python spells it (drawing_table)."""
    spelled = text.strip().lower().replace("_", "-")
    for room in rooms():
        if text in (str(room[0]), room[1]) or spelled in (str(room[0]), room[1]):
            return room
    known = ", ".join(f"{n} {room_id}" for n, room_id, _ in rooms())
    raise PalaceError(f"unknown room {text!r}; rooms: {known}")


def room_demos(room_id: str) -> list[Any]:
    from palace.demos import room_modules
    from palace.demos.base import room_demos as registered

    try:
        return registered(room_id)
    except ModuleNotFoundError as exc:
        if exc.name != room_modules()[room_id]:
            raise
        return []


def parse_assignments(items: list[str]) -> dict[str, str]:
    from palace.commands.values import key_values

    return key_values(items, lambda item: f"parameter {item!r} is not KEY=VALUE (e.g. skip=6)",
                      dashes=True)


def list_demos(console: Any) -> None:
    for number, room_id, name in rooms():
        console.print(f"[bold]{number} {room_id}[/bold] — {name}")
        demos = room_demos(room_id)
        if not demos:
            console.print("    (no demos yet)")
        for demo in demos:
            console.print(f"    [cyan]{demo.name}[/cyan]  {demo.title}")
            for param in demo.params:
                console.print(f"        {param.name}: {param.describe()} (default {param.default!r})",
                              markup=False, highlight=False)


def run(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.rule import Rule

    from palace.render import render_blocks

    if args.width is not None and not 20 <= args.width <= 1000:
        raise PalaceError(f"--width {args.width}: choose 20..1000 columns")
    console = Console(width=args.width) if args.width else Console()
    if args.list:
        list_demos(console)
        return 0
    if args.room is None:
        raise PalaceError("name a room (id or number), or use --list")
    number, room_id, room_name = find_room(args.room)
    name, assignments = args.name, list(args.assignments)
    if name is not None and "=" in name:  # `palace demo 4 gamma=0.9`: no demo named
        name, assignments = None, [name, *assignments]
    params = parse_assignments(assignments + args.param)
    demos = room_demos(room_id)
    if not demos:
        raise PalaceError(f"room {number} {room_id} has no demos yet")
    if name is not None:
        chosen = [d for d in demos if d.name == name.replace("-", "_")]
        if not chosen:
            raise PalaceError(f"room {room_id} has no demo {name!r}; demos: "
                              f"{', '.join(d.name for d in demos)}")
        demos = chosen
    elif params:
        raise PalaceError("parameters need a demo NAME (see `palace demo --list`)")
    width = console.width
    for demo in demos:
        started = time.perf_counter()
        try:
            blocks = demo.run(**params)
        except PalaceError:
            raise
        except Exception as exc:  # a demo bug: one line for the learner, not a traceback
            raise PalaceError(f"demo {demo.ref} failed: {type(exc).__name__}: {exc}") from exc
        seconds = time.perf_counter() - started
        console.print(Rule(f"{room_name} · {demo.title} · {seconds:.2f} s", align="left"))
        console.print(render_blocks(blocks, width))
    return 0
