"""Pong's frame rate in a browser, in one command: what the page receives and what the palace draws.

    python bench/browser_fps.py [--seconds 20] [--size 100x32]

Starts `palace serve` on a free port (a fresh data folder), opens the palace in Debian's headless
Chromium (/usr/bin/chromium, through Playwright) with the page's terminal at `--size` cells,
opens Pong (`p`) and plays it for `--seconds` with w and s held in turns, as a browser repeats
a held key. Then it prints:

- frames received by the page per second: websocket messages with screen data (textual-serve
  sends one message per screen update the palace's Textual writes, so when the palace is late
  several drawn frames reach the page as one message), their bytes per second and per message;
- screen updates xterm.js drew per second (what the learner sees);
- the palace's own drawn frames per second (the figure on its scoreline, read every half
  second and averaged), so received / drawn says how many frames were merged on the way;
- the load average and the number of CPUs, since every figure here depends on the machine.

The issue's target is >= 20 frames received per second at 100x32. Run it on a quiet machine
for that figure; on a loaded one the palace's share of the CPU sets it.
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))  # the helpers the browser tests use

from browser_support import (  # noqa: E402
    CHROMIUM,
    INSTALL_CHROMIUM,
    PalacePage,
    ServedPalace,
    chromium,
)

GREEN_PADDLE = (92, 186, 92)
FPS = re.compile(r"(\d+(?:\.\d+)?) fps")


def viewport_for(cols: int, rows: int) -> tuple[int, int]:
    return cols * 9 + 8, rows * 18 + 8


def play_pong(page: PalacePage, cols: int, rows: int, seconds: float,
              screenshot: Path | None = None) -> dict[str, Any]:
    """Opens Pong from the map on `page`, plays `seconds` with w/s held in turns, measures."""
    page.fit_to(cols, rows)
    page.wait_for_text("1 Drawing Table", "⏎ Open")
    page.press("p")
    page.wait_for_text("green paddle")
    deadline = time.monotonic() + 180
    while not page.cells_with_colour(GREEN_PADDLE, 30) and time.monotonic() < deadline:
        page.page.wait_for_timeout(200)
    if not page.cells_with_colour(GREEN_PADDLE, 30):
        raise SystemExit("Pong did not start in the page within 180 s:\n" + page.screen())
    page.page.wait_for_timeout(2000)  # past the first frames' start-up
    page.page.evaluate("window.__palace.term.focus()")
    start = page.page.evaluate("performance.now()")
    began = time.monotonic()
    key, own = "w", []
    while time.monotonic() - began < seconds:
        for step in range(15):  # a key held for half a second, as a browser repeats it
            page.page.keyboard.down(key)
            page.page.wait_for_timeout(33)
            if step == 14:
                found = FPS.search(page.screen())
                if found:
                    own.append(float(found.group(1)))
        page.page.keyboard.up(key)
        key = "s" if key == "w" else "w"
    elapsed, sizes, renders = page.page.evaluate(
        """start => {
             const p = window.__palace, sizes = [];
             p.messages.forEach((t, i) => { if (t >= start) sizes.push(p.sizes[i]); });
             return [performance.now() - start, sizes,
                     p.renders.filter(t => t >= start).length];
           }""", start)
    if screenshot is not None:
        page.page.screenshot(path=str(screenshot))
    span = elapsed / 1000
    return {
        "seconds": span,
        "messages_per_s": len(sizes) / span,
        "bytes_per_s": sum(sizes) / span,
        "bytes_per_message": statistics.median(sizes) if sizes else 0,
        "largest_message": max(sizes, default=0),
        "renders_per_s": renders / span,
        "drawn_per_s": statistics.mean(own) if own else float("nan"),
        "drawn_samples": len(own),
    }


def report(result: dict[str, Any], cols: int, rows: int) -> str:
    load = os.getloadavg()
    merged = (result["messages_per_s"] / result["drawn_per_s"]
              if result["drawn_per_s"] == result["drawn_per_s"] and result["drawn_per_s"] > 0
              else float("nan"))
    return "\n".join([
        f"Pong in the page at {cols}x{rows}, {result['seconds']:.1f} s with w/s held in turns:",
        f"  frames received by the page: {result['messages_per_s']:.1f} per second "
        f"(websocket messages; target >= 20)",
        f"  bytes received: {result['bytes_per_s'] / 1000:.1f} kB per second, "
        f"median {result['bytes_per_message']:.0f} B per message, "
        f"largest {result['largest_message']} B",
        f"  screen updates drawn by xterm.js: {result['renders_per_s']:.1f} per second",
        f"  frames drawn by the palace: {result['drawn_per_s']:.1f} per second "
        f"(its scoreline, {result['drawn_samples']} readings); received / drawn = {merged:.2f}",
        f"  load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}, {os.cpu_count()} CPUs",
    ])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="seconds of play measured")
    parser.add_argument("--size", default="100x32", help="terminal cells in the page, COLSxROWS")
    args = parser.parse_args()
    if not Path(CHROMIUM).is_file():
        raise SystemExit(INSTALL_CHROMIUM)
    try:
        cols, rows = (int(part) for part in args.size.lower().split("x"))
    except ValueError:
        raise SystemExit(f"--size: expected COLSxROWS such as 100x32, got {args.size!r}") from None
    if not (40 <= cols <= 500 and 12 <= rows <= 300) or not 1 <= args.seconds <= 3600:
        raise SystemExit("--size: 40x12 to 500x300 cells; --seconds: 1 to 3600")
    print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}", flush=True)
    with tempfile.TemporaryDirectory(prefix="palace-fps-") as home, \
            ServedPalace(Path(home)) as served, chromium() as browser:
        with PalacePage(browser, served.url, viewport=viewport_for(cols, rows)) as page:
            result = play_pong(page, cols, rows, args.seconds)
    print(report(result, cols, rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
