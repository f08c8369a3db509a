"""The palace app under hostile sizes and failures: the "terminal too small" notice goes when
the window is big enough again (it stayed its 8 s, over a palace that fits)."""

from __future__ import annotations

from test_app_support import tiny_palace

from palace.app import PalaceApp


def _small_notes(app) -> list[str]:
    return [n.message for n in app._notifications if n.title == "Terminal too small"]


async def test_the_too_small_notice_goes_after_resizing_back(tmp_path, palace_home):
    app = PalaceApp(tiny_palace(tmp_path))
    async with app.run_test(size=(60, 20)) as pilot:
        await pilot.pause()
        assert _small_notes(app) and "60×20" in _small_notes(app)[0]
        await pilot.resize_terminal(100, 32)
        await pilot.pause()
        assert _small_notes(app) == []
        await pilot.resize_terminal(70, 24)  # too small again: said again
        await pilot.pause()
        assert _small_notes(app) and "70×24" in _small_notes(app)[0]
        await pilot.press("q")
