"""A choice answer that bounds what the right option says can pass the bound is wrong
(palace/review/choice_ranges.py); one that denies a bound, or restates the option, is not."""

import pytest

from palace.content import load_palace
from palace.review import graders
from palace.review.choice_ranges import claims, contradicts

OPTION = ("Q-values are returns: they can be negative or above 1, so squashing them would make "
          "the targets unreachable")


@pytest.mark.parametrize("answer", [
    "returns are always between 0 and 1", "Q-values lie within (0, 1)", "returns are in [0, 1]",
    "they never go above 1", "q values are at most one", "values from zero to one",
])
def test_a_bound_contradicts_what_can_pass_it(answer):
    assert contradicts(answer, OPTION)


@pytest.mark.parametrize("answer", [
    "returns can exceed 1 or drop below zero", "because returns aren't bounded to [0, 1]",
    "Q-values aren't bounded, they're returns", "they can be bigger than one",
    "returns are at most 100",  # a bound above the number the option says can be passed
])
def test_no_conflict_without_an_opposite_bound(answer):
    assert not contradicts(answer, OPTION)


def test_claims_read_both_directions_and_negated_bounds():
    assert claims("never negative") == {("bound", "down", 0.0)}
    assert claims("it can be negative") == {("passes", "down", 0.0)}
    assert claims("not bounded to [0, 1]") == set()


def test_the_choice_grader_marks_a_bound_wrong_and_the_option_in_other_words_right():
    prompt = load_palace().prompt("drawing-compass.stream-controller.no-softmax")
    wrong = graders.grade(prompt, "returns are always between 0 and 1")
    assert wrong.verdict == "wrong" and "opposite" in wrong.detail
    assert graders.grade(prompt, "the returns are never negative and never above 1").verdict == "wrong"
    assert graders.grade(prompt, "returns can be negative or bigger than one").verdict == "right"
