"""Grader round 9 (issue 12): an index written another way (palace/review/code_index.py), a
number with its working (palace/review/worked_forms.py), a figure rounded coarser than the
prompt states (text_forms.coarser_figure), a count shared out ('one per action'), and order
steps named in other words; each rule with the trap next to it. The answer corpus
(tests/answer_corpus/forms.toml, "round 9") grades them on the real prompts.

    python -m pytest -q tests/test_graders_index_and_working.py
"""

from __future__ import annotations

import pytest

from palace.review import graders
from palace.review.answers import spelling_slip
from palace.review.cloze_grade import grade_cloze
from palace.review.code_index import int_names, without_int_casts
from palace.review.code_match import same_code
from palace.review.numbers import call_value, numbers_in, read_number
from palace.review.text_forms import coarser_figure

SOURCE = '''def pick(model_action: int, other, scale: float) -> int:
    index = _as_int(model_action, "model_action")
    count = int(other)
    guess = other
    loop = 0
    for loop in range(3):
        pass
    return MODEL_ACTIONS[index]


def _as_int(value, what) -> int:
    return int(value)
'''


@pytest.mark.parametrize("typed, expected, same", [
    ("x[len(x) - 1]", "x[-1]", True),
    ("x[len(x) - 2]", "x[-2]", True),
    ("x[len(x)-1, :, :]", "x[-1]", True),
    ("x[x.shape[0] - 1]", "x[-1]", True),
    ("x[x.size(0) - 1]", "x[-1]", True),
    ("x[len(x)]", "x[-1]", False),  # one past the end
    ("x[len(x) - 2]", "x[-1]", False),
    ("x[len(y) - 1]", "x[-1]", False),  # another sequence's length
    ("x[x.shape[1] - 1]", "x[-1]", False),  # another axis
    ("x[len(x) - 0]", "x[0]", False),
])
def test_an_index_counted_from_the_length_is_counted_from_the_end(typed, expected, same):
    assert bool(same_code(typed, expected)) is same


def test_the_names_a_source_holds_an_int_in():
    names = int_names(SOURCE, "")
    assert {"model_action", "count"} <= names  # annotated int; assigned int(…)
    assert not {"other", "guess", "scale", "loop"} & names  # unannotated, float, a loop variable
    assert "index" not in names  # _as_int is the package's: unknown without the package
    assert "index" in int_names(SOURCE.replace("_as_int(model_action", "int(model_action"), "")
    assert "index" in int_names(
        "def f(a) -> int:\n    index = _as_int(a, 'a')\n    return X[index]\n", "dqn")


def test_a_cast_to_int_of_an_int_index_is_no_change_and_arithmetic_on_it_is():
    names = frozenset({"index"})
    assert without_int_casts("return X[int(index)]", names) == "return X[index]"
    assert without_int_casts("return X[int(index) + 1]", names) is None
    assert without_int_casts("return X[int(other)]", names) is None
    assert without_int_casts("return X[index]", names) is None
    fragment = "return MODEL_ACTIONS[index]"
    assert grade_cloze(fragment, "return MODEL_ACTIONS[int(index)]", ints=names).right
    assert not grade_cloze(fragment, "return MODEL_ACTIONS[int(index)]").right
    assert not grade_cloze(fragment, "return MODEL_ACTIONS[int(index) + 1]", ints=names).right


def test_a_call_of_max_min_or_abs_on_numbers_is_its_value():
    assert call_value("max(0, −0.7)") == 0.0
    assert call_value("min(1, 3)") == 1.0
    assert call_value("abs(-2)") == 2.0
    assert call_value("max(0, x)") is None
    assert call_value("relu(-0.7)") is None
    assert call_value("abs(1, 2)") is None


@pytest.mark.parametrize("typed, verdict", [
    ("0 (max(0, −0.7))", "right"),
    ("max(0, -0.7) = 0", "right"),
    ("0 (2 - 2)", "right"),
    ("0 (max(0, 0.7))", "wrong"),  # the working gives 0.7
    ("0 (1 + 1)", "wrong"),
    ("max(0, 0.7) = 0", "wrong"),
    ("-0.7 (max(0, -0.7))", "wrong"),
])
def test_a_number_with_its_working_is_graded_by_both(typed, verdict):
    assert graders.grade_recall(["0", "zero"], typed).verdict == verdict


def test_two_figures_each_with_its_working():
    answers = ["7,056 and 28,224", "7056 and 28224"]
    assert graders.grade_recall(answers, "84*84 = 7056 and 4*7056 = 28224").right
    assert not graders.grade_recall(answers, "84*84 = 7056 and 4*7056 = 28000").right
    assert not graders.grade_recall(answers, "84*84 = 28224 and 4*7056 = 7056").right


