"""The Pong screen: play with w/s (or watch an agent), beside what the agent sees and its Q-values.

The game runs in a thread worker that emulates, preprocesses and evaluates the network, then
hands each frame to the UI thread; the UI thread only draws and reads keys.
"""

from __future__ import annotations

import time
from collections import deque
from functools import lru_cache
from typing import Any

from textual import work
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Grid, Horizontal, Vertical
from textual.css.query import NoMatches
from textual.screen import Screen
from textual.widgets import Footer, Static
from textual.worker import get_current_worker

from palace.errors import one_line
from palace.widgets.frame import FrameView
from palace.widgets.steady import SteadyStatic

SPEEDS = (0.25, 0.5, 0.75, 1.0, 1.5, 2.0)


class PlayScreen(Screen):
    """Real ALE Pong: you are the right (green) paddle."""

    CSS_PATH = "play.tcss"
    BINDINGS = [
        Binding("q,escape", "leave", "Leave"),  # first, so a narrow footer never loses it
        Binding("w", "up", "Up"),
        Binding("s", "down", "Down"),
        Binding("up", "up", "Up", show=False),
        Binding("down", "down", "Down", show=False),
        Binding("space,p", "pause", "Pause"),
        Binding("r", "restart", "Restart"),
        Binding("left_square_bracket", "slower", "Slower", key_display="["),
        Binding("right_square_bracket", "faster", "Faster", key_display="]"),
        Binding("plus,equals_sign", "more_epsilon", "ε +", key_display="+"),
        Binding("minus", "less_epsilon", "ε −", key_display="-"),
    ]
    # Keys of one mode only: the paddle in play mode, ε in watch mode.
    MODE_ACTIONS = {"up": "play", "down": "play", "more_epsilon": "watch", "less_epsilon": "watch"}

    def __init__(self, mode: str = "play", checkpoint: str | None = None, epsilon: float = 0.05,
                 speed: float = 1.0, seed: int | None = None, max_frames: int | None = None,
                 draw_fps: int = 32, no_agent: bool = False) -> None:
        """`checkpoint` None means the agent that ships with the palace; `no_agent` plays
        without one (watch: a random policy; play: an untrained network's Q-values)."""
        super().__init__()
        self.mode = mode
        self.checkpoint = checkpoint
        self.no_agent = no_agent
        self.fallback = False  # no_agent because this install has no trained agent
        self.epsilon = epsilon
        self.speed = speed
        self.seed = seed
        self.max_frames = max_frames
        self.draw_fps = draw_fps
        self.session: Any = None
        self.paused = False
        self.error: str | None = None
        self.last_tick: Any = None
        self._draw_times: deque[float] = deque(maxlen=90)
        # The fps figure on the scoreline, recomputed twice a second: a figure that changed every
        # frame made the scoreline's text (and its repaint) new in every frame.
        self._fps_shown, self._fps_at = 0.0, 0.0
        # Seconds spent per stage over all drawn frames (for bench/pong_fps.py).
        self.stage_seconds: dict[str, float] = {"emulation": 0.0, "preprocessing": 0.0,
                                                 "q_values": 0.0, "drawing": 0.0}
        self.frames_shown = 0
        from palace.pong import ActionHold

        self.hold = ActionHold()

    def check_action(self, action: str, parameters: tuple[object, ...]) -> bool | None:
        """Hide (and ignore) the other mode's keys: no ε keys in play, no w/s in watch."""
        mode = self.MODE_ACTIONS.get(action)
        return mode is None or mode == self.mode

    def compose(self) -> ComposeResult:
        with Horizontal(id="pong"):
            with Vertical(id="game"):
                yield Static(self._title(), id="pong-title")
                yield FrameView(id="board")
                # Steady: their per-frame text lays the screen out only when its height may change.
                yield SteadyStatic("Loading Pong…", id="scoreline")
            with Vertical(id="side"):
                yield Static("What the agent sees: frames 1–4, 84×84", id="state-title")
                with Grid(id="stack"):
                    for i in range(4):
                        yield FrameView(id=f"frame{i}", classes="stack-frame")
                # Q-values at most 10 times a second (the latest always shown): new text in
                # every frame cost a repaint per frame and is too fast to read.
                yield SteadyStatic("", id="qvalues", min_interval=0.1)
                yield SteadyStatic("", id="status")
        yield Footer()

    def _title(self) -> str:
        """The line above the board: who plays it."""
        if self.mode == "play":
            return "You: the green paddle, right"
        return "Watching a random policy play" if self.no_agent else "Watching the agent play"

    def on_mount(self) -> None:
        self.run_game()

    # ---- the game loop (a thread) ----
    @work(thread=True, exclusive=True, group="pong")
    def run_game(self) -> None:
        worker = get_current_worker()
        try:
            self.session = self._build_session()
        except Exception as exc:  # a broken checkpoint or a missing ROM: say so, do not crash
            self.error = one_line(exc)
            self.app.call_from_thread(self._show_error, self.error)
            return
        try:
            self._loop(worker)
        finally:
            self.session.close()

    def _loop(self, worker: Any) -> None:
        period = 1.0 / self.draw_fps
        next_time = time.monotonic()
        while not worker.is_cancelled:
            if self.paused or self.session.game_over:
                time.sleep(0.03)
                next_time = time.monotonic()
                continue
            tick = self.session.tick()
            if worker.is_cancelled:
                break
            self.app.call_from_thread(self._show, tick)
            next_time += period
            delay = next_time - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            elif delay < -0.25:
                # A long stall (the UI was busy): start afresh rather than race through the
                # missed frames. Shorter lateness is made up over the next frames, so the game
                # keeps its pace on average.
                next_time = time.monotonic()

    def _build_session(self) -> Any:
        from palace.pong import SHIPPED_AGENT, PongSession, load_pong_agent

        agent = None
        if not self.no_agent and self.checkpoint is None and not SHIPPED_AGENT.is_file():
            # An install without the trained agent (a checkout before its run is shipped): play
            # on without one, and say so, rather than leave the learner at an error.
            self.no_agent = True
            self.fallback = True
            baseline = "a random policy plays" if self.mode == "watch" else \
                "the Q-values are an untrained network's"
            self.app.call_from_thread(self.query_one("#pong-title", Static).update, self._title())
            self.app.call_from_thread(self.notify, f"No trained agent in this install yet, so "
                                      f"{baseline} (docs/RESULTS.md says where its run stands).",
                                      title="Pong", severity="warning", timeout=8)
        if not self.no_agent:
            agent = load_pong_agent(self.checkpoint or SHIPPED_AGENT)
        return PongSession(mode=self.mode, agent=agent, epsilon=self.epsilon, seed=self.seed,
                           speed=self.speed, draw_fps=self.draw_fps, max_frames=self.max_frames,
                           hold=self.hold)

    # ---- drawing (UI thread) ----
    def _show(self, tick: Any) -> None:
        if not self.is_attached:  # a frame that arrives while the screen is being closed
            return
        start = time.perf_counter()
        try:
            self._draw(tick)
        except NoMatches:  # the widgets went away between the check and the draw
            return
        for stage, seconds in tick.timings.items():
            self.stage_seconds[stage] += seconds
        self.stage_seconds["drawing"] += time.perf_counter() - start
        self.frames_shown += 1

    def _draw(self, tick: Any) -> None:
        self.last_tick = tick
        self._draw_times.append(time.monotonic())
        self.query_one("#board", FrameView).update(tick.frame)
        for i in range(4):
            view = self.query_one(f"#frame{i}", FrameView)
            size = view.size  # a lookup through the screen: once, not twice
            view.update(pooled_for(tick.state[i], size.width, size.height))
        computer, you = tick.score
        now = time.monotonic()
        if now - self._fps_at >= 0.5:
            self._fps_shown, self._fps_at = self.fps, now
        fps = self._fps_shown
        player = "You" if self.mode == "play" else "Agent"
        line = f"Computer {computer}  –  {player} {you}    {fps:4.1f} fps    speed ×{self.speed:g}"
        if tick.game_over:
            line = game_over_line(computer, you)
        self.query_one("#scoreline", Static).update(line)
        self.query_one("#qvalues", Static).update(_q_text(tick, self.agent_label))
        self.query_one("#status", Static).update(self._status_text(tick))

    def _status_text(self, tick: Any) -> str:
        who = "you" if self.mode == "play" else ("random policy" if self.no_agent else "agent")
        parts = [f"action ({who}): {_action_label(tick.action)}"]
        if self.fallback:
            parts.append("(no trained agent in this install yet)")
        if self.mode == "watch":
            parts.append(f"ε = {self.epsilon:.2f}  (+/-)")
        else:
            parts.append("w up · s down · nothing = NOOP")
        if self.paused:
            parts.append("PAUSED (space)")
        return "\n".join(parts)

    def _show_error(self, message: str) -> None:
        self.query_one("#scoreline", Static).update(f"[b red]Cannot start Pong:[/] {message}")
        self.notify(message, title="Pong", severity="error")

    @property
    def agent_label(self) -> str:
        """Whose Q-values the side panel shows."""
        if self.no_agent:
            return "untrained network"
        return "trained agent" if self.checkpoint is None else "your checkpoint"

    @property
    def fps(self) -> float:
        times = [t for t in self._draw_times if t > time.monotonic() - 1.5]
        if len(times) < 2:
            return 0.0
        return (len(times) - 1) / (times[-1] - times[0])

    # ---- keys ----
    def action_up(self) -> None:
        from palace.pong import UP

        self.hold.press(UP)

    def action_down(self) -> None:
        from palace.pong import DOWN

        self.hold.press(DOWN)

    def action_pause(self) -> None:
        self.paused = not self.paused
        if self.last_tick is not None:
            self.query_one("#status", Static).update(self._status_text(self.last_tick))

    def action_restart(self) -> None:
        if self.session is None:
            return
        self.hold.release()
        self.session.reset()
        self.paused = False

    def action_slower(self) -> None:
        self._set_speed(-1)

    def action_faster(self) -> None:
        self._set_speed(+1)

    def _set_speed(self, direction: int) -> None:
        index = min(range(len(SPEEDS)), key=lambda i: abs(SPEEDS[i] - self.speed))
        self.speed = SPEEDS[max(0, min(len(SPEEDS) - 1, index + direction))]
        if self.session is not None:
            self.session.speed = self.speed

    def action_more_epsilon(self) -> None:
        self._set_epsilon(self.epsilon + 0.05)

    def action_less_epsilon(self) -> None:
        self._set_epsilon(self.epsilon - 0.05)

    def _set_epsilon(self, value: float) -> None:
        self.epsilon = round(max(0.0, min(1.0, value)), 2)
        if self.session is not None:
            self.session.epsilon = self.epsilon

    def on_unmount(self) -> None:
        self.workers.cancel_group(self, "pong")

    def action_leave(self) -> None:
        self.workers.cancel_group(self, "pong")
        saved = None
        if self.session is not None:
            from palace.paths import data_dir

            try:
                saved = self.session.save_buffer(data_dir())
            except Exception as exc:  # the game is over either way; say why nothing was kept
                self.notify(f"Your game was not saved: {one_line(exc)}", severity="warning")
        if saved is not None:
            self.app.notify(f"Your play is experience now: {self.session.saved_total} "
                            "transitions in your replay buffer (see the Plumb Line).", title="Pong")
        self.dismiss()


