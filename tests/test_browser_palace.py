"""The palace served by `palace serve` and used in a real browser (Debian's headless Chromium).

One served palace for the module; every test opens its own tab (its own palace process), so each
passes alone and in any order. The page's text and colours are read from its terminal emulator
(xterm.js) — what the learner sees, not what the app meant to send.
"""

from __future__ import annotations

import re
import time

import pytest
from browser_support import (
    PalacePage,
    ServedPalace,
    chromium,
    require_chromium,
    scroll_to_live_code,
    scroll_until,
)

pytestmark = [pytest.mark.browser, pytest.mark.timeout(420)]

ROOMS = ("Drawing Table", "Drawing Compass", "Plumb Line", "Stone", "Stone Shaper")
GREEN_PADDLE = (92, 186, 92)  # ALE Pong's right paddle: the learner's


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    require_chromium()
    server = ServedPalace(tmp_path_factory.mktemp("served_palace_home"), max_sessions=3)
    with server:
        yield server


@pytest.fixture(scope="module")
def browser(served):
    with chromium() as browser:
        yield browser


def open_tab(served: ServedPalace, browser, viewport: tuple[int, int]) -> PalacePage:
    page = PalacePage(browser, served.url, viewport=viewport)
    try:
        page.wait_for_text(*ROOMS, "mastery", "⏎ Open")  # the footer: the page has focus
    except BaseException:
        page.close()
        raise
    return page


@pytest.fixture
def tab(served, browser):
    page = open_tab(served, browser, (1280, 1200))  # a desktop window: about 142x66 cells
    try:
        yield page
    finally:
        page.close()


@pytest.fixture
def tall_tab(served, browser):
    page = open_tab(served, browser, (1280, 2000))  # a tall window: a card needs less scrolling
    try:
        yield page
    finally:
        page.close()


@pytest.fixture
def small_tab(served, browser):
    page = open_tab(served, browser, (910, 590))  # about 100x32 cells
    try:
        yield page
    finally:
        page.close()


def test_page_shows_the_map_with_its_five_rooms_and_keys(tab, tmp_path):
    screen = tab.screen()
    for number, room in enumerate(ROOMS, start=1):
        assert f"{number} {room}" in screen
    cols, rows = tab.size()
    assert screen.splitlines()[rows - 1].strip().startswith("⏎ Open")  # the footer: keys shown
    # The palace knows the page's size: the rightmost room's box closes inside the page.
    top_row = next(line for line in screen.splitlines() if "3 Plumb Line" in line)
    assert top_row.rstrip().endswith("╮") and len(top_row.rstrip()) <= cols
    tab.page.screenshot(path=str(tmp_path / "map.png"))
    assert (tmp_path / "map.png").stat().st_size > 10_000


def test_ctrl_p_opens_the_command_palette_and_escape_closes_it(tab):
    before = tab.screen()
    tab.press("Control+p")
    palette = tab.wait_for_change(before)
    assert "Drawing Table" in palette and palette != before
    tab.type("stats")
    tab.wait_for_text("Stats")
    tab.press("Escape")
    tab.wait_for_text("2 Drawing Compass", "⏎ Open")


def test_the_page_resizes_with_the_window(tab):
    cols, rows = tab.size()
    assert (cols, rows) != (80, 24)
    tab.fit_to(80, 24)

    def whole_at_80x24(screen: str) -> bool:
        lines = screen.splitlines()
        return (len(lines) == 24 and all(len(line) <= 80 for line in lines)
                and lines[23].strip().startswith("⏎ Open")  # the footer on the new last row
                and "1 Drawing Table" in screen and "5 Stone Shaper" in screen)

    tab.wait_until(whole_at_80x24, "the map redrawn whole at 80x24")


def test_1_opens_the_drawing_table_and_enter_a_card_with_live_code_and_a_demo_that_runs(tall_tab):
    tab = tall_tab
    from palace.content import load_palace
    from palace.live_code import live_source

    card = load_palace().rooms[0].cards[0]
    first_line = live_source(card.code[0]).splitlines()[0].strip()
    tab.press("1")
    tab.wait_for_text("Drawing Table", "Objects in this room", card.object)
    tab.press("Enter")
    tab.wait_for_text(card.object, "Room 1 · Drawing Table · object 1")
    assert first_line in scroll_to_live_code(tab, first_line)  # the source, read from dqn/
    # d runs the card's experiment on the real code; its result appears on the page.
    tab.press("d")
    scroll_until(tab, "What the environment said")


def test_a_review_prompt_answered_and_rated_in_the_page_is_in_the_sqlite_file(tab, served):
    tab.press("r")
    screen = tab.wait_for_text("Review", "New")
    assert "Room " in screen
    tab.type("a")
    tab.press("Enter")
    tab.wait_for_text("Good")  # graded: the rating bar is offered
    # A terminal palace on the same data folder holds the same file open meanwhile.
    from palace.review import store

    terminal = store.connect(served.data_dir / store.DB_NAME)
    try:
        before = terminal.execute("SELECT count(*) FROM reviews").fetchone()[0]
        tab.press("3")
        deadline = time.monotonic() + 60
        rows: list[tuple] = []
        while time.monotonic() < deadline and not rows:
            rows = terminal.execute(
                "SELECT prompt_id, rating, answer FROM reviews WHERE answer = 'a' AND rating = 3"
            ).fetchall()
            if not rows:
                tab.page.wait_for_timeout(200)
        assert rows, "the rating given in the page did not reach the served palace's SQLite file"
        assert terminal.execute("SELECT count(*) FROM reviews").fetchone()[0] == before + 1
        assert terminal.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    finally:
        terminal.close()


