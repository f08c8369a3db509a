"""Sustained drawn frames per second of the Pong screen, and where each frame's time goes.

    python bench/pong_fps.py [--seconds 10] [--size 100x32] [--speed 1]
    python bench/pong_fps.py --replay 150 [--size 100x32]

Runs the real PlayScreen headless (Textual's run_test) at the given terminal size, plays for
`--seconds` with w/s pressed in turns (so the paddle moves and rows change), then prints the
drawn fps and the mean ms per drawn frame for emulation, preprocessing, Q-values and drawing
(drawing = the FrameViews' conversion and diffing plus the side panel's text on the UI thread;
Textual's own compositing to the terminal is not in it). It also prints the screen updates
Textual composed per second (when the UI thread is late, Textual merges frames: in a browser the
page receives one message per composed update) and the UI thread's CPU time per drawn frame
(time.thread_time: what the frame costs, not slowed down by other processes' load), and the
load average. To compare two trees under the same load, run both back to back, the other tree
first on the path: `PYTHONPATH=OTHER_TREE python bench/pong_fps.py; python bench/pong_fps.py`.
"""

from __future__ import annotations

import argparse
import asyncio
import copy
import os
import time


async def measure(seconds: float, size: tuple[int, int], speed: float, draw_fps: int) -> None:
    from textual.app import App

    from palace.screens.play import PlayScreen

    # An untrained network: the same forward pass per frame as the shipped agent, and no file.
    screen = PlayScreen(seed=0, speed=speed, draw_fps=draw_fps, no_agent=True)

    class Bench(App):
        updates = 0

        def on_mount(self) -> None:
            self.push_screen(screen)

        def post_display_hook(self) -> None:  # once per composed screen update
            self.updates += 1

    app = Bench()
    async with app.run_test(size=size) as pilot:
        while screen.last_tick is None:
            if screen.error:
                raise SystemExit(f"cannot start Pong: {screen.error}")
            await pilot.pause(0.1)
        start_frames, start_time = screen.frames_shown, time.perf_counter()
        start_stages = dict(screen.stage_seconds)
        start_updates, start_cpu = app.updates, time.thread_time()  # the app runs on this thread
        key = "w"
        while time.perf_counter() - start_time < seconds:
            await pilot.press(key)
            await pilot.pause(0.05)
            if int((time.perf_counter() - start_time) * 2) % 2:
                key = "s"
            else:
                key = "w"
        elapsed = time.perf_counter() - start_time
        cpu = time.thread_time() - start_cpu
        frames = screen.frames_shown - start_frames
        updates = app.updates - start_updates
        load = os.getloadavg()
        print(f"terminal {size[0]}×{size[1]}, speed ×{speed:g}, {elapsed:.1f} s of play; "
              f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}, {os.cpu_count()} CPUs")
        print(f"drawn: {frames / elapsed:.1f} frames/s ({frames} frames); "
              f"emulated: {screen.session.frame_number} Atari frames in all")
        print(f"composed: {updates / elapsed:.1f} screen updates/s; UI thread CPU "
              f"{cpu * 1000 / max(frames, 1):.1f} ms per drawn frame (all of it, Textual's included)")
        for stage, total in screen.stage_seconds.items():
            ms = (total - start_stages[stage]) * 1000 / max(frames, 1)
            print(f"  {stage:<14} {ms:6.2f} ms per drawn frame")


async def replay(frames: int, size: tuple[int, int]) -> None:
    """The same `frames` game frames drawn and composed one by one: UI CPU per frame, no pacing.

    Plays until `frames` ticks were shown (recording them), pauses the game, then shows the
    recorded ticks again on the UI thread, one per 1/32 s, each composed to the (headless)
    terminal before the next: the UI thread's CPU per frame for a fixed sequence of frames, so
    two trees compare on the same work whatever the game thread's speed on a loaded machine.
    """
    from textual.app import App

    from palace.screens.play import PlayScreen

    screen = PlayScreen(seed=0, draw_fps=32, no_agent=True)
    recorded: list = []

    class Bench(App):
        updates = 0

        def on_mount(self) -> None:
            self.push_screen(screen)

        def post_display_hook(self) -> None:
            self.updates += 1

    app = Bench()
    async with app.run_test(size=size) as pilot:
        show = screen._show

        def record(tick) -> None:
            if len(recorded) < frames:
                recorded.append(copy.deepcopy(tick))  # its own arrays, whatever the game reuses
            show(tick)

        screen._show = record  # the game thread looks it up for every frame
        key = "w"
        while len(recorded) < frames:
            if screen.error:
                raise SystemExit(f"cannot start Pong: {screen.error}")
            await pilot.press(key)
            await pilot.pause(0.25)
            key = "s" if key == "w" else "w"
        screen.paused = True
        await pilot.pause(0.5)
        start_updates, start_cpu, began = app.updates, time.thread_time(), time.perf_counter()
        for tick in recorded:
            show(tick)
            await pilot.pause(1 / 32)
        cpu, elapsed = time.thread_time() - start_cpu, time.perf_counter() - began
        load = os.getloadavg()
        print(f"terminal {size[0]}×{size[1]}, {frames} recorded frames replayed in {elapsed:.1f} s; "
              f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
        print(f"UI thread CPU {cpu * 1000 / frames:.1f} ms per frame (drawing and composing, "
              f"{app.updates - start_updates} screen updates)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--size", default="100x32", help="terminal COLSxROWS")
    parser.add_argument("--speed", type=float, default=1.0)
    parser.add_argument("--draw-fps", type=int, default=32, help="the screen's drawing rate")
    parser.add_argument("--replay", type=int, default=0, metavar="N",
                        help="record N frames, then time drawing exactly those (see replay())")
    args = parser.parse_args()
    cols, rows = (int(v) for v in args.size.lower().split("x"))
    if args.replay > 0:
        asyncio.run(replay(args.replay, (cols, rows)))
    else:
        asyncio.run(measure(args.seconds, (cols, rows), args.speed, args.draw_fps))


if __name__ == "__main__":
    main()
