"""The palace's own content passes `palace check`: every card true to the code, every minimum met."""

from __future__ import annotations

from palace.check import check_content
from palace.content import content_root, load_palace


def test_real_content_is_clean() -> None:
    report = check_content(content_root())
    assert [str(i) for i in report.issues] == []
    assert report.rooms == 5


def test_real_content_loads_for_the_app() -> None:
    palace = load_palace()
    assert [room.number for room in palace.rooms] == [1, 2, 3, 4, 5]
    assert all("{seed." not in card.story for card in palace.cards())
