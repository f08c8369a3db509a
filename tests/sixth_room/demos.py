"""The sixth room's experiments (registered with @demo like the real rooms')."""

from __future__ import annotations

from typing import Annotated

from palace.demos.base import Range, demo
from palace.demos.blocks import Table, Text


@demo("Echo a word")
def echo(word: str = "mirror", times: Annotated[int, Range(1, 4)] = 2) -> list:
    """The word, `times` times: enough to see the room's demo run from the card and the CLI."""
    return [Text(f"**{' '.join([word] * times)}**"),
            Table(["copy", "word"], [[i + 1, word] for i in range(times)], "copies")]
