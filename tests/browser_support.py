"""A served palace (`palace serve` in a subprocess) and Debian's headless Chromium driving it.

Used by tests/test_browser_*.py and bench/browser_shots.py. The page's text is read from the
page's own terminal emulator (xterm.js's buffer: the rows it draws), captured by an init script
when textual.js creates it; the same script counts the websocket messages the page receives and
the screen updates xterm.js renders (and each message's size in bytes). No browser is ever downloaded: Playwright is pointed at
/usr/bin/chromium.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Any

os.environ.setdefault("PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD", "1")

CHROMIUM = "/usr/bin/chromium"
INSTALL_CHROMIUM = (f"{CHROMIUM} is missing: install Debian's Chromium with "
                    "`apt-get update && apt-get install -y chromium` (as root), or run .ci/run")

# Runs in the page before textual.js: keeps a handle on the xterm.js Terminal that textual.js
# assigns to `this.terminal`, and timestamps what the page receives and draws.
INIT_SCRIPT = """
window.__palace = {term: null, messages: [], sizes: [], renders: [], hyperlinks: 0};
(() => {
  const NativeWebSocket = window.WebSocket;
  window.WebSocket = class extends NativeWebSocket {
    constructor(...args) {
      super(...args);
      this.addEventListener('message', (e) => {
        if (typeof e.data === 'string') return;
        window.__palace.messages.push(performance.now());
        const bytes = new Uint8Array(e.data);  // OSC 8 (a hyperlink): ESC ] 8 ;
        window.__palace.sizes.push(bytes.length);  // bytes of this message (messages[i])
        for (let i = 0; i + 3 < bytes.length; i++) {
          if (bytes[i] === 27 && bytes[i + 1] === 93 && bytes[i + 2] === 56 && bytes[i + 3] === 59) {
            window.__palace.hyperlinks++;
          }
        }
      });
    }
  };
  Object.defineProperty(Object.prototype, 'terminal', {
    configurable: true,
    get() { return undefined; },
    set(value) {
      Object.defineProperty(this, 'terminal',
        {value, writable: true, configurable: true, enumerable: true});
      if (value && value.buffer && value.onRender && !window.__palace.term) {
        window.__palace.term = value;
        value.onRender(() => window.__palace.renders.push(performance.now()));
      }
    },
  });
})();
window.__palaceScreen = () => {
  const term = window.__palace.term;
  if (!term) return '';
  const buffer = term.buffer.active, rows = [];
  for (let y = 0; y < term.rows; y++) {
    const line = buffer.getLine(buffer.viewportY + y);
    rows.push(line ? line.translateToString(true, 0, term.cols) : '');  // what is shown
  }
  return rows.join('\\n');
};
"""


def require_chromium() -> None:
    """Fail (never skip) with one line saying how to install Chromium when it is missing."""
    import pytest

    if not Path(CHROMIUM).is_file():
        pytest.fail(INSTALL_CHROMIUM, pytrace=False)


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


class ServedPalace:
    """`python -m palace serve` on a free port, in its own process group (killed whole)."""

    def __init__(self, data_dir: Path, max_sessions: int = 4, env: dict[str, str] | None = None):
        self.data_dir = data_dir
        self.max_sessions = max_sessions
        self.env = env
        self.process: subprocess.Popen[str] | None = None
        self.output: list[str] = []
        self.port = 0

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}/"

    def start(self, timeout: float = 60.0) -> ServedPalace:
        for _ in range(3):  # a free port can be taken between the probe and the bind: try again
            self.port = free_port()
            self.output = []
            self.process = subprocess.Popen(
                [sys.executable, "-m", "palace", "serve", "--port", str(self.port),
                 "--data-dir", str(self.data_dir), "--max-sessions", str(self.max_sessions)],
                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                text=True, start_new_session=True, env=self.env)
            ready = threading.Event()
            threading.Thread(target=self._read, args=(self.process, ready), daemon=True).start()
            ready.wait(timeout)
            if any("DQN Palace: open" in line for line in self.output):
                return self
            self.stop()
            if not any("cannot listen" in line for line in self.output):
                break
        raise RuntimeError("palace serve did not start:\n" + "".join(self.output[-20:]))

    def _read(self, process: subprocess.Popen[str], ready: threading.Event) -> None:
        assert process.stdout is not None
        for line in process.stdout:
            self.output.append(line)
            if "DQN Palace: open" in line:
                ready.set()
        ready.set()

    def stop(self) -> None:
        """Ends the server and every palace it started (its process group), whatever happened."""
        process, self.process = self.process, None
        if process is None:
            return
        for sig, wait in ((signal.SIGTERM, 10), (signal.SIGKILL, 10)):
            try:
                os.killpg(process.pid, sig)
            except ProcessLookupError:
                break
            try:
                process.wait(wait)
                # The palaces it ran are in the same group: make sure none outlives it.
                os.killpg(process.pid, signal.SIGKILL)
            except ProcessLookupError:
                break
            except subprocess.TimeoutExpired:
                continue
            break

    def __enter__(self) -> ServedPalace:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


@contextmanager
def chromium():
    """Playwright's Chromium API on Debian's /usr/bin/chromium, headless."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, headless=True)
        try:
            yield browser
        finally:
            browser.close()


