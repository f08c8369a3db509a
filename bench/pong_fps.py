"""Sustained drawn frames per second of the Pong screen, and where each frame's time goes.

    python bench/pong_fps.py [--seconds 10] [--size 100x32] [--speed 1]

Runs the real PlayScreen headless (Textual's run_test) at the given terminal size, plays for
`--seconds` with w/s pressed in turns (so the paddle moves and rows change), then prints the
drawn fps and the mean ms per drawn frame for emulation, preprocessing, Q-values and drawing
(drawing = the FrameViews' conversion and diffing plus the side panel's text on the UI thread;
Textual's own compositing to the terminal is not in it). It also prints the screen updates
Textual composed per second (when the UI thread is late, Textual merges frames: in a browser the
page receives one message per composed update) and the UI thread's CPU time per drawn frame
(time.thread_time: what the frame costs, not slowed down by other processes' load).
"""

from __future__ import annotations

import argparse
import asyncio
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
        print(f"terminal {size[0]}×{size[1]}, speed ×{speed:g}, {elapsed:.1f} s of play")
        print(f"drawn: {frames / elapsed:.1f} frames/s ({frames} frames); "
              f"emulated: {screen.session.frame_number} Atari frames in all")
        print(f"composed: {updates / elapsed:.1f} screen updates/s; UI thread CPU "
              f"{cpu * 1000 / max(frames, 1):.1f} ms per drawn frame (all of it, Textual's included)")
        for stage, total in screen.stage_seconds.items():
            ms = (total - start_stages[stage]) * 1000 / max(frames, 1)
            print(f"  {stage:<14} {ms:6.2f} ms per drawn frame")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--size", default="100x32", help="terminal COLSxROWS")
    parser.add_argument("--speed", type=float, default=1.0)
    parser.add_argument("--draw-fps", type=int, default=32, help="the screen's drawing rate")
    args = parser.parse_args()
    cols, rows = (int(v) for v in args.size.lower().split("x"))
    asyncio.run(measure(args.seconds, (cols, rows), args.speed, args.draw_fps))


if __name__ == "__main__":
    main()
