"""Every grader on right, near and wrong answers, and on hostile input (never an exception)."""

from __future__ import annotations

import pytest
from test_review_fixtures import make_palace

from palace.major import word_to_number
from palace.review import graders
from palace.review.graders import grade

HOSTILE = [
    "", "   \t\n ", "x" * 10_000, "\x00\x01\x1b[2J\x7f", "🤖🐟🔥" * 50, "שלום עולם",
    "\u202eevil\u202c", "ﬁre", "9" * 5000, "(" * 3000, "torch.Size([" + "9," * 4000 + "])",
    "1e999", "nan", "-inf", "%", "0x10", "٤", "\ud800",
]


@pytest.fixture(scope="module")
def prompts():
    palace = make_palace()
    return {p.id.rsplit(".", 1)[1]: p for p in palace.prompts()}


def _grade(prompt, text, **ctx):
    if prompt.kind == "peg":
        ctx.setdefault("palace_word", "fire" if prompt.number == "84" else "ear")
        ctx.setdefault("word_to_number", word_to_number)
    if prompt.kind == "predict":
        ctx.setdefault("expected_value", 3)
    return grade(prompt, text, **ctx)


def test_recall_normalises_case_spacing_punctuation_and_unicode():
    answers = ["Frame skipping"]
    for text in ["frame skipping", "  FRAME   skipping! ", "frame-skipping", "Ｆｒａｍｅ skipping"]:
        assert graders.grade_recall(answers, text).verdict == "right", text
    # one letter wrong in a long word is that word; more is a spelling slip
    assert graders.grade_recall(answers, "frame skpping").verdict == "right"
    assert graders.grade_recall(answers, "frme skpping").verdict == "close"
    assert graders.grade_recall(answers, "replay buffer").verdict == "wrong"


def test_recall_numbers_compare_numerically():
    for text in ["0.99", ".99", "99 %", "99%", "0.990", "99/100"]:
        assert graders.grade_recall(["0.99"], text).verdict == "right", text
    assert graders.grade_recall(["1e-4"], "0.0001").right
    assert graders.grade_recall(["1e-4"], "10^-4").right
    assert graders.grade_recall(["1000"], "1,000").right
    assert graders.grade_recall(["0.99"], "0.98").verdict == "wrong"  # no "close" for numbers
    assert graders.grade_recall(["0.99"], "0.5").verdict == "wrong"
    assert graders.grade_recall(["4", "four"], "Four").right  # any accepted answer counts


def test_near_miss_carries_a_diff_against_the_expected_answer():
    result = graders.grade_recall(["grayscale"], "greyscal")
    assert result.verdict == "close"
    assert "".join(text for op, text in result.diff if op != "+") == "grayscale"
    assert ("-", "a") in result.diff and ("+", "e") in result.diff
    # one letter wrong in a long word is right, and still shows how it is spelled
    result = graders.grade_recall(["grayscale"], "greyscale")
    assert result.verdict == "right"
    assert ("-", "a") in result.diff and ("+", "e") in result.diff


def test_suggested_rating_follows_the_verdict():
    assert graders.grade_recall(["4"], "4").suggested_rating == 3
    # a near miss does not preselect a passing rating: the learner decides
    assert graders.grade_recall(["grayscale"], "greyscal").suggested_rating == 1
    assert graders.grade_recall(["4"], "7").suggested_rating == 1


def test_choice_by_letter_or_text(prompts):
    p = prompts["which"]
    for text in ["b", "B", "(b)", "b)", "the last", "The LAST.", "b) the last"]:
        assert _grade(p, text).right, text
    assert _grade(p, "the lats").verdict == "close"
    wrong = _grade(p, "a")
    assert wrong.verdict == "wrong" and "the first" in wrong.detail
    assert wrong.expected == "b) the last"
    with pytest.raises(graders.AskAgain, match="not one of the options"):
        _grade(p, "z")
    with pytest.raises(graders.AskAgain, match="names no option"):
        _grade(p, "replay buffer")


def test_order_by_shown_numbers_or_names_with_partial_credit(prompts):
    p = prompts["steps"]  # right order: skip, grayscale, resize, stack
    shown = [2, 0, 3, 1]  # shown as 1. resize 2. skip 3. stack 4. grayscale
    assert _grade(p, "2 4 1 3", shown_order=shown).right
    assert _grade(p, "2413", shown_order=shown).right
    assert _grade(p, "skip, grayscale, resize, stack").right
    assert _grade(p, "skip → greyscale → resize → stack").right
    partial = _grade(p, "skip, grayscale, stack, resize")  # a different order is wrong
    assert partial.verdict == "wrong" and partial.credit == 0.5 and "2 of 4" in partial.detail
    assert _grade(p, "stack, resize, grayscale, skip").verdict == "wrong"
    assert "you gave 2 items" in _grade(p, "skip, grayscale").detail


