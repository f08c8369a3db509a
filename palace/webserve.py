"""The palace in a web browser: textual-serve's server with a session limit and its own page.

Each browser tab that connects gets its own `palace` process (textual-serve's web driver), run
on the server's data folder, so a tab's reviews land in the same SQLite file as the terminal's.
This module imports textual-serve (the `web` extra); `palace serve` imports it only when run.
"""

from __future__ import annotations

import asyncio
import html
import ipaddress
import logging
import shlex
import signal
import sys
from pathlib import Path

from aiohttp import web
from textual_serve.app_service import AppService
from textual_serve.server import Server, to_int

log = logging.getLogger("palace.serve")

STDERR_TAIL = 2000  # characters of a failed palace's stderr shown in its tab


def is_loopback(host: str) -> bool:
    """True for names and addresses only this machine can reach (localhost, 127.0.0.0/8, ::1)."""
    if host.lower() in ("localhost", "localhost."):
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def palace_command(data_dir: Path) -> str:
    """The shell command each tab runs: this Python's palace, on `data_dir` (quoted)."""
    return f"{shlex.quote(sys.executable)} -m palace --data-dir {shlex.quote(str(data_dir))}"


def terminal_text(lines: list[str]) -> bytes:
    """`lines` for the page's terminal emulator: a cleared screen, one line per row."""
    return ("\x1b[2J\x1b[H" + "\r\n".join(lines) + "\r\n").encode("utf-8")


def full_message(limit: int) -> bytes:
    return terminal_text([
        "",
        f"  \x1b[1mDQN Palace is full: {limit} of {limit} sessions are open.\x1b[0m",
        "",
        "  Each browser tab runs its own palace; this server allows",
        f"  {limit} at once (palace serve --max-sessions N).",
        "",
        "  Close a palace tab you no longer use, then reload this page.",
    ])


def stopped_message(code: int | None, stderr: str) -> bytes:
    lines = ["", f"  \x1b[1mThe palace stopped (exit code {code}).\x1b[0m", ""]
    lines += ["  " + line for line in stderr.strip().splitlines()[-12:]]
    lines += ["", "  Fix what it says, then reload this page."]
    return terminal_text(lines)


class _StderrTee:
    """Stands in for a process's stderr reader and keeps the tail of what passes through."""

    def __init__(self, reader: asyncio.StreamReader) -> None:
        self._reader = reader
        self.tail = ""

    async def read(self, n: int = -1) -> bytes:
        data = await self._reader.read(n)
        self.tail = (self.tail + data.decode("utf-8", "replace"))[-STDERR_TAIL:]
        return data


class PalaceAppService(AppService):
    """One tab's palace process; if it stops on its own with an error, the tab shows why.

    A size or focus the page sends while the palace is still starting can be overtaken by the
    web driver's own start-up size and blur (a page resized then would keep a too-wide palace):
    the latest of each is sent again once the palace paints its first screen.
    """

    _stderr: _StderrTee | None = None
    _stopping = False
    _painted = False
    _size: tuple[int, int] | None = None
    _focused: bool | None = None

    async def set_terminal_size(self, width: int, height: int) -> None:
        self._size = (width, height)
        await super().set_terminal_size(width, height)

    async def focus(self) -> None:
        self._focused = True
        await super().focus()

    async def blur(self) -> None:
        self._focused = False
        await super().blur()

    async def on_data(self, payload: bytes) -> None:
        await super().on_data(payload)
        if not self._painted and len(payload) >= 1024:  # the first whole screen
            self._painted = True
            if self._size is not None:
                await super().set_terminal_size(*self._size)
            if self._focused:
                await super().focus()

    async def _open_app_process(self, width: int = 80, height: int = 24):  # type: ignore[override]
        process = await super()._open_app_process(width, height)
        if process.stderr is not None:
            self._stderr = _StderrTee(process.stderr)
            process.stderr = self._stderr  # type: ignore[assignment]
        return process

    async def stop(self) -> None:
        self._stopping = True
        await super().stop()

    async def run(self) -> None:
        await super().run()
        if self._process is None:
            return
        code = await self._process.wait()
        if code != 0 and not self._stopping:
            tail = self._stderr.tail if self._stderr is not None else ""
            try:
                await self.remote_write_bytes(stopped_message(code, tail))
            except (ConnectionResetError, RuntimeError):
                pass


PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>DQN Palace</title>
<link rel="stylesheet" href="{static}css/xterm.css">
<script src="{static}js/textual.js"></script>
<style>
  html, body {{ margin: 0; height: 100%; background: #0c181f; overflow: hidden; }}
  .notice {{ position: absolute; top: 40%; width: 100%; text-align: center; z-index: 10;
            color: #e0e0e0; font: 16px monospace; }}
  body.-first-byte #opening, #closed, #start {{ display: none; }}
  body.-closed #closed {{ display: block; top: 1em; }}
  #closed span {{ background: #12232d; padding: 0.6em 1em; border: 1px solid #5e0ba7; }}
  button {{ font: inherit; margin-left: 1em; background: #5e0ba7; color: #fff; border: none;
           padding: 0.3em 1em; cursor: pointer; }}
</style>
</head>
<body>
<div class="notice" id="opening">Opening DQN Palace…</div>
<div class="notice" id="closed"><span>The palace closed.
  <button type="button" onclick="location.reload()">Open it again</button></span></div>
<button type="button" id="start" onclick="location.reload()">Start</button>
<div id="terminal" class="textual-terminal"
     data-session-websocket-url="{websocket}" data-font-size="{font_size}"></div>
<script>
  // Keys go to the palace at once, without a click: focus the terminal once the palace speaks
  // (before that textual.js's websocket is not open and would drop the focus message).
  new MutationObserver((changes, observer) => {{
    const keys = document.querySelector(".xterm-helper-textarea");
    if (keys && document.body.classList.contains("-first-byte")) {{
      observer.disconnect();
      keys.focus();
    }}
  }}).observe(document.body, {{attributes: true, attributeFilter: ["class"]}});
</script>
</body>
</html>
"""


class PalaceServer(Server):
    """textual-serve's server, with at most `max_sessions` palaces running at once."""

    def __init__(self, data_dir: Path, host: str = "127.0.0.1", port: int = 8000,
                 max_sessions: int = 4) -> None:
        super().__init__(palace_command(data_dir), host=host, port=port, title="DQN Palace")
        self.data_dir = data_dir
        self.max_sessions = max_sessions
        self.sessions = 0

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}/"

    def serve(self, debug: bool = False) -> None:
        """Serves until Ctrl+C or SIGTERM, on a new event loop (so it can run more than once in
        a process: textual-serve's own reuses the default loop, closed by a previous run)."""
        self.debug = debug
        self.initialize_logging()
        loop = asyncio.new_event_loop()
        try:
            for sig in (signal.SIGINT, signal.SIGTERM):
                loop.add_signal_handler(sig, self.request_exit)
        except (NotImplementedError, RuntimeError):
            pass  # no signal handlers here (Windows, or not the main thread)
        try:
            web.run_app(self._make_app(), host=self.host, port=self.port, loop=loop,
                        handle_signals=False, print=None)
        finally:
            if not loop.is_closed():
                loop.close()

    def initialize_logging(self) -> None:
        logging.basicConfig(level="DEBUG" if self.debug else "INFO", format="%(message)s",
                            stream=sys.stdout)
        logging.getLogger("aiohttp.access").setLevel(logging.WARNING)

    async def on_startup(self, app: web.Application) -> None:
        print(f"DQN Palace: open {self.url} in a browser (data folder {self.data_dir}; "
              f"up to {self.max_sessions} tabs at once). Ctrl+C stops.", flush=True)

    async def handle_index(self, request: web.Request) -> web.Response:  # type: ignore[override]
        # URLs from the address the browser used, so that a server bound to 0.0.0.0 works too.
        scheme = "wss" if request.secure else "ws"
        page = PAGE.format(
            static=html.escape(str(request.app.router["static"].url_for(filename="/")).rstrip("/")
                               + "/"),
            websocket=html.escape(f"{scheme}://{request.host}/ws"),
            font_size=min(max(to_int(request.query.get("fontsize", "16"), 16), 6), 64),
        )
        return web.Response(text=page, content_type="text/html")

    async def handle_websocket(self, request: web.Request) -> web.WebSocketResponse:
        websocket = web.WebSocketResponse(heartbeat=15)
        await websocket.prepare(request)
        if self.sessions >= self.max_sessions:
            log.warning("refused a tab: %d of %d sessions are open", self.sessions,
                        self.max_sessions)
            await websocket.send_bytes(full_message(self.max_sessions))
            async for _ in websocket:  # the message stays on the page until the tab goes
                pass
            return websocket
        self.sessions += 1  # no await since the check: the count cannot be overtaken
        width = min(max(to_int(request.query.get("width", "80"), 80), 10), 500)
        height = min(max(to_int(request.query.get("height", "24"), 24), 5), 300)
        service = PalaceAppService(
            self.command, write_bytes=websocket.send_bytes, write_str=websocket.send_str,
            close=websocket.close, download_manager=self.download_manager, debug=self.debug)
        try:
            await service.start(width, height)
            try:
                await self._process_messages(websocket, service)
            finally:
                await service.stop()
        except asyncio.CancelledError:
            await websocket.close()
        except Exception:
            log.exception("a palace session failed")
        finally:
            self.sessions -= 1
        return websocket
