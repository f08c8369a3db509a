"""Helpers for tests that start processes: is one still running, and waiting on a condition."""

from __future__ import annotations

import time
from pathlib import Path


def alive(pid: int) -> bool:
    """The process runs (a zombie left to init runs nothing)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state not in ("Z", "X")


def wait_until(condition, seconds: float) -> bool:
    """Poll `condition` every 0.1 s for up to `seconds`; whether it came true."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.1)
    return bool(condition())
