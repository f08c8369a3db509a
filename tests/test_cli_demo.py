"""`palace demo` and palace.render: every block type printed, parameters checked, rooms found."""

from __future__ import annotations

import re
from typing import Annotated

import numpy as np
import pytest

from palace import demos as demos_pkg
from palace.cli import main
from palace.demos.base import Choice, Range, demo
from palace.demos.blocks import Image, Series, Table, Text
from palace.render import IMAGE_ROWS, render_blocks

ANSI = re.compile(r"\x1b\[[0-9;]*m")


def render_to_text(blocks: list, width: int = 80, color: bool = False) -> str:
    """The blocks as the terminal would print them (plain text unless `color`)."""
    import io

    from rich.console import Console

    console = Console(file=io.StringIO(), width=width, color_system="truecolor" if color else None,
                      force_terminal=color, legacy_windows=False)
    console.print(render_blocks(blocks, width))
    return console.file.getvalue()


@demo("Every kind of block")
def all_blocks(n: Annotated[int, Range(1, 5)] = 2,
               shade: Annotated[str, Choice("dark", "light")] = "dark",
               noisy: bool = False) -> list:
    """A tiny demo of this test module, so the renderer is tested without the real rooms."""
    pixels = np.zeros((210, 160, 3), dtype=np.uint8)
    pixels[:, 80:] = (255, 255, 255) if shade == "light" else (90, 90, 90)
    return [
        Text(f"**n = {n}**, noisy = {noisy}"),
        Table(["step", "values"], [["raw", "100,800"], ["84×84", 7_056]], title="Pixel counts"),
        Image(pixels, title="Split frame", caption="left black, right " + shade),
        Series([0.0, 1.0, 2.0, 3.0], {"ε": [1.0, 0.5, 0.25, 0.125]}, title="Decay",
               x_label="episode", marks=[(2.0, "floor")]),
    ]


@pytest.fixture
def fixture_room(monkeypatch):
    """A room more, whose demos module is this test file."""
    real = demos_pkg.room_modules
    monkeypatch.setattr(demos_pkg, "room_modules",
                        lambda palace=None: {**real(palace), "fixture-room": __name__})
    return str(list(demos_pkg.room_modules()).index("fixture-room") + 1)


def test_render_every_block_in_80_columns() -> None:
    text = render_to_text(all_blocks(n=4), width=80)
    assert "n = 4" in text and "**" not in text  # Markdown rendered, not shown raw
    assert "Pixel counts" in text and "100,800" in text and "7056" in text
    assert "Split frame" in text and "160×210 · left black, right dark" in text
    assert "Decay" in text and "episode" in text
    assert all(len(line) <= 80 for line in text.splitlines())
    image_rows = [line for line in text.splitlines() if "▀" in line]
    assert 0 < len(image_rows) <= IMAGE_ROWS


def test_images_are_half_blocks_with_both_pixels_coloured() -> None:
    image = Image(np.array([[0, 255], [255, 0]], dtype=np.uint8))
    text = render_to_text([image], width=80, color=True)
    first = text.splitlines()[0]
    assert ANSI.sub("", first) == "▀▀"
    # upper pixel is the foreground, lower pixel the background: black over white, then white over black
    assert "38;2;0;0;0" in first and "48;2;255;255;255" in first
    assert "38;2;255;255;255" in first and "48;2;0;0;0" in first


def test_demo_runs_a_named_demo_with_parameters(fixture_room, capsys) -> None:
    assert main(["demo", fixture_room, "all_blocks", "n=3", "-p", "shade=light"]) == 0
    out = capsys.readouterr().out
    assert "Every kind of block" in out and "n = 3" in out and "right light" in out
    assert main(["demo", "fixture-room", "all-blocks", "noisy=yes"]) == 0
    assert "noisy = True" in capsys.readouterr().out


def test_demo_runs_all_demos_of_a_room(fixture_room, capsys) -> None:
    assert main(["demo", "fixture-room"]) == 0
    assert "n = 2" in capsys.readouterr().out


@pytest.mark.parametrize("argv,message", [
    (["all_blocks", "n=9"], "n = '9' is out of range: expected int in [1, 5]"),
    (["all_blocks", "n=two"], "n = 'two' is not a whole number"),
    (["all_blocks", "shade=grey"], "shade = 'grey' is not one of: dark, light"),
    (["all_blocks", "size=3"], "unknown parameter 'size'"),
    (["all_blocks", "n"], "parameter 'n' is not KEY=VALUE"),
    (["nope"], "has no demo 'nope'; demos: all_blocks"),
    (["n=3"], "parameters need a demo NAME"),
])
def test_bad_input_is_one_line_error(fixture_room, capsys, argv, message) -> None:
    assert main(["demo", fixture_room, *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


def test_unknown_room(capsys) -> None:
    assert main(["demo", "kitchen"]) == 2
    assert "unknown room 'kitchen'; rooms: 1 drawing-table" in capsys.readouterr().err


def test_list_shows_rooms_demos_and_bounds(fixture_room, capsys) -> None:
    assert main(["demo", "--list", "--width", "120"]) == 0
    out = capsys.readouterr().out
    for number, room_id in enumerate(demos_pkg.room_modules(), 1):
        assert f"{number} {room_id}" in out
    assert "all_blocks  Every kind of block" in out
    assert "n: int in [1, 5] (default 2)" in out and "shade: dark | light (default 'dark')" in out


def test_a_real_room_demo_prints(capsys) -> None:
    from palace.demos.base import room_demos

    demos = room_demos("drawing-compass")
    assert demos, "the Drawing Compass has demos"
    assert main(["demo", "2", demos[0].name]) == 0
    assert demos[0].title in capsys.readouterr().out


def test_a_headless_plot_keeps_its_legend_off_the_data():
    # The y axis leaves the legend's rows above the data (palace demo and the TUI alike).
    from palace.demos.blocks import Series
    from palace.render import legend_headroom

    series = Series(x=[0, 1, 2], lines={"a": [1.0, 0.5, 0.0], "b": [0.9, 0.4, 0.1]})
    low, high = legend_headroom(series, canvas_rows=10)
    rows_per_unit = 10 / (high - low)
    # The two legend rows fit between the highest value, 1.0, and the top.
    assert low == 0.0 and (high - 1.0) * rows_per_unit >= 2