@pytest.mark.parametrize("typed, value", [
    ("three Q-values, one per action", 3.0),
    ("3, one for each action", 3.0),
    ("6, one per action", 6.0),
])
def test_a_count_shared_out_one_per_thing_is_the_count(typed, value):
    assert read_number(typed).value == value


def test_minus_one_inside_a_phrase_keeps_its_sign():
    assert numbers_in("a reward of minus one") == [-1.0]
    assert numbers_in("a reward of negative one") == [-1.0]
    assert numbers_in("a reward of one") == [1.0]
    assert not graders.grade_recall(["1", "one"], "a reward of minus one").right
    assert graders.grade_recall(["-1", "minus one"], "a reward of minus one").right


@pytest.mark.parametrize("typed, answers, percent, asked", [
    ("19", ["18.9"], False, True),
    ("19 points", ["18.9"], False, True),
    ("80 %", ["79 %", "79", "0.79"], True, True),
    ("80", ["79 %", "79", "0.79"], True, True),
    ("20", ["18.9"], False, False),  # one figure: too rough
    ("-19", ["18.9"], False, False),  # the other sign
    ("20", ["21", "twenty-one"], False, False),  # an exact count rounded is another count
    ("0.99", ["0.995"], False, False),  # a setting below 1 rounded is another setting
    ("75 %", ["79 %"], True, False),
    ("about 19", ["18.9"], False, False),  # rounded_hedge's, not this one's
])
def test_a_figure_rounded_coarser_than_the_prompt_states_is_asked_again(typed, answers, percent,
                                                                       asked):
    assert bool(coarser_figure(typed, answers, percent)) is asked


def test_the_screen_asks_again_for_a_rounded_measured_figure():
    with pytest.raises(graders.AskAgain, match="one decimal"):
        graders.grade_recall(["18.9"], "19", question="What mean score did DQN reach?")
    assert graders.grade_recall(["18.9"], "21").verdict == "wrong"


def test_two_letters_of_a_short_word_are_another_word_not_a_slip():
    assert not spelling_slip("the median", "the mean")
    assert spelling_slip("epsilon_decy", "epsilon_decay")
    assert graders.grade_recall(["the mean"], "the median").verdict == "wrong"


ITEMS = ["q_online(states) → [B, 3]", "actions.unsqueeze(1) → [B, 1]",
         ".gather(dim=1, index=...) → [B, 1]", ".squeeze(dim=1) → [B]"]


@pytest.mark.parametrize("typed, right", [
    ("forward pass, unsqueeze the actions, gather, squeeze", True),
    ("run the online net, then unsqueeze the actions, then gather, then squeeze", True),
    ("unsqueeze the actions, forward pass, gather, squeeze", False),
    ("forward pass, gather, unsqueeze the actions, squeeze", False),
    ("forward pass, unsqueeze, squeeze, squeeze", False),  # a name twice: nothing left over
    ("forward pass, something, gather, squeeze", False),  # two parts named nothing
])
def test_one_step_in_other_words_is_the_step_left_over(typed, right):
    assert graders.grade_order(ITEMS, typed).right is right


LOOP = ["The agent observes the current state", "The agent chooses an action",
        "The environment advances the game", "The environment returns a reward and the next state"]


@pytest.mark.parametrize("typed, right", [
    ("see state -> pick action -> env step -> reward + new state", True),
    ("pick action -> see state -> env step -> reward + new state", False),
    ("see, pick, step, reward", False),  # no word shared: nothing to place them by
    ("a -> b -> c -> d", False),
])
def test_steps_in_other_words_are_placed_by_the_one_best_matching(typed, right):
    assert graders.grade_order(LOOP, typed).right is right


def test_the_batch_axis_may_be_written_n_as_in_nchw():
    axes = ["B (batch)", "C (channels: stacked frames)", "H (height)", "W (width)"]
    assert graders.grade_order(axes, "NCHW").right and graders.grade_order(axes, "N C H W").right
    assert not graders.grade_order(axes, "NHWC").right
    # where an item starts with N, N is that item, not the batch
    assert graders.grade_order(["N (noise)", "B (batch)"], "NB").right
    assert not graders.grade_order(["N (noise)", "B (batch)"], "BN").right


def test_a_power_of_a_discount_is_worked_out_however_many_steps_it_has():
    from palace.review.numbers import arithmetic

    assert abs(arithmetic("0.99^100") - 0.99 ** 100) < 1e-12
    assert abs(arithmetic("0.995 × 0.9995^1000") - 0.995 * 0.9995 ** 1000) < 1e-12
    assert arithmetic("9^9^9") is None and arithmetic("10^400") is None  # overflows: no value
    assert graders.grade_predict(0.366, "0.99^100 = 0.366").right
    assert not graders.grade_predict(0.366, "0.99^10 = 0.366").right  # the working disagrees
    assert graders.grade_predict(2.5, "|e| - 0.5 = 2.5").right
