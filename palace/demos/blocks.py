"""What a demo returns: renderer-neutral blocks that the TUI and the terminal both draw."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Text:
    """A paragraph of Markdown."""

    markdown: str


@dataclass(frozen=True)
class Table:
    """A table of plain cells (numbers are formatted by the demo, not the renderer)."""

    columns: list[str]
    rows: list[list[Any]]
    title: str = ""


@dataclass(frozen=True)
class Image:
    """A picture as an array: (H, W) grayscale or (H, W, 3) RGB, dtype uint8."""

    pixels: np.ndarray
    title: str = ""
    caption: str = ""

    def __post_init__(self) -> None:
        if self.pixels.dtype != np.uint8 or self.pixels.ndim not in (2, 3):
            raise ValueError(f"Image needs an (H, W) or (H, W, 3) uint8 array, got "
                             f"{self.pixels.dtype} {self.pixels.shape}")


@dataclass(frozen=True)
class Series:
    """One or more lines over a shared x axis, for a small plot."""

    x: list[float]
    lines: dict[str, list[float]]
    title: str = ""
    x_label: str = ""
    y_label: str = ""
    marks: list[tuple[float, str]] = field(default_factory=list)  # (x, label) to highlight


Block = Text | Table | Image | Series
