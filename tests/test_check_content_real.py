"""The palace's own content passes `palace check`: every card true to the code, every minimum met."""

from __future__ import annotations

import tomllib

import pytest

from palace.check import check_content
from palace.content import content_root, load_palace


def route() -> list[str]:
    """The room ids content/palace.toml lists: the rooms the palace must have."""
    return tomllib.loads((content_root() / "palace.toml").read_text(encoding="utf-8"))["rooms"]


@pytest.mark.slow
def test_real_content_is_clean() -> None:
    report = check_content(content_root())
    assert [str(i) for i in report.issues] == []
    assert report.rooms == len(route()) >= 5


def test_real_content_loads_for_the_app() -> None:
    palace = load_palace()
    assert [room.id for room in palace.rooms] == route()
    assert [room.number for room in palace.rooms] == list(range(1, len(route()) + 1))
    assert all("{seed." not in card.story for card in palace.cards())
