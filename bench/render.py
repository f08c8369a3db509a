"""How long one 210×160 RGB Pong frame takes to become half-block strips.

    python bench/render.py [--frames 300]

Uses real ALE Pong frames (a short random-play episode), so the colour runs are the real ones.
Prints ms per frame for: the conversion at a 100×32 target, at full size (160×105 cells), and
FrameView.update() in a headless app (conversion + diffing + refresh bookkeeping); then update()
plus rendering every line of the widget to the ANSI text a terminal gets (a full repaint). Target ≤ 3 ms per conversion.
"""

from __future__ import annotations

import argparse
import asyncio
import statistics
import time

import numpy as np


def pong_frames(count: int) -> list[np.ndarray]:
    import ale_py
    import gymnasium

    gymnasium.register_envs(ale_py)
    env = gymnasium.make("PongNoFrameskip-v4")
    obs, _ = env.reset(seed=0)
    frames = []
    rng = np.random.default_rng(0)
    while len(frames) < count:
        obs, _, terminated, truncated, _ = env.step(int(rng.integers(6)))
        frames.append(obs)
        if terminated or truncated:
            obs, _ = env.reset()
    env.close()
    return frames


def time_conversion(frames: list[np.ndarray], cols: int, rows: int) -> list[float]:
    from palace import halfblock

    halfblock.to_rows(frames[0], cols, rows)  # warm the style cache, as a running game would
    times = []
    for frame in frames:
        start = time.perf_counter()
        halfblock.to_rows(frame, cols, rows)
        times.append((time.perf_counter() - start) * 1000)
    return times


async def time_widget(frames: list[np.ndarray], size: tuple[int, int], paint: bool = False) -> list[float]:
    """ms per FrameView.update() in a headless app of `size`.

    With `paint`, also turn every line of the widget into the ANSI text a terminal receives:
    a full repaint (an upper bound: the compositor only re-renders changed rows).
    """
    from textual.app import App, ComposeResult

    from palace.widgets.frame import FrameView

    class Bench(App):
        def compose(self) -> ComposeResult:
            yield FrameView(frames[0], pixel_aspect=1.75)

    app = Bench()
    times = []
    async with app.run_test(size=size) as pilot:
        view = app.query_one(FrameView)
        await pilot.pause()
        console = app.console
        for frame in frames:
            start = time.perf_counter()
            view.update(frame)
            if paint:
                for y in range(view.size.height):
                    view.render_line(y).render(console)
            times.append((time.perf_counter() - start) * 1000)
    return times


def report(label: str, times: list[float]) -> None:
    times = sorted(times)
    p95 = times[int(len(times) * 0.95) - 1]
    print(f"{label:<44} median {statistics.median(times):6.3f} ms   p95 {p95:6.3f} ms")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=300)
    args = parser.parse_args()
    frames = pong_frames(args.frames)
    print(f"{len(frames)} real Pong frames, {frames[0].shape} {frames[0].dtype}")
    report("to_rows at 100x32 cells", time_conversion(frames, 100, 32))
    report("to_rows at full size 160x105 cells", time_conversion(frames, 160, 105))
    report("FrameView.update in a 100x32 terminal", asyncio.run(time_widget(frames, (100, 32))))
    report("FrameView.update in a 200x60 terminal", asyncio.run(time_widget(frames, (200, 60))))
    report("update + every line to ANSI, 100x32", asyncio.run(time_widget(frames, (100, 32), paint=True)))
    print("target: <= 3 ms per frame (conversion); the game needs 30+ painted frames/s")


if __name__ == "__main__":
    main()
