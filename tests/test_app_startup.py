"""The palace opens light: building the map imports neither torch nor gymnasium."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

TESTS = Path(__file__).parent
pytestmark = pytest.mark.slow  # every test here starts a Python process

SCRIPT = """
import asyncio, sys, tempfile, pathlib
sys.path.insert(0, {tests!r})
from test_app_support import ROOMS, tiny_palace
from palace.app import PalaceApp
from palace.screens.map import MapScreen, RoomBox

async def main():
    app = PalaceApp(tiny_palace(pathlib.Path(tempfile.mkdtemp())))
    async with app.run_test(size=(80, 24)) as pilot:
        await app.workers.wait_for_complete()  # the review-progress worker too
        await pilot.pause()
        assert isinstance(app.screen, MapScreen), app.screen
        assert len(app.screen.query(RoomBox)) == len(ROOMS)
        await pilot.press("1")  # a room is light too
        await pilot.pause()
heavy = [m for m in ("torch", "gymnasium", "ale_py", "textual_plotext") if m in sys.modules]
asyncio.run(main())
heavy += [m for m in ("torch", "gymnasium", "ale_py") if m in sys.modules]
print("HEAVY", sorted(set(heavy)))
"""


def test_opening_the_map_and_a_room_imports_no_torch_or_gymnasium(palace_home):
    result = subprocess.run(
        [sys.executable, "-c", SCRIPT.format(tests=str(TESTS))],
        capture_output=True, text=True, timeout=60,
        env={"PALACE_HOME": str(palace_home), "PATH": "/usr/bin:/bin"},
    )
    assert result.returncode == 0, result.stderr[-2000:]
    assert "HEAVY []" in result.stdout, result.stdout


def test_importing_the_app_module_is_light():
    code = ("import sys; import palace.app; "
            "print(sorted(m for m in ('torch', 'gymnasium', 'textual_plotext', 'fsrs') "
            "if m in sys.modules))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"


NATIVE = """
import os, sys
from palace.app import native_stderr_to_log
with native_stderr_to_log():
    os.write(2, b"A.L.E banner from C++\\n")  # what a native library does
    sys.__stderr__.write("drawn by the app\\n")
    sys.__stderr__.flush()
sys.stderr.write("after the app\\n")
"""


def test_native_writes_to_fd2_go_to_a_log_while_the_app_draws(palace_home):
    """ALE's banner must not land on the screen Textual draws (it garbles the display)."""
    import os
    import pty

    master, slave = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-c", NATIVE], stdin=slave, stdout=slave,
                            stderr=slave, env={**os.environ, "PALACE_HOME": str(palace_home)})
    os.close(slave)
    seen = b""
    while True:
        try:
            chunk = os.read(master, 4096)
        except OSError:  # the child closed the terminal
            break
        if not chunk:
            break
        seen += chunk
    proc.wait(timeout=30)
    os.close(master)
    assert proc.returncode == 0, seen
    assert b"drawn by the app" in seen and b"after the app" in seen
    assert b"banner" not in seen
    assert (palace_home / "native-output.log").read_bytes() == b"A.L.E banner from C++\n"


def test_the_palace_command_opens_the_map_in_a_terminal_and_q_quits(palace_home):
    """`palace` for real: a pseudo-terminal, the real content, the map drawn, q, exit status 0."""
    import fcntl
    import os
    import pty
    import select
    import struct
    import termios
    import time

    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 80, 0, 0))
    env = {**os.environ, "PALACE_HOME": str(palace_home), "TERM": "xterm-256color"}
    proc = subprocess.Popen([sys.executable, "-m", "palace"], stdin=slave, stdout=slave,
                            stderr=slave, env=env, close_fds=True)
    os.close(slave)
    seen = b""
    deadline = time.monotonic() + 30
    try:
        while b"Stone Shaper" not in seen and time.monotonic() < deadline:
            if select.select([master], [], [], 0.1)[0]:
                seen += os.read(master, 65536)
        assert b"Stone Shaper" in seen, seen[-500:]
        assert b"Drawing Table" in seen
        os.write(master, b"q")
        # Keep reading while the app shuts down: it writes its last frames and the terminal
        # reset as it goes, and a pty nobody drains blocks a writer once its buffer is full.
        deadline = time.monotonic() + 60
        while proc.poll() is None and time.monotonic() < deadline:
            if select.select([master], [], [], 0.1)[0]:
                try:
                    seen += os.read(master, 65536)
                except OSError:  # the app closed the terminal
                    break
        status = proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(master)
    assert status == 0
