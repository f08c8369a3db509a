"""The prompt-kind registry (palace/review/kinds/): a kind added at test time, in this module,
flows through loading, `palace check`, the review session (prepare, grade, rate into real
SQLite), the review screen, the card's label and the Anki answer, with no other file edited."""

from __future__ import annotations

import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pytest

from palace.check import check_content
from palace.content import ContentError, clear_cache, load_palace
from palace.review import graders, kinds, store
from palace.review.answers import normalise_text
from palace.review.session import ReviewSession, prepare

FIXTURES = Path(__file__).parent / "fixtures"


class Backwards(kinds.PromptKind):
    """Spell a word backwards: a kind with a field of its own (`word`, text with placeholders,
    not an attribute of Prompt) and a check, a prepare and a grader of its own."""

    name = "backwards"
    label = "spell it backwards"
    placeholder = "the word, last letter first"
    fields = {"word": str}
    text_fields = frozenset({"word"})
    takes_traps = True

    def check(self, checker: Any, where: str, card: dict, prompt: dict, at, shown: str) -> None:
        word = prompt.get("word")
        if isinstance(word, str) and len(word.strip()) < 2:
            checker.add(shown, at("word"), f"{where}: a word to reverse needs 2 letters")

    def prepare(self, prompt: Any, view: Any) -> None:
        view.lines = [f"the word: {prompt.field('word')}"]
        view.grade_context["reversed"] = prompt.field("word")[::-1]

    def grade(self, prompt: Any, given: str, context: Mapping[str, Any]) -> graders.Grade:
        expected = context["reversed"]
        if normalise_text(given) == normalise_text(expected):
            return graders.Grade("right", expected, credit=1.0)
        return graders.Grade("wrong", expected, "not the word backwards")

    def anki_answer(self, prompt: Any, view: Any) -> str:
        return view.grade_context["reversed"]


PROMPT = '''
  [[cards.prompts]]
  id = "alpha.card-1.backwards"
  kind = "backwards"
  question = "The card's word, backwards?"
  word = "{WORD}"
'''


@pytest.fixture
def backwards():
    kind = kinds.register(Backwards())
    yield kind
    kinds.unregister(kind.name)


@pytest.fixture
def fixture_code(monkeypatch):
    """The good fixture's references point into content_code/fixture_code.py (a test module,
    allowed in this test only)."""
    monkeypatch.syspath_prepend(str(FIXTURES / "content_code"))
    monkeypatch.setattr("palace.content.CODE_PACKAGES", ("dqn", "palace", "fixture_code"))
    clear_cache()
    yield
    clear_cache()


def content_with(tmp_path: Path, word: str = "net{seed.batch_size}", extra: str = "") -> Path:
    """The good fixture palace with one `backwards` prompt more on its first card."""
    root = tmp_path / "content"
    shutil.copytree(FIXTURES / "content_good", root)
    room = root / "rooms" / "alpha.toml"
    text = room.read_text(encoding="utf-8")
    first_card_end = text.index("[[cards]]", text.index("[[cards]]") + 1)
    prompt = PROMPT.replace("{WORD}", word) + extra
    room.write_text(text[:first_card_end] + prompt.lstrip("\n") + "\n" + text[first_card_end:],
                    encoding="utf-8")
    return root


def test_a_registered_kind_loads_with_its_own_field_filled(tmp_path, backwards, fixture_code):
    palace = load_palace(content_with(tmp_path))
    prompt = palace.prompt("alpha.card-1.backwards")
    assert prompt.kind == "backwards"
    assert prompt.field("word") == "net128"  # a text field of the kind: placeholder filled
    assert prompt.field("question") == prompt.question
    with pytest.raises(KeyError):
        prompt.field("colour")
    assert kinds.names()[-1] == "backwards" and kinds.of(prompt) is backwards


