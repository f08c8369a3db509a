"""The Pong screen driven with Pilot: keys, pause, game over, a broken checkpoint."""

from __future__ import annotations

import pytest
from pong_agents import paddle_y
from textual.app import App
from textual.widgets import Static

from palace.pong import UP
from palace.screens.play import PlayScreen


class PongTestApp(App):
    def __init__(self, screen: PlayScreen) -> None:
        super().__init__()
        self._play = screen

    def on_mount(self) -> None:
        self.push_screen(self._play)


async def wait_for(pilot, condition, seconds: float = 90.0) -> None:
    for _ in range(int(seconds / 0.1)):
        if condition():
            return
        await pilot.pause(0.1)
    raise AssertionError("timed out waiting for the game")


@pytest.mark.slow  # real Pong played through the screen: ~10 s in a full run
async def test_w_sends_up_and_moves_the_paddle_then_pause_stops_the_game():
    screen = PlayScreen(seed=0, no_agent=True)
    async with PongTestApp(screen).run_test(size=(100, 32)) as pilot:
        await wait_for(pilot, lambda: screen.last_tick is not None)
        start = paddle_y(screen.session)
        for _ in range(8):
            await pilot.press("w")
            await pilot.pause(0.05)
        await wait_for(pilot, lambda: paddle_y(screen.session) < start - 10)
        assert screen.session.actions_sent[UP] > 0
        await pilot.press("space")
        # A tick already under way may finish; after that the game must stand still.
        for _ in range(20):
            frozen = screen.session.frame_number
            await pilot.pause(0.5)
            if screen.session.frame_number == frozen:
                break
        assert screen.session.frame_number == frozen
        assert "PAUSED" in str(screen.query_one("#status", Static).render())
        await pilot.press("space")
        await wait_for(pilot, lambda: screen.session.frame_number > frozen)


@pytest.mark.slow  # real Pong through a Pilot app (the fast loop keeps the broken-checkpoint one)
async def test_game_over_is_shown_when_the_episode_ends():
    screen = PlayScreen(seed=0, max_frames=30, no_agent=True)
    async with PongTestApp(screen).run_test(size=(80, 24)) as pilot:
        await wait_for(pilot, lambda: screen.last_tick is not None and screen.last_tick.game_over)
        await pilot.pause(0.1)
        assert "GAME OVER" in str(screen.query_one("#scoreline", Static).render())
        games = screen.session.games
        await pilot.press("r")
        await wait_for(pilot, lambda: screen.session.games == games + 1)


async def test_a_broken_checkpoint_shows_a_message_not_a_crash(tmp_path):
    junk = tmp_path / "broken.pt"
    junk.write_bytes(b"garbage")
    screen = PlayScreen(mode="watch", checkpoint=str(junk))
    async with PongTestApp(screen).run_test(size=(100, 32)) as pilot:
        await wait_for(pilot, lambda: screen.error is not None)
        await pilot.pause(0.1)
        text = str(screen.query_one("#scoreline", Static).render())
        assert "Cannot start Pong" in text and "broken.pt" in text
        await pilot.press("q")  # leaving still works


def _footer_keys(screen) -> dict[str, object]:
    footer = screen.query_one("Footer")
    return {key.key: key for key in footer.query("FooterKey")}


@pytest.mark.slow  # real Pong through a Pilot app (the fast loop keeps the broken-checkpoint one)
async def test_each_mode_shows_its_own_keys_and_q_stays_on_an_80_column_footer():
    for mode, mine, other in [("play", {"w", "s"}, {"plus", "minus"}),
                              ("watch", {"plus", "minus"}, {"w", "s"})]:
        screen = PlayScreen(mode=mode, seed=0, no_agent=True)
        async with PongTestApp(screen).run_test(size=(80, 24)) as pilot:
            await wait_for(pilot, lambda s=screen: s.last_tick is not None)
            await pilot.pause(0.2)
            keys = _footer_keys(screen)
            assert mine <= keys.keys() and not other & keys.keys(), (mode, sorted(keys))
            footer = screen.query_one("Footer")
            assert footer.region.contains_region(keys["q"].region), "q is cut off the footer"
            if mode == "watch":
                await pilot.press("w")  # not a watch key: the agent keeps the paddle
                assert screen.hold.current() == 0


@pytest.mark.slow  # real Pong through a Pilot app (the fast loop keeps the broken-checkpoint one)
async def test_the_agents_four_frames_are_large_enough_to_show_the_ball_at_100x32():
    import numpy as np

    from palace.widgets.frame import FrameView

    screen = PlayScreen(seed=0, no_agent=True)
    async with PongTestApp(screen).run_test(size=(100, 32)) as pilot:
        # wait until the ball is in play in the newest kept frame
        await wait_for(pilot, lambda: screen.last_tick is not None
                       and screen.session.frame_number > 120)
        views = [screen.query_one(f"#frame{i}", FrameView) for i in range(4)]
        for view in views:
            cols, rows = view.image_cells
            assert cols >= 18 and rows >= 9, f"an agent frame is only {cols}×{rows} cells"
        # the brightest pixel of the state (the ball) survives the shrinking
        from palace.screens.play import pooled_for

        state = screen.last_tick.state[-1]
        small = pooled_for(state, *views[-1].size)
        assert small.max() == state.max() and small.shape[1] == views[-1].image_cells[0]
        assert np.count_nonzero(small == state.max()) >= 1


def test_the_game_over_line_keeps_the_scoreboards_order_and_explains_the_last_picture():
    from palace.screens.play import game_over_line

    line = game_over_line(21, 0)
    assert "The computer wins, Computer 21 – You 0" in line and "still shows 20" in line
    assert "You win, Computer 3 – You 21" in game_over_line(3, 21)
    assert "still shows" not in game_over_line(2, 1)  # a time limit: the picture is right


@pytest.mark.slow  # real Pong through a Pilot app (the fast loop keeps the broken-checkpoint one)
async def test_without_a_shipped_agent_the_screen_plays_on_and_says_so(tmp_path, monkeypatch):
    import palace.pong

    monkeypatch.setattr(palace.pong, "SHIPPED_AGENT", tmp_path / "none.pt")
    screen = PlayScreen(mode="watch", seed=0)
    app = PongTestApp(screen)
    async with app.run_test(size=(80, 24)) as pilot:
        await wait_for(pilot, lambda: screen.last_tick is not None)
        assert screen.error is None and screen.no_agent and screen.session.agent is None
        status = str(screen.query_one("#status", Static).render())
        assert "random policy" in status and "no trained agent in this install" in status
        title = str(screen.query_one("#pong-title", Static).render())
        assert title == "Watching a random policy play"


@pytest.mark.slow  # real Pong through a Pilot app (the fast loop keeps the broken-checkpoint one)
async def test_the_title_says_a_random_policy_plays_when_asked_for_one():
    screen = PlayScreen(mode="watch", seed=0, no_agent=True)
    async with PongTestApp(screen).run_test(size=(80, 24)) as pilot:
        await wait_for(pilot, lambda: screen.last_tick is not None)
        assert str(screen.query_one("#pong-title", Static).render()) == \
            "Watching a random policy play"
