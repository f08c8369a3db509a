"""Screenshots of the palace in a browser, and Pong's frame rate as the page receives it.

    python bench/browser_shots.py [--out docs/screenshots] [--seconds 10] [--size 100x32]

Serves the palace (`palace serve`, a fresh data folder) and opens it in Debian's headless
Chromium (/usr/bin/chromium) through Playwright, with the window sized so the page's terminal
is `--size` cells. Writes map.png (the map), card.png (the first card of the Drawing Table at
its live code) and pong.png (Pong being played). While Pong runs with w/s held in turns for
`--seconds`, it measures what bench/browser_fps.py measures (frames and bytes the page
receives per second, xterm.js's screen updates, the palace's own drawn frames per second).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))  # the helpers the browser tests use
sys.path.insert(0, str(ROOT / "bench"))
from browser_fps import play_pong, report, viewport_for  # noqa: E402
from browser_support import (  # noqa: E402
    CHROMIUM,
    INSTALL_CHROMIUM,
    PalacePage,
    ServedPalace,
    chromium,
    scroll_to_live_code,
)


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
        page = PalacePage(browser, served.url, viewport=viewport_for(cols, rows))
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
        with PalacePage(browser, served.url, viewport=viewport_for(cols, rows)) as page:
            result = play_pong(page, cols, rows, args.seconds, screenshot=out / "pong.png")
            print(f"wrote {out / 'pong.png'}")
    print(report(result, cols, rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
