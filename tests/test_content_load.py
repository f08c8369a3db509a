"""Loading content: dataclasses, lookups, placeholders, live source, predictions, start-up cost."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from palace import content
from palace.content import (
    Palace,
    content_root,
    fill_placeholders,
    format_value,
    load_palace,
)
from palace.errors import PalaceError
from palace.live_code import compute_prediction, live_source

FIXTURES = Path(__file__).parent / "fixtures"
GOOD = FIXTURES / "content_good"
REPO = Path(__file__).resolve().parent.parent


@pytest.fixture(autouse=True)
def fixture_code(monkeypatch):
    monkeypatch.syspath_prepend(str(FIXTURES / "content_code"))
    # fixture_code is a test module, not one of the project's packages: allow it here only.
    monkeypatch.setattr(content, "CODE_PACKAGES", ("dqn", "palace", "fixture_code"))
    content.clear_cache()
    yield
    content.clear_cache()


def test_content_root_in_a_checkout() -> None:
    assert content_root() == REPO / "content"
    assert (content_root() / "palace.toml").is_file()


def test_load_builds_frozen_palace_with_lookups() -> None:
    palace = load_palace(GOOD)
    assert isinstance(palace, Palace) and palace.title == "Fixture Palace"
    room = palace.room("alpha")
    assert palace.room(1) is room and palace.room("1") is room
    assert [c.id for c in room.cards] == [f"alpha.card-{n}" for n in range(1, 7)]
    card = palace.card("alpha.card-1")
    assert card.room_id == "alpha" and card.demo == "fixture_code:tiny"
    assert card.pegs == ("84", "00") and card.code[1] == "fixture_code:Box.open"
    assert card.line == 8 and card.source_file.endswith("alpha.toml")
    prompts = palace.prompts()
    assert len(prompts) == 18 and prompts[0].id == "alpha.card-1.p1"
    assert [p.id for p in prompts] == [p.id for c in room.cards for p in c.prompts]
    choice = palace.prompt("alpha.card-1.p2")
    assert (choice.kind, choice.options, choice.answer, choice.card_id) == \
        ("choice", ("one", "two", "three"), "b", "alpha.card-1")
    assert choice.line == 25  # the line of its id
    with pytest.raises(KeyError):
        palace.card("alpha.nope")
    with pytest.raises(AttributeError):
        card.story = "changed"  # type: ignore[misc]


def test_placeholders_are_filled_from_dqn_config() -> None:
    from dqn.config import get_preset

    seed = get_preset("seed")
    palace = load_palace(GOOD)
    card = palace.card("alpha.card-1")
    assert card.story == f"A story with {seed.batch_size} things."
    assert card.text("story") == card.story
    assert palace.prompt("alpha.card-1.p1").answers[0] == format_value(seed.gamma)
    assert str(seed.gamma) in palace.room("alpha").intro
    # code fragments are code, never filled
    assert palace.prompt("alpha.card-2.p1").fragment == "value = reward *   gamma"


def test_fill_placeholders_and_formatting() -> None:
    from dqn.config import get_preset

    nature = get_preset("nature")
    assert fill_placeholders("γ={nature.gamma}") == f"γ={format_value(nature.gamma)}"
    assert fill_placeholders("{seed.buffer_size:,}") == f"{get_preset('seed').buffer_size:,}"
    # unknown placeholders and other braces stay as written
    assert fill_placeholders("{seed.nope} {paper.gamma} {0: 'NOOP'} {x}") == \
        "{seed.nope} {paper.gamma} {0: 'NOOP'} {x}"
    assert format_value(0.00025) == "0.00025" and format_value(1e-05) == "0.00001"
    assert format_value((120, 84)) == "120, 84" and format_value(True) == "True"


def test_load_is_cached_until_cleared() -> None:
    first = load_palace(GOOD)
    assert load_palace(GOOD) is first
    content.clear_cache()
    assert load_palace(GOOD) is not first


def test_live_source_of_functions_methods_and_constants() -> None:
    assert live_source("fixture_code:discounted").startswith("def discounted(")
    assert live_source("fixture_code:Box.open") == 'def open(self) -> str:\n    return "opened"\n'
    assert live_source("fixture_code:DISCOUNTS") == "DISCOUNTS = (1.0, 0.5, 0.25)\n"
    assert live_source("fixture_code:Box").startswith("class Box:")
    for ref, text in [("fixture_code", "not of the form"), ("fixture_code:nope", "no attribute 'nope'"),
                      ("no_such_mod:x", "no module 'no_such_mod'")]:
        with pytest.raises(PalaceError, match=text):
            live_source(ref)


def test_live_source_of_real_dqn_code() -> None:
    source = live_source("dqn.config:get_preset")
    assert source.startswith("def get_preset(")
    assert "PRESETS" in source


def test_compute_prediction_runs_the_function() -> None:
    palace = load_palace(GOOD)
    predict = next(p for p in palace.prompts() if p.kind == "predict")
    assert compute_prediction(predict) == 42


@pytest.mark.slow
def test_loading_and_filling_import_no_torch() -> None:
    code = ("import sys, time; t = time.perf_counter(); from palace import content; "
            "content.CODE_PACKAGES += ('fixture_code',); from palace.content import load_palace; "
            f"p = load_palace({str(GOOD)!r}); d = time.perf_counter() - t; "
            "assert 'torch' not in sys.modules and 'gymnasium' not in sys.modules, 'heavy import'; "
            "print(len(p.prompts()), round(d, 3))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO,
                         env={"PYTHONPATH": str(FIXTURES / "content_code"), "PATH": "/usr/bin"},
                         timeout=60)
    assert out.returncode == 0, out.stderr
    count, seconds = out.stdout.split()
    assert count == "18"
    assert float(seconds) < 0.5  # generous under load; alone it is ~20 ms