def paddle_top(tab: PalacePage) -> int | None:
    """Top row of the learner's (green, rightmost) paddle on the page, or None if not drawn."""
    cells = tab.cells_with_colour(GREEN_PADDLE, tolerance=30)
    if not cells:
        return None
    right = max(x for x, _ in cells)
    return min(y for x, y in cells if x >= right - 1)


def hold_until(tab: PalacePage, key: str, done, seconds: float) -> int | None:
    """Holds `key` as a browser sends a held key (a press, then about 30 repeats a second)
    until `done(paddle top row)` or `seconds` pass; returns the paddle's last top row."""
    tab.page.evaluate("window.__palace.term.focus()")
    end = time.monotonic() + seconds
    top = paddle_top(tab)
    while time.monotonic() < end and not (top is not None and done(top)):
        for _ in range(10):
            tab.page.keyboard.down(key)
            tab.page.wait_for_timeout(33)
        top = paddle_top(tab)
    tab.page.keyboard.up(key)
    return top


def test_pong_animates_in_the_page_and_w_moves_the_paddle_up(small_tab):
    tab = small_tab
    tab.press("p")
    tab.wait_until(lambda screen: "1 Drawing Table" not in screen and "green paddle" in screen,
                   "the Pong screen")
    deadline = time.monotonic() + 120
    while paddle_top(tab) is None and time.monotonic() < deadline:
        tab.page.wait_for_timeout(200)
    assert paddle_top(tab) is not None, "the green paddle never appeared on the page"
    # It animates: the page keeps receiving and drawing new frames (bench/browser_shots.py
    # measures the rate; on a loaded machine this only asks for a moving picture).
    # Between points the ball is gone and nothing moves for a while: look for up to 40 s.
    seen, looks, deadline = set(), 0, time.monotonic() + 40
    while len(seen) < 5 and time.monotonic() < deadline:
        seen.add(tab.colours())
        looks += 1
        tab.page.wait_for_timeout(100)
    messages, renders = tab.rates(1.0)
    assert len(seen) >= 5 and messages >= 2 and renders >= 2, (
        f"Pong barely moves: {len(seen)} different pictures in {looks} looks, "
        f"{messages:.1f} messages/s, {renders:.1f} draws/s")
    # Down a little first (room to go up), then w until it has risen 3 rows: on a loaded
    # machine the game runs slowly, so both wait for the paddle, not for a fixed time.
    start = paddle_top(tab)
    low = hold_until(tab, "s", lambda top: top >= start + 3, seconds=10)
    assert low is not None
    high = hold_until(tab, "w", lambda top: top <= low - 3, seconds=40)
    assert high is not None and high <= low - 3, f"w did not move the paddle up: top row {low} → {high}"
    tab.press("q")
    tab.wait_for_text("1 Drawing Table", "⏎ Open")


def test_a_tab_beyond_the_session_limit_gets_a_message(tmp_path, browser):
    with ServedPalace(tmp_path / "home", max_sessions=1) as server:
        first = PalacePage(browser, server.url)
        try:
            first.wait_for_text("1 Drawing Table", "5 Stone Shaper")
            second = PalacePage(browser, server.url)
            try:
                screen = second.wait_for_text("DQN Palace is full: 1 of 1 sessions are open",
                                              "reload this page")
                assert "Drawing Table" not in screen
                second.page.screenshot(path=str(tmp_path / "full.png"))
                # The first tab's palace is unharmed.
                first.press("1")
                first.wait_for_text("Objects in this room")
                # As the message says: close the other tab, reload this one, and it opens.
                # (The slot is free once the closed tab's palace has exited: until then a
                # reload still gets the message, and the learner reloads again.)
                first.close()
                for _ in range(10):
                    second.page.reload()
                    second.page.wait_for_function("window.__palace.term !== null")
                    screen = second.wait_until(
                        lambda s: "1 Drawing Table" in s or "is full" in s, "the map or the message")
                    if "1 Drawing Table" in screen:
                        break
                second.wait_for_text("1 Drawing Table", "5 Stone Shaper")
            finally:
                second.close()
        finally:
            first.close()


# What xterm.js in the page would turn into a clickable link: a URL in the text (its web-links
# addon) or an OSC 8 hyperlink. The palace runs on the server, so a file path or a local URL
# could not open in the learner's browser: everything it shows is plain text.
URL_TEXT = re.compile(r"\b(https?|file|ftp)://", re.IGNORECASE)


def assert_no_links(page: PalacePage, where: str) -> None:
    screen = page.screen()
    assert not URL_TEXT.search(screen), f"a URL the page would make clickable on {where}:\n{screen}"
    assert page.page.evaluate("window.__palace.hyperlinks") == 0, f"an OSC 8 hyperlink on {where}"


def test_the_palace_shows_no_link_the_browser_cannot_open_and_the_pages_reopen_button_works(tab):
    assert_no_links(tab, "the map")
    tab.press("1")
    tab.wait_for_text("Objects in this room")
    assert_no_links(tab, "the Drawing Table")
    tab.press("Enter")
    tab.wait_for_text("The scene")
    assert_no_links(tab, "a card")
    # The page's own control: when the palace quits, "Open it again" starts a new one.
    tab.press("Control+q")
    button = tab.page.locator("#closed button")
    button.wait_for(state="visible", timeout=120_000)
    button.click()
    tab.page.wait_for_function("window.__palace && window.__palace.term !== null",
                               timeout=120_000)
    tab.wait_for_text(*ROOMS, "⏎ Open")
