"""`palace check` never crashes on a value of the wrong type, and points at the line it is on."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from palace.check import check_content

FIXTURES = Path(__file__).parent / "fixtures"
GOOD = FIXTURES / "content_good"
ROOM = GOOD / "rooms" / "alpha.toml"
# ~100 checks of the fixture palace, ~4.6 CPU-s; test_check_fixtures.py and test_hostile_content.py
# keep palace check's errors in the fast loop.
pytestmark = pytest.mark.slow

WRONG_VALUES = ["1", "[1]", "{ a = 1 }"]


def key_lines(last_line: int) -> list[tuple[int, str]]:
    """(line number, key) of every `key = value` line up to last_line (the first two cards:
    the room header and one prompt of every kind)."""
    lines = ROOM.read_text(encoding="utf-8").splitlines()[:last_line]
    return [(n, m.group(2)) for n, line in enumerate(lines, 1)
            if (m := re.match(r"^(\s*)(\w+) = ", line))]


@pytest.fixture
def content(tmp_path: Path, monkeypatch) -> Path:
    monkeypatch.syspath_prepend(str(FIXTURES / "content_code"))
    root = tmp_path / "content"
    shutil.copytree(GOOD, root)
    return root


def test_every_key_with_a_wrong_type_is_reported_at_its_line(content: Path) -> None:
    original = ROOM.read_text(encoding="utf-8").splitlines()
    second_card_end = [n for n, line in enumerate(original, 1) if line == "[[cards]]"][2] - 1
    keys = key_lines(second_card_end)
    assert len(keys) > 30
    missed = []
    for number, key in keys:
        for wrong in WRONG_VALUES:
            lines = original.copy()
            indent = re.match(r"^\s*", lines[number - 1]).group(0)
            lines[number - 1] = f"{indent}{key} = {wrong}"
            if lines[number - 1] == original[number - 1]:
                continue  # `number = 1` is right, not wrong
            (content / "rooms" / "alpha.toml").write_text("\n".join(lines) + "\n", encoding="utf-8")
            report = check_content(content)  # must not raise
            if not any(i.line == number for i in report.issues):
                missed.append((number, key, wrong, [str(i) for i in report.issues]))
    assert missed == []