class PalacePage:
    """One browser tab on the served palace, read through its terminal emulator."""

    def __init__(self, browser: Any, url: str, viewport: tuple[int, int] = (1000, 640)) -> None:
        self.context = browser.new_context(viewport={"width": viewport[0], "height": viewport[1]})
        self.context.add_init_script(INIT_SCRIPT)
        self.context.set_default_timeout(120_000)  # a loaded machine: generous, never a sleep
        self.page = self.context.new_page()
        self.page.goto(url)
        self.page.wait_for_function("window.__palace.term !== null", timeout=120_000)

    def close(self) -> None:
        if self.context is not None:
            context, self.context = self.context, None
            context.close()

    def __enter__(self) -> PalacePage:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def screen(self) -> str:
        return self.page.evaluate("window.__palaceScreen()")

    def size(self) -> tuple[int, int]:
        cols, rows = self.page.evaluate("[window.__palace.term.cols, window.__palace.term.rows]")
        return cols, rows

    def wait_for_text(self, *texts: str, timeout: float = 120.0) -> str:
        """Waits until every one of `texts` is on the screen; returns the screen."""
        try:
            self.page.wait_for_function(
                "texts => { const s = window.__palaceScreen(); return texts.every(t => s.includes(t)); }",
                arg=list(texts), timeout=timeout * 1000, polling=100)
        except Exception as exc:
            raise AssertionError(f"not on the page after {timeout:.0f} s: {texts!r}\n"
                                 f"--- screen ---\n{self.screen()}") from exc
        return self.screen()

    def wait_until(self, check: Any, what: str, timeout: float = 120.0) -> str:
        """Polls the screen until `check(screen)` is true; returns that screen."""
        deadline = time.monotonic() + timeout
        while True:
            screen = self.screen()
            if check(screen):
                return screen
            if time.monotonic() > deadline:
                raise AssertionError(f"not on the page after {timeout:.0f} s: {what}\n"
                                     f"--- screen ---\n{screen}")
            self.page.wait_for_timeout(100)

    def settled(self, deadline: float, quiet: float = 0.4, longest: float = 4.0) -> str:
        """The screen once it has stayed the same for `quiet` seconds (at most `longest` s:
        something on it may be animated)."""
        screen, since = self.screen(), time.monotonic()
        deadline = min(deadline, since + longest)
        while time.monotonic() - since < quiet and time.monotonic() < deadline:
            self.page.wait_for_timeout(100)
            now = self.screen()
            if now != screen:
                screen, since = now, time.monotonic()
        return screen

    def wait_for_change(self, before: str, timeout: float = 30.0) -> str:
        self.page.wait_for_function("before => window.__palaceScreen() !== before", arg=before,
                                    timeout=timeout * 1000, polling=100)
        return self.screen()

    def press(self, key: str) -> None:
        self.page.evaluate("window.__palace.term.focus()")
        self.page.keyboard.press(key)

    def type(self, text: str) -> None:
        self.page.evaluate("window.__palace.term.focus()")
        self.page.keyboard.type(text)

    def fit_to(self, cols: int, rows: int, timeout: float = 30.0) -> None:
        """Resizes the window until the page's terminal is `cols`×`rows` cells."""
        for _ in range(6):
            width, height = self.page.viewport_size["width"], self.page.viewport_size["height"]
            have_cols, have_rows = self.size()
            if (have_cols, have_rows) == (cols, rows):
                return
            cell_w, cell_h = width / have_cols, height / have_rows
            self.page.set_viewport_size({"width": int(cols * cell_w + cell_w / 2),
                                         "height": int(rows * cell_h + cell_h / 2)})
            deadline = time.monotonic() + timeout
            while self.size() == (have_cols, have_rows) and time.monotonic() < deadline:
                self.page.wait_for_timeout(100)
        raise AssertionError(f"the page's terminal stays {self.size()}, not {cols}x{rows}")

    def cells_with_colour(self, rgb: tuple[int, int, int], tolerance: int = 40
                          ) -> list[tuple[int, int]]:
        """(column, row) of every cell whose foreground or background is close to `rgb`."""
        return [tuple(cell) for cell in self.page.evaluate(
            """([r, g, b, tol]) => {
                 const term = window.__palace.term, buffer = term.buffer.active, out = [];
                 const near = (c) => Math.abs(((c >> 16) & 255) - r) <= tol
                   && Math.abs(((c >> 8) & 255) - g) <= tol && Math.abs((c & 255) - b) <= tol;
                 for (let y = 0; y < term.rows; y++) {
                   const line = buffer.getLine(buffer.viewportY + y);
                   for (let x = 0; x < term.cols; x++) {
                     const cell = line.getCell(x);
                     if ((cell.isFgRGB() && near(cell.getFgColor()))
                         || (cell.isBgRGB() && near(cell.getBgColor()))) out.push([x, y]);
                   }
                 }
                 return out;
               }""", [*rgb, tolerance])]

    def colours(self) -> str:
        """The colours of every cell on the page as one string: it changes when a frame is drawn."""
        return self.page.evaluate(
            """() => {
                 const term = window.__palace.term, buffer = term.buffer.active, out = [];
                 for (let y = 0; y < term.rows; y++) {
                   const line = buffer.getLine(buffer.viewportY + y);
                   for (let x = 0; x < term.cols; x++) {
                     const cell = line.getCell(x);
                     out.push(cell.getFgColor(), cell.getBgColor());
                   }
                 }
                 return out.join(',');
               }""")

    def rates(self, seconds: float) -> tuple[float, float]:
        """Websocket messages received and screen updates drawn per second over `seconds`."""
        start = self.page.evaluate("performance.now()")
        self.page.wait_for_timeout(seconds * 1000)
        messages, renders = self.page.evaluate(
            """start => [window.__palace.messages.filter(t => t >= start).length,
                         window.__palace.renders.filter(t => t >= start).length]""", start)
        return messages / seconds, renders / seconds


def scroll_until(page: PalacePage, text: str, steps: int = 30, timeout: float = 120.0,
                 pixels: int = 100) -> str:
    """Turns the mouse wheel over the page, one notch at a time, until `text` is on the screen.

    After each notch it waits for the screen to settle (the same for 0.4 s), so that a slow
    palace does not pile up notches and scroll past `text`.
    """
    deadline = time.monotonic() + timeout
    page.page.mouse.move(page.page.viewport_size["width"] / 2, page.page.viewport_size["height"] / 2)
    screen, direction = page.settled(deadline), 1
    for _ in range(steps):
        if text in screen:
            return screen
        page.page.mouse.wheel(0, direction * pixels)
        before, screen = screen, page.settled(deadline)
        if screen == before:  # at the end: `text` is above (it grew in after we passed it)
            direction = -direction
    return page.wait_for_text(text, timeout=max(1.0, deadline - time.monotonic()))


def scroll_to_live_code(page: PalacePage, first_line: str = "    1 def ",
                        timeout: float = 120.0) -> str:
    """On a card: scrolls to its live code and on until `first_line` of the source shows."""
    scroll_until(page, "Live code — read from", timeout=timeout)
    return scroll_until(page, first_line, steps=60, pixels=40, timeout=timeout)