def test_cloze_ignores_whitespace_but_not_case(prompts):
    p = prompts["cloze"]
    assert _grade(p, "epsilon*epsilon_decay").right
    assert _grade(p, "  epsilon  *   epsilon_decay ").right
    assert _grade(p, "Epsilon * Epsilon_decay").verdict == "close"
    assert _grade(p, "epsilon * epsilon_decy").verdict == "close"
    assert _grade(p, "epsilon_min").verdict == "wrong"


def test_predict_shapes_in_every_spelling():
    for text in ["(6, 3)", "6x3", "6 × 3", "[6,3]", "torch.Size([6, 3])", "6 by 3", "(6,3,)"]:
        assert graders.grade_predict((6, 3), text).right, text
    transposed = graders.grade_predict((6, 3), "(3, 6)")  # the trap itself: wrong, with why
    assert transposed.verdict == "wrong" and "order" in transposed.detail
    assert graders.grade_predict((6, 3), "(6, 4)").verdict == "wrong"
    assert graders.grade_predict((0, 3, 2), "0 3 2").right
    assert graders.grade_predict((6, 3), "(1, 2, 3)").verdict == "wrong"
    assert graders.grade_predict((6, 3), "six by three").detail == "not a shape"
    assert graders.grade_predict((1, 3), "[1, 3]").expected == "(1, 3)"


def test_predict_numbers_text_and_booleans():
    assert graders.grade_predict(3, "3").right
    assert graders.grade_predict(0.3, "30 %").right
    assert graders.grade_predict(0.3, "0.4").verdict == "wrong"
    assert graders.grade_predict("NOOP", "noop").right
    assert graders.grade_predict(True, "yes").right
    assert graders.grade_predict(False, "yes").verdict == "wrong"


def test_predict_against_the_value_the_project_code_computes(prompts):
    from palace.live_code import compute_prediction

    p = prompts["leftfire"]
    value = compute_prediction(p)
    assert grade(p, str(value), expected_value=value).right
    assert grade(p, str(value + 1), expected_value=value).verdict == "wrong"


def test_peg_to_word_accepts_any_valid_peg_and_shows_the_palace_word(prompts):
    p = prompts["peg84"]
    assert _grade(p, "fire").right
    own = _grade(p, "fur")  # f=8, r=4: the learner's own peg
    assert own.right and own.expected == "fire" and "fire" in own.detail
    assert _grade(p, "fier").verdict in ("right", "close")
    wrong = _grade(p, "ball")
    assert wrong.verdict == "wrong" and "95" in wrong.detail


def test_peg_to_number_is_exact_about_leading_zeros(prompts):
    p = prompts["ear"]
    assert _grade(p, "4").right
    assert _grade(p, " 4 ").right
    assert _grade(p, "04").verdict == "wrong" and "different pegs" in _grade(p, "04").detail
    assert _grade(p, "5").verdict == "wrong"


@pytest.mark.parametrize("text", HOSTILE, ids=range(len(HOSTILE)))
def test_hostile_input_never_raises(prompts, text):
    for prompt in prompts.values():
        try:
            result = _grade(prompt, text)
        except graders.AskAgain as exc:  # the only exception: "that is no answer, again"
            assert prompt.kind == "choice" and str(exc)
            continue
        assert result.verdict in ("right", "close", "wrong")
        assert isinstance(result.expected, str)
    for expected in [(6, 3), 0.99, "NOOP", True]:
        graders.grade_predict(expected, text)


def test_empty_answers_are_wrong_with_a_reason(prompts):
    for prompt in prompts.values():
        result = _grade(prompt, "   ")
        assert result.verdict == "wrong" and result.detail == "no answer", prompt.id


def test_clean_drops_controls_and_bidi_marks_and_caps_length():
    assert graders.clean("a\x00b\u202ec") == "abc"
    assert len(graders.clean("x" * 10_000)) == graders.MAX_ANSWER_CHARS
    assert graders.clean(None) == ""


