"""`palace`: the command line. Plain `palace` opens the memory palace (the TUI)."""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from palace import __version__
from palace.commands import COMMANDS
from palace.errors import PalaceError


def build_parser() -> tuple[argparse.ArgumentParser, dict[str, object]]:
    parser = argparse.ArgumentParser(
        prog="palace",
        description="DQN Palace: learn Deep Q-Networks as a memory palace, a route of rooms "
        "over a real PyTorch DQN that plays Atari Pong. With no command, opens the palace.",
    )
    parser.add_argument("--version", action="version", version=f"palace {__version__}")
    parser.add_argument(
        "--data-dir",
        metavar="DIR",
        help="where reviews and settings live (default: $PALACE_HOME, else the user data folder)",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    modules: dict[str, object] = {}
    for name, module_name in COMMANDS:
        try:
            module = importlib.import_module(f"palace.commands.{module_name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"palace.commands.{module_name}":
                raise
            continue  # a command that is not built yet is simply not offered
        command_parser = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(command_parser)
        modules[name] = module
    return parser, modules


def main(argv: Sequence[str] | None = None) -> int:
    parser, modules = build_parser()
    args = parser.parse_args(argv)
    from palace import paths

    try:
        if args.data_dir is not None:  # "" is an error, not the real data folder
            paths.set_data_dir(args.data_dir)
        if args.command is None:
            from palace.app import run_app

            return run_app()
        return int(modules[args.command].run(args) or 0)
    except PalaceError as exc:
        print(f"palace: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("palace: interrupted", file=sys.stderr)
        return 130
    except MemoryError:
        print(f"palace: error: {args.command or 'palace'}: not enough memory for this",
              file=sys.stderr)
        return 1
    except OSError as exc:  # a disk or a file the checks did not foresee: still one line
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"palace: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
