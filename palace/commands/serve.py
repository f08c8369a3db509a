"""`palace serve`: the palace in a web browser, one palace per tab, on this data folder."""

from __future__ import annotations

import argparse
import sys

HELP = "serve the palace to web browsers (textual-serve): each tab runs its own palace"

INSTALL_HINT = ("palace serve needs textual-serve: install the web extra with "
                "pip install -e '.[web]' (in a checkout) or pip install 'dqn-palace[web]'")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--host", default="127.0.0.1",
                        help="address to listen on (default 127.0.0.1: this machine only)")
    parser.add_argument("--port", default="8000", metavar="PORT",
                        help="TCP port (default 8000)")
    # Its own dest: the top-level `palace --data-dir` works too, this one wins when both are given.
    parser.add_argument("--data-dir", dest="serve_data_dir", metavar="DIR",
                        help="the data folder every tab uses (default: the palace's usual one)")
    parser.add_argument("--max-sessions", default="4", metavar="N",
                        help="palaces (browser tabs) running at once (default 4)")


def run(args: argparse.Namespace) -> int:
    from palace import paths
    from palace.commands.values import whole_number
    from palace.errors import PalaceError

    port = whole_number("--port", args.port, 1)
    if port > 65535:
        raise PalaceError(f"--port: must be at most 65535, got {port}")
    max_sessions = whole_number("--max-sessions", args.max_sessions, 1)
    if max_sessions > 64:
        raise PalaceError(f"--max-sessions: must be at most 64, got {max_sessions}")
    host = args.host.strip()
    if not host:
        raise PalaceError("--host: expected an address or a name, got ''")
    if args.serve_data_dir:
        paths.set_data_dir(args.serve_data_dir)
    data_dir = paths.data_dir(create=False).resolve()
    if data_dir.exists() and not data_dir.is_dir():
        raise PalaceError(f"--data-dir {data_dir}: not a folder")
    try:
        from palace.webserve import PalaceServer, is_loopback
    except ModuleNotFoundError as exc:
        if exc.name and exc.name.split(".")[0] in ("textual_serve", "aiohttp", "aiohttp_jinja2"):
            raise PalaceError(INSTALL_HINT) from None
        raise
    data_dir.mkdir(parents=True, exist_ok=True)
    if not is_loopback(host):
        print(f"palace serve: warning: --host {host}: anyone who can reach port {port} can use "
              f"the palace and its data folder {data_dir}", file=sys.stderr, flush=True)
    server = PalaceServer(data_dir, host=host, port=port, max_sessions=max_sessions)
    try:
        server.serve()
    except OSError as exc:
        raise PalaceError(f"cannot listen on {host}:{port}: {exc.strerror or exc}") from None
    return 0