def test_order_items_that_contain_commas_and_arrows():
    items = ["Skip frames (repeat the action, keep the 5th)", "Grayscale (mean over colour)",
             "q_online(states) → [B, 3]", "Stack four frames, with torch.cat"]
    assert graders.grade_order(items, ", ".join(items)).right
    assert graders.grade_order(items, "\n".join(items)).right
    assert graders.grade_order(items, "skip; grayscale; q_online; stack").right
    swapped = "skip; grayscale; stack; q_online"
    assert graders.grade_order(items, swapped).verdict == "wrong"


def test_keyboard_spellings_of_symbols_count():
    assert graders.grade_recall(["84×84"], "84x84").right
    assert graders.grade_recall(["−21", "minus 21"], "-21").right
    assert graders.grade_recall(["100800", "100,800"], "100 800").right
    assert not graders.grade_recall(["12"], "1 2").right
    assert graders.grade_recall(["-21"], "- 21").right
    assert graders.grade_recall(["1e-4"], "1 e-4").right
    assert graders.grade_recall(["100800", "100,800"], "100,800").right


def test_numbers_as_people_write_them():
    recall = graders.grade_recall
    assert recall(["100800"], "210x160x3").right and recall(["3136"], "64 × 7 × 7").right
    assert recall(["50000"], "50k").right and recall(["50000"], "fifty thousand").right
    assert recall(["84"], "eighty-four").right and recall(["-1"], "negative one").right
    assert recall(["65"], "every 65 episodes").right and recall(["3"], "3 (LEFT)").right
    assert recall(["79 %"], "about 79 %").right and recall(["79 %"], "79").right
    assert recall(["0.00025"], "2.5 × 10⁻⁴").right  # superscripts, not NFKC's '10-4'
    assert recall(["0.995"], "0.995 (99.5 %)").right  # a restatement after the answer
    assert recall(["33600"], "210*160 = 33600").right  # a worked answer
    assert recall(["128"], "2^7").right and not recall(["128"], "9^9^9").right
    # exact counts are exact; a tolerance is stated on the prompt, for rounded values only
    assert not recall(["1685667"], "1,685,500").right and not recall(["100800"], "100,790").right
    assert recall(["90.4 %"], "90 %", tolerance=0.005).right
    with pytest.raises(graders.AskAgain, match="one decimal"):  # no tolerance: made precise
        recall(["90.4 %"], "90 %")
    assert not recall(["90.4 %"], "91 %").right
    assert not recall(["-1"], "1").right and not recall(["-21"], "21").right
    assert not recall(["32"], "not 32").right and not recall(["64"], "64 or 65").right


def test_primes_and_traps():
    answers = ["the next state", "s′", "s'"]
    for text in ["s′", "s'", "s prime", "next state s'", "s′ (the next state)"]:
        assert graders.grade_recall(answers, text, traps=["s", "state"]).right, text
    trap = graders.grade_recall(answers, "s", traps=["s", "state"])
    assert trap.verdict == "wrong" and "story" in trap.detail
    assert graders.grade_recall(["0.995"], "0.95", traps=["0.95"]).detail == graders.TRAP_NOTE
    assert not graders.grade_recall(["fill"], "not fill but store").right  # a negation
    assert graders.grade_recall(["fill"], "the fill method").right
    assert not graders.grade_recall(["fill"], "fill_percent", traps=["fill_percent"]).right


def test_number_words_fractions_and_decimal_commas():
    from palace.review.numbers import read_number

    def value(text: str) -> float | None:
        number = read_number(text)
        return None if number is None else number.value

    for text, want in [("one tenth", 0.1), ("a tenth", 0.1), ("half", 0.5), ("a half", 0.5),
                       ("a quarter", 0.25), ("three quarters", 0.75), ("two and a half", 2.5),
                       ("a fifth", 0.2), ("zero point nine nine", 0.99),
                       ("point nine nine", 0.99), ("a hundred and twenty-eight", 128),
                       ("none", 0)]:
        assert value(text) == pytest.approx(want), text
    # a comma with exactly three digits after it (in every group) separates thousands;
    # any other comma between digits is a decimal comma
    for text, want in [("50,000", 50000), ("1,685,667", 1685667), ("0,99", 0.99), ("2,5", 2.5),
                       ("0,00025", 0.00025), ("50,00", 50.0), ("0,904", 0.904),
                       ("90,4 %", 0.904)]:
        assert value(text) == pytest.approx(want), text
    assert value("point") is None and value("and a half") is None and value("a") is None
    recall = graders.grade_recall
    assert recall(["0.99"], "0,99").right and not recall(["0.99"], "0,995").right
    assert recall(["50000"], "50,000").right and not recall(["50000"], "50,00").right
    assert recall(["0.1"], "a tenth").right and not recall(["0.1"], "a hundredth").right


