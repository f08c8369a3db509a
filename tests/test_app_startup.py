"""The palace opens light: building the map imports neither torch nor gymnasium."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

TESTS = Path(__file__).parent

SCRIPT = """
import asyncio, sys, tempfile, pathlib
sys.path.insert(0, {tests!r})
from test_app_support import tiny_palace
from palace.app import PalaceApp
from palace.screens.map import MapScreen, RoomBox

async def main():
    app = PalaceApp(tiny_palace(pathlib.Path(tempfile.mkdtemp())))
    async with app.run_test(size=(80, 24)) as pilot:
        await app.workers.wait_for_complete()  # the review-progress worker too
        await pilot.pause()
        assert isinstance(app.screen, MapScreen), app.screen
        assert len(app.screen.query(RoomBox)) == 5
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
