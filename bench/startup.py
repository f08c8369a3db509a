"""How long `palace` takes to show its map.

    python bench/startup.py [--runs 5]

Two figures, each the median over fresh processes (a fresh PALACE_HOME each):
- headless: a new Python process builds PalaceApp over the real content and runs it headless
  (App.run_test) until the map screen is mounted and painted; wall time from spawn to that point.
- pty: the real `palace` command in a pseudo-terminal (100×32) until the map's room names
  appear in what it writes to the terminal; then it is sent `q`.
Also lists heavy modules (torch, gymnasium) that were imported by the time the map showed:
there should be none. Target: under 1 s.
"""

from __future__ import annotations

import argparse
import fcntl
import os
import pty
import select
import shutil
import statistics
import struct
import subprocess
import sys
import tempfile
import termios
import time

HEADLESS = """
import asyncio, sys, time
from palace.app import PalaceApp
from palace.screens.map import MapScreen

async def main():
    app = PalaceApp()
    async with app.run_test(size=(100, 32)) as pilot:
        while not isinstance(app.screen, MapScreen):
            await pilot.pause(0.005)
        await pilot.pause()  # one refresh: the map is painted
        print("MAP", time.process_time(), flush=True)
        heavy = [m for m in ("torch", "gymnasium", "ale_py") if m in sys.modules]
        print("HEAVY", heavy, flush=True)
asyncio.run(main())
"""


def headless_once() -> tuple[float, float, str]:
    env = dict(os.environ, PALACE_HOME=tempfile.mkdtemp())
    start = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-c", HEADLESS], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)
    assert proc.stdout is not None
    elapsed = None
    cpu = 0.0
    heavy = ""
    for line in proc.stdout:
        if line.startswith("MAP") and elapsed is None:
            elapsed = time.perf_counter() - start
            cpu = float(line.split()[1])
        if line.startswith("HEAVY"):
            heavy = line.strip()
    proc.wait()
    if elapsed is None:
        raise SystemExit(f"the headless app did not show its map:\n{proc.stderr.read()}")
    return elapsed, cpu, heavy


def pty_once(command: list[str], marker: bytes, timeout: float = 20.0) -> float:
    env = dict(os.environ, PALACE_HOME=tempfile.mkdtemp(), TERM="xterm-256color",
               COLUMNS="100", LINES="32")
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 32, 100, 0, 0))
    start = time.perf_counter()
    proc = subprocess.Popen(command, stdin=slave, stdout=slave, stderr=slave, env=env,
                            close_fds=True)
    os.close(slave)
    seen = b""
    elapsed = None
    try:
        while time.perf_counter() - start < timeout:
            ready, _, _ = select.select([master], [], [], 0.05)
            if ready:
                try:
                    chunk = os.read(master, 65536)
                except OSError:
                    break
                seen += chunk
                if marker in seen:
                    elapsed = time.perf_counter() - start
                    break
        os.write(master, b"q")
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
    finally:
        os.close(master)
    if elapsed is None:
        raise SystemExit(f"`{' '.join(command)}` did not show {marker!r} within {timeout} s")
    return elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()

    headless = [headless_once() for _ in range(args.runs)]
    times = [t for t, _, _ in headless]
    cpu = [c for _, c, _ in headless]
    print(f"headless, spawn → map painted:   median {statistics.median(times) * 1000:6.0f} ms  "
          f"(min {min(times) * 1000:.0f}, max {max(times) * 1000:.0f}, {args.runs} runs)")
    # CPU time is what the start-up costs on an idle machine; wall time also counts waiting for
    # the other processes on a busy one.
    print(f"  CPU time of the process by then: median {statistics.median(cpu) * 1000:6.0f} ms")
    print(f"  heavy modules loaded at that point: {headless[0][2].removeprefix('HEAVY ')}")

    palace_cmd = shutil.which("palace") or os.path.join(os.path.dirname(sys.executable), "palace")
    if os.path.exists(palace_cmd):
        pty_times = [pty_once([palace_cmd], b"Stone Shaper") for _ in range(args.runs)]
        print(f"`palace` in a 100×32 pty → map:   median {statistics.median(pty_times) * 1000:6.0f} ms"
              f"  (min {min(pty_times) * 1000:.0f}, max {max(pty_times) * 1000:.0f})")
    else:
        print("`palace` is not installed in this environment: pty figure skipped")
    print("target: under 1000 ms")


if __name__ == "__main__":
    main()
