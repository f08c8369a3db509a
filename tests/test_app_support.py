"""A tiny, fixed palace for the app tests (five rooms, two cards each) and its demos.

The app tests use it so that they do not change whenever a card of the real content is edited
(the snapshots especially). It is real content: TOML files read by `palace.content.load_palace`,
with real code references into dqn/ and real `@demo` functions registered here.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import numpy as np

from palace import content as _content
from palace.demos.base import Choice, Range, demo
from palace.demos.blocks import Image, Series, Table, Text

ROOMS = [
    ("drawing-table", "Drawing Table", "Preprocessing: raw frames become a 4×84×84 state"),
    ("drawing-compass", "Drawing Compass", "The Nature CNN and its twin"),
    ("plumb-line", "Plumb Line", "Acting and remembering: ε-greedy and replay"),
    ("stone", "Stone", "Learning: the Bellman target and the loss"),
    ("stone-shaper", "Stone Shaper", "End of episode: ε decay, hyperparameters"),
]

DEMO_MODULE = __name__  # the demos below register as f"{DEMO_MODULE}:name"
# Content may name code only in the project's packages; the tiny palace's demos live in this
# test module, so the test process allows it too.
_content.CODE_PACKAGES = (*_content.CODE_PACKAGES, DEMO_MODULE.split(".")[0])


def discount(reward: float, gamma: float = 0.99) -> float:
    """A fixed function for the card snapshot's live code (dqn/ code keeps changing)."""
    return gamma * reward


@demo("Epsilon after some episodes")
def epsilon_demo(
    episodes: Annotated[int, Range(0, 1000)] = 10,
    decay: Annotated[float, Range(0.5, 1.0)] = 0.9,
    shape: Annotated[str, Choice("curve", "table")] = "curve",
) -> list:
    """ε after each episode of exponential decay, as a table, a plot and a picture."""
    from dqn.schedules import exponential_epsilon

    eps, values = 1.0, []
    for _ in range(episodes + 1):
        values.append(eps)
        eps = exponential_epsilon(eps, 0.05, decay)
    pixels = np.zeros((8, 8, 3), dtype=np.uint8)
    pixels[:4, :, 0] = 255  # red upper half: easy to find in a rendered frame
    return [
        Text(f"After **{episodes}** episodes ε is {values[-1]:.3f}."),
        Table(["episode", "ε[t]"], [[i, f"{v:.3f}"] for i, v in enumerate(values[:5])], "first episodes"),
        Series(list(range(len(values))), {"epsilon": values}, "ε per episode", "episode", "ε"),
        Image(pixels, "a tiny picture", "red over black"),
    ]


@demo("A demo that breaks")
def broken_demo(size: Annotated[int, Range(1, 5)] = 2) -> list:
    """Raises, to show that a failing experiment is a message, not a crash."""
    raise RuntimeError(f"the stone cracked at size {size}")


@demo("A slow demo")
def slow_demo(seconds: Annotated[float, Range(0.0, 5.0)] = 0.3, fail: bool = False) -> list:
    """Takes a while, so a second Run can overtake it; `fail` makes it raise afterwards."""
    time.sleep(seconds)
    if fail:
        raise ValueError("asked to fail")
    return [Text(f"slept {seconds} s")]


def _card(room_id: str, slug: str, obj: str, concept: str, demo_name: str | None,
          code: str | None, formula: str = "ε ← max(ε_min, ε·decay)") -> str:
    lines = [
        "[[cards]]",
        f'id = "{room_id}.{slug}"',
        f'object = "{obj}"',
        f'concept = "{concept}"',
        f'story = "A {obj.lower()} stands in the {room_id} room, impossible to forget."',
        f'meaning = "{concept} explained plainly."',
        'why = "Because the algorithm needs it."',
        f'formula = "{formula}"',
        'paper_check = "The paper does the same."',
    ]
    if code:
        lines.append(f'code = ["{code}"]')
    if demo_name:
        lines.append(f'demo = "{DEMO_MODULE}:{demo_name}"')
    lines += [
        "  [[cards.prompts]]",
        f'  id = "{room_id}.{slug}.recall"',
        '  kind = "recall"',
        f'  question = "What does the {obj.lower()} stand for?"',
        f'  answers = ["{concept.lower()}"]',
        "",
    ]
    return "\n".join(lines)


def write_palace(root: Path) -> Path:
    """Write the tiny palace under root and return its content folder."""
    content = root / "content"
    (content / "rooms").mkdir(parents=True)
    ids = ", ".join(f'"{room_id}"' for room_id, _, _ in ROOMS)
    (content / "palace.toml").write_text(f'title = "Test Palace"\nrooms = [{ids}]\n', encoding="utf-8")
    for number, (room_id, name, topic) in enumerate(ROOMS, 1):
        first_demo = "epsilon_demo" if number == 1 else None
        second_demo = "broken_demo" if number == 1 else ("slow_demo" if number == 2 else None)
        text = "\n".join([
            f'id = "{room_id}"',
            f'name = "{name}"',
            f"number = {number}",
            f'topic = "{topic}"',
            f'intro = "Room {number} of the route: what happens to one transition here."',
            "",
            _card(room_id, "first", f"Lantern {number}", f"Idea {number}a", first_demo,
                  f"{DEMO_MODULE}:discount" if room_id == "stone" else
                  "dqn.schedules:exponential_epsilon"),
            # Square brackets in text (Q[s][a]) look like markup: the last room checks they show
            _card(room_id, "second", f"Mirror {number}",
                  "Q[s][a] and smoothed[t]" if number == 5 else f"Idea {number}b", second_demo,
                  None, "y[t] = Q[s][a]" if number == 5 else "ε ← max(ε_min, ε·decay)"),
        ])
        (content / "rooms" / f"{room_id}.toml").write_text(text, encoding="utf-8")
    return content


def tiny_palace(root: Path):
    from palace.content import load_palace

    return load_palace(write_palace(root))


def test_the_tiny_palace_loads_with_five_rooms_of_two_cards(tmp_path):
    palace = tiny_palace(tmp_path)
    assert [room.number for room in palace.rooms] == [1, 2, 3, 4, 5]
    assert all(len(room.cards) == 2 for room in palace.rooms)
    assert palace.card("drawing-table.first").demo == f"{DEMO_MODULE}:epsilon_demo"


async def settle(app, pilot) -> None:
    """Let workers (progress, live source, demos) finish and their results be drawn."""
    await app.workers.wait_for_complete()
    await pilot.pause()
    await app.workers.wait_for_complete()
    await pilot.pause()


async def press_and_settle(app, pilot, *keys: str) -> None:
    """Press the keys one at a time, each after the screen and its workers settled.

    Between the keys of one `pilot.press(...)` Textual waits only until the process looks idle
    (its CPU time stops advancing), which a process starved on a loaded machine also looks: a
    key could then reach the screen before the one it opens.
    """
    for key in keys:
        await pilot.press(key)
        await settle(app, pilot)