def test_a_right_answer_may_rule_out_a_wrong_one():
    answers, traps = ["q_online", "online", "the online network"], ["q_target", "target"]
    for text in ["q_online, not q_target", "the online net (not the target)",
                 "not q_target but q_online", "q_online rather than q_target"]:
        assert graders.grade_recall(answers, text, traps=traps).right, text
    for text in ["not q_online, q_target", "q_target (not q_online)", "not q_target",
                 "q_online, not q_online", "not q_online"]:
        grade = graders.grade_recall(answers, text, traps=traps)
        assert grade.verdict == "wrong", text
    ruled_out = graders.grade_recall(answers, "q_online, not q_online", traps=traps)
    assert "ruled out" in ruled_out.detail
    assert graders.grade_recall(["0.99"], "0.99, not 0.995").right
    assert not graders.grade_recall(["0.99"], "0.995, not 0.99").right
    assert not graders.grade_recall(["0.99"], "0.99 (or 0.995)").right  # a hedge
    assert graders.grade_recall(["no pooling"], "no pooling at all").right


def test_choice_by_the_learners_own_shortening_of_an_option():
    options = ["There is no loss function at all, so the network has no way to measure its error",
               "No one labels the right action; only a delayed reward says how good things went",
               "Rewards are continuous numbers, and a network can only learn from class labels"]
    said = "nobody labels the right action, only a delayed reward"
    assert graders.grade_choice(options, "b", said).verdict == "right"
    # the same words shown under another letter still name that option
    assert graders.grade_choice(options, "b", said, option_order=[1, 2, 0]).verdict == "right"
    assert graders.grade_choice(options, "b", "no loss function at all").verdict == "wrong"
    # a negation the option lacks never names it; words shared by two options ask again
    with pytest.raises(graders.AskAgain):
        graders.grade_choice(options, "b", "not rewards are continuous numbers")
    with pytest.raises(graders.AskAgain):
        graders.grade_choice(options, "b", "the network")
    short = ["the reward", "done", "the next state"]  # a short option with one word more
    assert graders.grade_choice(short, "b", "the done flag").verdict == "right"
    assert graders.grade_choice(short, "b", "the next state flag").verdict == "wrong"
    with pytest.raises(graders.AskAgain):
        graders.grade_choice(short, "b", "not done")
    spaced = ["zero_grad() and step()", "eval() and requires_grad = False"]
    assert graders.grade_choice(spaced, "b", "eval() and requires_grad=False").verdict == "right"


def test_cloze_whole_float_literals_and_a_trailing_comma():
    fragment = "states = states.float().div_(255.0)"
    for typed in ("states = states.float().div_(255)", "states = states.float().div_(255.)"):
        assert graders.grade_cloze(fragment, typed).verdict == "right"
    assert graders.grade_cloze(fragment, "states = states.float().div_(25.5)").verdict != "right"
    assert graders.grade_cloze("x * 0.5", "x * 0.05").verdict != "right"
    assert graders.grade_cloze("replace=False", "replace=False,").verdict == "right"


def test_peg_number_with_a_percent_sign_and_order_ties_go_to_the_item_it_starts():
    assert graders.grade_peg("20", "to_number", "nose", "20 %", word_to_number).verdict == "right"
    items = ["fill stores random transitions", "select_action picks a",
             "store writes the transition", "sample_batch draws a batch"]
    got = graders.grade_order(items, "fill, select_action, store, sample_batch")
    assert got.verdict == "right"


def test_a_plural_peg_is_right_only_when_the_story_writes_it():
    # 'shoes' spells 60 (its s is a 0): wrong for 6, unless the card's story uses it as the peg
    assert graders.grade_peg("6", "to_word", "shoe", "shoes", word_to_number).verdict == "wrong"
    assert graders.grade_peg("32", "to_word", "moon", "moons", word_to_number).verdict == "wrong"
    story = frozenset({"moons"})  # "32 silver MOONS (32) fly off his blade"
    assert graders.grade_peg("32", "to_word", "moon", "the moons", word_to_number,
                             story).verdict == "right"
    assert graders.grade_peg("6", "to_word", "shoe", "shoes", word_to_number,
                             story).verdict == "wrong"


def test_the_peg_kind_reads_the_story_words_of_its_number():
    from palace.content import load_palace
    from palace.review.session import prepare

    palace = load_palace()
    prompt = palace.prompt("stone.brain-copy.peg-10")  # its story: "big TOES (10)"
    view = prepare(palace, prompt)
    assert view.grade_context["story_words"] == frozenset({"toes"})