def game_over_line(computer: int, you: int) -> str:
    """The result in the scoreboard's order (computer left, you right).

    The emulator ends the episode in the frame where the 21st point is scored, before that
    frame's scoreboard shows it, so the last picture still reads 20: the line says so.
    """
    winner = "You win" if you > computer else ("The computer wins" if computer > you else "Time up")
    line = f"GAME OVER: {winner}, Computer {computer} – You {you}"
    if max(computer, you) == 21:
        line += " (the last picture still shows 20: the game ends before it draws the 21st)"
    return line + ".  r: again  q: leave"


def pooled_for(frame: Any, cols: int, rows: int) -> Any:
    """An 84×84 frame shrunk to the cells it gets by taking the brightest pixel of each block.

    Nearest-neighbour shrinking drops most pixels, and with them the 2-pixel ball; the
    brightest of each block keeps the ball (the brightest thing on Pong's gray court).
    """
    import numpy as np

    height, width = frame.shape[:2]
    side = min(cols, 2 * rows)  # a square picture: one cell is 1×2 pixels
    if side <= 0 or side >= min(height, width):
        return frame
    row_edges, col_edges = _pool_edges(height, width, side - side % 2, side)
    return np.maximum.reduceat(np.maximum.reduceat(frame, row_edges, axis=0), col_edges, axis=1)


@lru_cache(maxsize=16)
def _pool_edges(height: int, width: int, out_h: int, out_w: int) -> tuple[Any, Any]:
    """Where each block of `pooled_for` starts, per axis: the same sizes every frame, so once."""
    import numpy as np

    return (np.linspace(0, height, out_h + 1).astype(int)[:-1],
            np.linspace(0, width, out_w + 1).astype(int)[:-1])


def _action_label(action: int) -> str:
    from palace.pong import PADDLE_NAMES

    return PADDLE_NAMES[action] if 0 <= action < len(PADDLE_NAMES) else str(action)


def _q_text(tick: Any, source: str) -> str:
    if tick.q_values is None:
        return ""
    values = tick.q_values
    low, high = float(values.min()), float(values.max())
    span = (high - low) or 1.0
    lines = [f"Q-values ({source}):"]
    for name, value in zip(tick.q_names, values, strict=True):
        bar = "█" * (1 + int(10 * (float(value) - low) / span))
        mark = " ←" if name == tick.greedy else ""
        lines.append(f" {name:<9} {float(value):+7.3f} {bar}{mark}")
    return "\n".join(lines)


