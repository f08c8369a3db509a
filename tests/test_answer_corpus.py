"""The answer corpus: every prompt of the real palace graded on answers a learner may type.

tests/answer_corpus/<room>.toml holds, per prompt, at least three plausible right answers and
two wrong ones (plus spelling slips that are "close" and non-answers that are asked again).
A change to a grader or a prompt that makes one right answer wrong, or lets one wrong answer
through, fails here. Predict prompts are graded against the value their real code computes.

    python -m pytest -q tests/test_answer_corpus.py
"""

from __future__ import annotations

import random
import tomllib
from functools import cache
from pathlib import Path

import pytest

from palace.content import load_palace
from palace.major import load_major, word_to_number
from palace.review import graders

CORPUS = Path(__file__).parent / "answer_corpus"


ANSWER_LISTS = ("right", "wrong", "close", "ask")


@cache
def corpus() -> dict[str, dict]:
    """Every file's answers per prompt: a room file, a held-out batch (heldout-2.toml) and
    forms.toml may each list answers for one prompt; their lists are merged."""
    cases: dict[str, dict] = {}
    for path in sorted(CORPUS.glob("*.toml")):
        seen: set[str] = set()
        for case in tomllib.loads(path.read_text(encoding="utf-8"))["case"]:
            assert case["prompt"] not in seen, f"{path.name}: {case['prompt']} twice"
            assert set(case) <= {"prompt", "kind", *ANSWER_LISTS}, f"{path.name}: {case}"
            seen.add(case["prompt"])
            merged = cases.setdefault(case["prompt"], {"prompt": case["prompt"]})
            for want in ANSWER_LISTS:
                merged.setdefault(want, []).extend(case.get(want, []))
    return cases


PROMPTS = load_palace().prompts()


def _first_of_each_kind_per_room() -> set[str]:
    """The prompts the fast loop grades: the first of each kind in each room (30 of 254). The
    whole corpus (~18 CPU-s, nearly all of it in the graders and the predict prompts' code) is
    slow; run it after a grader or prompt change: python -m pytest -q tests/test_answer_corpus.py"""
    firsts: dict[tuple[str, str], str] = {}
    for prompt in PROMPTS:
        firsts.setdefault((prompt.id.split(".")[0], prompt.kind), prompt.id)
    return set(firsts.values())


FAST_PROMPTS = _first_of_each_kind_per_room()


@cache
def context(prompt_id: str) -> dict:
    prompt = load_palace().prompt(prompt_id)
    if prompt.kind == "peg":
        return {"palace_word": load_major().peg(prompt.number), "word_to_number": word_to_number}
    if prompt.kind == "predict":
        from palace.live_code import compute_prediction

        return {"expected_value": compute_prediction(prompt)}
    if prompt.kind == "cloze":  # the live source, read once, as the review screen's prepare does
        from palace.review.kinds.cloze import grade_context

        return grade_context(prompt)
    return {}


def outcome(prompt, text: str, **extra) -> str:
    try:
        return graders.grade(prompt, text, **context(prompt.id), **extra).verdict
    except graders.AskAgain:
        return "ask"


def test_every_prompt_has_a_corpus_entry_with_three_right_and_two_wrong():
    cases = corpus()
    ids = {p.id for p in PROMPTS}
    assert not set(cases) - ids, f"corpus entries for no prompt: {sorted(set(cases) - ids)}"
    missing = sorted(ids - set(cases))
    assert not missing, f"prompts without answers in the corpus: {missing}"
    thin = [prompt_id for prompt_id, case in cases.items()
            if len(set(case["right"])) < 3 or len(set(case["wrong"])) < 2]
    assert not thin, f"fewer than three right or two wrong answers: {thin}"


@pytest.mark.parametrize("prompt", [
    pytest.param(p, id=p.id, marks=() if p.id in FAST_PROMPTS else pytest.mark.slow)
    for p in PROMPTS])
def test_the_corpus_is_graded_fairly(prompt):
    case = corpus()[prompt.id]
    expected = {want: case[want] for want in ANSWER_LISTS}
    unfair = [(text, want, got) for want, texts in expected.items() for text in texts
              if (got := outcome(prompt, text)) != want]
    assert not unfair, f"{prompt.id}: (answer, should be, graded) {unfair}"


@pytest.mark.parametrize("prompt", [p for p in PROMPTS if p.kind == "choice"],
                         ids=[p.id for p in PROMPTS if p.kind == "choice"])
def test_choice_letters_follow_the_shuffled_order(prompt):
    rng = random.Random(prompt.id)
    right = ord(prompt.answer) - ord("a")
    for _ in range(4):
        order = list(range(len(prompt.options)))
        rng.shuffle(order)
        for shown, index in enumerate(order):
            letter = graders.option_letter(shown)
            want = "right" if index == right else "wrong"
            assert outcome(prompt, letter, option_order=order) == want, (order, letter)
        assert outcome(prompt, prompt.options[right], option_order=order) == "right"


def test_palace_check_places_the_grading_fields():
    from palace.check import _Checker

    def problems(kind: str, prompt: dict) -> list[str]:
        issues: list = []
        _Checker(CORPUS, issues).check_grading_fields("prompt p", kind, prompt, lambda k: 7,
                                                      "room.toml")
        return [f"{i.path}:{i.line}: {i.message}" for i in issues]

    assert problems("recall", {"answers": ["0.995"], "traps": ["0.95"], "tolerance": 0.01}) == []
    assert problems("cloze", {"fragment": "max(dim=1)", "accept": ["max(1)"],
                              "traps": ["max(dim=0)"]}) == []
    assert "is also a right answer" in problems("recall", {"answers": ["s′"], "traps": ["S′"]})[0]
    assert "accept is for choice or cloze" in problems("recall", {"answers": ["x"],
                                                                  "accept": ["y"]})[0]
    assert "traps are for" in problems("choice", {"traps": ["a"]})[0]
    assert problems("recall", {"answers": ["1"], "tolerance": 2})[0].startswith("room.toml:7: ")
    assert problems("peg", {"tolerance": 0.1})


CHOICES = [p for p in PROMPTS if p.kind == "choice"]


def _right_is_the_only_longest(prompt) -> bool:
    lengths = [len(option) for option in prompt.options]
    right = lengths[ord(prompt.answer) - ord("a")]
    return right == max(lengths) and lengths.count(right) == 1


def test_choices_give_nothing_away_by_length_or_letter():
    """A learner who always picks the longest option, or always one letter, must not pass:
    the right option is the only longest in at most a quarter of the choice prompts, and no
    letter is the TOML answer of more than 35 % of them (options are shuffled when shown too)."""
    longest = [p.id for p in CHOICES if _right_is_the_only_longest(p)]
    assert len(longest) <= len(CHOICES) // 4, (
        f"{len(longest)} of {len(CHOICES)} choice prompts have the right option as the only "
        f"longest (at most {len(CHOICES) // 4}): {longest}")
    letters = [p.answer for p in CHOICES]
    worst = max(set(letters), key=letters.count)
    assert letters.count(worst) <= 0.35 * len(CHOICES), (worst, letters.count(worst))


def test_the_length_check_counts_the_only_longest_option():
    from types import SimpleNamespace

    def prompt(answer: str, *options: str):
        return SimpleNamespace(answer=answer, options=options)

    assert _right_is_the_only_longest(prompt("b", "short", "the longest one", "middle"))
    assert not _right_is_the_only_longest(prompt("b", "same length!", "same length!"))
    assert not _right_is_the_only_longest(prompt("a", "short", "the longest one"))