def test_palace_check_runs_the_kinds_own_check_and_field_rules(tmp_path, backwards,
                                                                fixture_code):
    assert [str(i) for i in check_content(content_with(tmp_path)).issues] == []
    broken = content_with(tmp_path / "b", word="x", extra='  wrod = "typo"\n  accept = ["y"]\n')
    lines = (broken / "rooms" / "alpha.toml").read_text(encoding="utf-8").splitlines()
    line_of = {key: next(n for n, line in enumerate(lines, 1) if line.strip().startswith(key))
               for key in ('word =', 'wrod =', 'accept =')}
    found = {(i.line, i.message) for i in check_content(broken).issues}
    where = "prompt alpha.card-1.backwards"
    assert found == {
        (line_of["word ="], f"{where}: a word to reverse needs 2 letters"),
        (line_of["wrod ="], f"{where} (backwards): unknown key 'wrod' (did you mean 'word'?)"),
        (line_of["accept ="], f"{where}: accept is for choice or cloze prompts (recall lists its "
                                 "answers)"),
    }


def test_a_missing_field_of_the_kind_is_a_load_error_at_its_prompt(tmp_path, backwards,
                                                                   fixture_code):
    root = content_with(tmp_path)
    room = root / "rooms" / "alpha.toml"
    room.write_text(room.read_text(encoding="utf-8").replace('  word = "net{seed.batch_size}"\n',
                                                             ""), encoding="utf-8")
    with pytest.raises(ContentError, match=r"alpha\.toml:\d+: prompt alpha\.card-1\.backwards "
                       r"\(backwards\): missing required field 'word'"):
        load_palace(root)


def test_a_registered_kind_is_prepared_graded_and_rated(tmp_path, backwards, fixture_code):
    palace = load_palace(content_with(tmp_path))
    prompt = palace.prompt("alpha.card-1.backwards")
    view = prepare(palace, prompt)
    assert view.problem == "" and view.lines == ["the word: net128"]
    assert graders.grade(prompt, "821TEN", **view.grade_context).verdict == "right"
    assert graders.grade(prompt, "net128", **view.grade_context).verdict == "wrong"
    conn = store.connect(tmp_path / "reviews.sqlite")
    try:
        session = ReviewSession(palace, conn, scope=prompt.id)
        assert session.current is prompt
        assert session.answer("821ten", view).right
        session.rate(3)
        rows = conn.execute("SELECT prompt_id, rating, verdict FROM reviews").fetchall()
        assert [tuple(row) for row in rows] == [(prompt.id, 3, "right")]
    finally:
        conn.close()
    from palace.review.transfer import _anki_answer
    from palace.screens.card import code_focus

    assert _anki_answer(prompt, view) == "821ten"
    assert code_focus(palace.card(prompt.card_id), "fixture_code:discounted") == []


@pytest.mark.slow  # a Pilot review, ~1.3 CPU-s (the registry's own tests stay fast)
async def test_the_review_screen_asks_a_registered_kind(tmp_path, backwards, fixture_code):
    from textual.widgets import Input

    from palace.screens.review import ReviewApp

    palace = load_palace(content_with(tmp_path))
    app = ReviewApp(palace, scope="alpha.card-1.backwards")
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.app.workers.wait_for_complete()
        await pilot.pause()
        answer = pilot.app.screen.query_one("#answer", Input)
        assert answer.placeholder == "the word, last letter first"
        assert "the word: net128" in str(pilot.app.screen.query_one("#lines").render())
        await pilot.press(*"821ten", "enter")
        await pilot.pause()
        assert "right" in str(pilot.app.screen.query_one("#result").render())


def test_without_its_module_the_kind_is_unknown(tmp_path, fixture_code):
    assert "backwards" not in kinds.names()
    with pytest.raises(ContentError, match=r"unknown kind 'backwards' \(kinds: recall, choice, "
                       r"order, cloze, predict, peg\)"):
        load_palace(content_with(tmp_path))
    with pytest.raises(ValueError, match="unknown kind 'backwards'"):
        graders.grade(type("P", (), {"kind": "backwards", "id": "p"})(), "x")


def test_a_kind_name_is_registered_once():
    with pytest.raises(ValueError, match="registered already"):
        kinds.register(kinds.get("recall"))
    with pytest.raises(ValueError, match="text_fields must be among its fields"):
        kinds.register(type("Odd", (kinds.PromptKind,), {"name": "odd",
                                                         "text_fields": frozenset({"x"})})())
    assert "odd" not in kinds.names()
