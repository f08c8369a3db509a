"""Screenshots of the palace in a browser, and Pong's frame rate as the page receives it.

    python bench/browser_shots.py [--out docs/screenshots] [--seconds 10] [--size 100x32]

Serves the palace (`palace serve`, a fresh data folder) and opens it in Debian's headless
Chromium (/usr/bin/chromium) through Playwright, with the window sized so the page's terminal
is `--size` cells. Writes map.png (the map), card.png (the first card of the Drawing Table at
its live code) and pong.png (Pong being played). While Pong runs with w/s held in turns for
`--seconds`, it counts in the page: the websocket messages received per second (the frames
the palace sends) and xterm.js's screen updates per second (what the page draws); the Pong
screen's own drawn-frames counter is read from the page too.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))  # the helpers the browser tests use

from browser_support import (  # noqa: E402
    CHROMIUM,
    INSTALL_CHROMIUM,
    PalacePage,
    ServedPalace,
    chromium,
    scroll_to_live_code,
)

GREEN_PADDLE = (92, 186, 92)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(ROOT / "docs" / "screenshots"))
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--size", default="100x32", help="terminal cells in the page, COLSxROWS")
    args = parser.parse_args()
    if not Path(CHROMIUM).is_file():
        raise SystemExit(INSTALL_CHROMIUM)
    cols, rows = (int(part) for part in args.size.lower().split("x"))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="palace-shots-") as home, \
            ServedPalace(Path(home)) as served, chromium() as browser:
        page = PalacePage(browser, served.url, viewport=(cols * 9 + 8, rows * 18 + 8))
        try:
            page.fit_to(cols, rows)
            page.wait_for_text("1 Drawing Table", "5 Stone Shaper", "mastery", "⏎ Open")
            page.page.screenshot(path=str(out / "map.png"))
            print(f"wrote {out / 'map.png'}")

            page.press("1")
            page.wait_for_text("Objects in this room")
            page.press("Enter")
            page.wait_for_text("The scene")
            scroll_to_live_code(page)
            page.page.screenshot(path=str(out / "card.png"))
            print(f"wrote {out / 'card.png'}")

        finally:
            page.close()
        page = PalacePage(browser, served.url, viewport=(cols * 9 + 8, rows * 18 + 8))
        try:
            page.fit_to(cols, rows)
            page.wait_for_text("1 Drawing Table", "⏎ Open")
            page.press("p")
            page.wait_for_text("green paddle")
            deadline = time.monotonic() + 120
            while not page.cells_with_colour(GREEN_PADDLE, 30) and time.monotonic() < deadline:
                page.page.wait_for_timeout(200)
            page.page.wait_for_timeout(2000)  # past the first frames' start-up
            page.page.evaluate("window.__palace.term.focus()")
            start = page.page.evaluate("performance.now()")
            began = time.monotonic()
            key = "w"
            while time.monotonic() - began < args.seconds:
                for _ in range(15):  # a key held for half a second, as a browser repeats it
                    page.page.keyboard.down(key)
                    page.page.wait_for_timeout(33)
                page.page.keyboard.up(key)
                key = "s" if key == "w" else "w"
            elapsed, messages, renders = page.page.evaluate(
                """start => [performance.now() - start,
                             window.__palace.messages.filter(t => t >= start).length,
                             window.__palace.renders.filter(t => t >= start).length]""", start)
            screen = page.screen()
            page.page.screenshot(path=str(out / "pong.png"))
            print(f"wrote {out / 'pong.png'}")
        finally:
            page.close()
    seconds = elapsed / 1000
    own = next((line for line in screen.splitlines() if " fps" in line), "").strip()
    load = os.getloadavg()
    print(f"Pong in the page at {cols}x{rows}, {seconds:.1f} s with w/s held in turns:")
    print(f"  websocket messages received: {messages / seconds:.1f} per second")
    print(f"  screen updates drawn by xterm.js: {renders / seconds:.1f} per second")
    print(f"  the Pong screen's own line: {own}")
    print(f"  load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}, {os.cpu_count()} CPUs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
