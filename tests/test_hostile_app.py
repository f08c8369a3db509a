"""The palace app under hostile sizes and failures: the "terminal too small" notice goes when
the window is big enough again (it stayed its 8 s, over a palace that fits)."""

from __future__ import annotations

import pytest
from test_app_support import tiny_palace

from palace.app import PalaceApp


def _small_notes(app) -> list[str]:
    return [n.message for n in app._notifications if n.title == "Terminal too small"]


async def _until(pilot, condition, seconds: float = 10.0) -> bool:
    """Wait (on a loaded machine the first resize event comes late) for `condition()`."""
    for _ in range(int(seconds / 0.1)):
        if condition():
            return True
        await pilot.pause(0.1)
    return condition()


@pytest.mark.slow  # a Pilot app (test_app_screens keeps the small-terminal notice)
async def test_the_too_small_notice_goes_after_resizing_back(tmp_path, palace_home):
    app = PalaceApp(tiny_palace(tmp_path))
    async with app.run_test(size=(60, 20)) as pilot:
        assert await _until(pilot, lambda: any("60×20" in n for n in _small_notes(app)))
        await pilot.resize_terminal(100, 32)
        assert await _until(pilot, lambda: _small_notes(app) == [], seconds=3.0)  # < its 8 s
        await pilot.pause(0.5)
        assert _small_notes(app) == []  # gone, not just late
        await pilot.resize_terminal(70, 24)  # too small again: said again
        assert await _until(pilot, lambda: any("70×24" in n for n in _small_notes(app)))
        await pilot.press("q")


@pytest.mark.slow
def test_an_app_that_fails_exits_non_zero_with_one_line(tmp_path, palace_home):
    import os
    import subprocess
    import sys

    code = ("import sys\n"
            "from textual.app import App\n"
            "from palace.errors import OneLineCrash\n"
            "class Broken(OneLineCrash, App):\n"
            "    def on_mount(self):\n"
            "        self.call_later(self.boom)\n"
            "    def boom(self):\n"
            "        raise RuntimeError('a planted bug')\n"
            "app = Broken()\n"
            "app.run(headless=True)\n"
            "sys.exit(app.return_code)\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, env={**os.environ, "PALACE_HOME": str(palace_home)})
    assert done.returncode == 1
    lines = [line for line in done.stderr.splitlines() + done.stdout.splitlines() if line.strip()]
    assert lines == [f"palace: error: RuntimeError: a planted bug (traceback in "
                     f"{palace_home / 'crash.log'})"], lines
    log = (palace_home / "crash.log").read_text(encoding="utf-8")
    assert "Traceback" in log and "in boom" in log and "RuntimeError: a planted bug" in log
