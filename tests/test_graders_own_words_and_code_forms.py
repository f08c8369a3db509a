"""Grader rules of issue 12's fifth round (after held-out batch 8), each with the trap next to
it: a choice answer in the learner's own words, torch code written another way, and the
answers a teacher asks to be made precise. The answer corpus (tests/answer_corpus/forms.toml)
holds the same rules on the real prompts; these pin each rule on its own."""

from __future__ import annotations

import ast
import inspect
import re

import pytest

from palace.review import graders
from palace.review.choice_words import crossed, option_by_meaning, swapped_option, words
from palace.review.cloze_grade import grade_cloze
from palace.review.code_context import (
    _expressions,
    _squeeze,
    module_functions,
    self_attributes,
)
from palace.review.code_match import same_code
from palace.review.text_forms import imprecise

EWMA = ["There is none", "An EWMA uses γ² instead of γ",
        "The discount only applies to negative rewards",
        "An EWMA weighs past values; γ weighs future rewards"]
BOOL = ["It works and gives 1.0 or 0.0, because True and False count as 1 and 0",
        "PyTorch raises an error: subtraction with a bool tensor is not supported",
        "It gives 1.0 − True = 0.0, but only on the CPU; on the GPU it raises",
        "It silently returns done unchanged, as a bool tensor with the same values"]


def test_british_and_american_spellings_are_one_word():
    assert words("the net generalizes").positive == words("the net generalises").positive
    assert words("its behaviour").positive == words("its behavior").positive
    assert words("four hours").positive == {"#4", "hour"}  # 'four', 'hour': no -our to change


def test_not_supported_negates_the_clause_before_it_as_cant_does():
    said = words("you can't subtract a bool tensor")
    option = words("subtraction with a bool tensor is not supported")
    assert said.negated == option.negated == {"subtract", "bool", "tensor"}
    assert option_by_meaning("PyTorch throws an error: you can't subtract a bool tensor",
                             BOOL) == 1
    assert option_by_meaning("it works: True counts as 1", BOOL) == 0


def test_the_options_words_paired_the_other_way_round_are_wrong():
    assert option_by_meaning("an EWMA looks backward, the discount looks forward", EWMA) == 3
    assert option_by_meaning("past for the EWMA, future for gamma", EWMA) == 3
    assert option_by_meaning("an EWMA looks forward, the discount looks backward", EWMA) is None
    assert swapped_option("an EWMA looks forward, the discount looks backward", EWMA) == 3
    assert crossed("EWMA weighs the future and gamma the past", EWMA[3])
    assert not crossed("EWMA weighs the past and gamma the future", EWMA[3])
    grade = graders.grade_choice(EWMA, "d", "EWMA weighs the future and gamma the past")
    assert grade.verdict == "wrong" and "other way round" in grade.detail


def test_denying_the_difference_asked_for_is_there_is_none():
    for said in ("there is no difference", "they're the same", "no real difference", "same thing"):
        assert graders.grade_choice(EWMA, "d", said).verdict == "wrong", said
        assert option_by_meaning(said, EWMA) == 0, said
    # 'the same' inside a longer answer is no denial of a difference
    assert words("the same values as before").positive >= {"same", "valu"}


def test_just_is_only_but_just_before_is_right_before():
    assert "onli" in words("just the next reward").positive
    assert "onli" not in words("just before the network").positive
    assert words("the forward pass").positive == {"network"}  # no 'forward' in time


def test_a_start_that_is_a_whole_phrase_of_one_option_names_it():
    options = ["The weights after update k, read while they are being changed",
               "The target network's weights",
               "The weights after update k − 1, in the acting copy q_actor",
               "Random actions only, until update k is done"]
    assert graders.grade_choice(options, "c", "the weights after update k").verdict == "wrong"
    assert graders.grade_choice(options, "c", "the weights after update k − 1").verdict == "right"
    with pytest.raises(graders.AskAgain):
        graders.grade_choice(options, "c", "the weights after update")


@pytest.mark.parametrize("given, expected, same", [
    ("torch.concat(frames, dim=0)", "torch.cat(frames, dim=0)", True),  # 'Alias of torch.cat'
    ("torch.concatenate(frames)", "torch.cat(frames, dim=0)", True),
    ("torch.clip(x, 0, 1)", "torch.clamp(x, 0, 1)", True),
    ("torch.concat(frames, dim=1)", "torch.cat(frames, dim=0)", False),
    ("torch.stack(frames, dim=0)", "torch.cat(frames, dim=0)", False),
    ("nn.Conv2d(c, 32, kernel_size=(8, 8), stride=(4, 4))", "nn.Conv2d(c, 32, 8, 4)", True),
    ("nn.Conv2d(c, 32, 8, 4, padding=(0, 0))", "nn.Conv2d(c, 32, 8, 4)", True),
    ("nn.Conv2d(c, 32, kernel_size=(8, 4), stride=4)", "nn.Conv2d(c, 32, 8, 4)", False),
    ("nn.Conv2d(c, 32, (4, 4), (8, 8))", "nn.Conv2d(c, 32, 8, 4)", False),
    ("torch.zeros((8, 8))", "torch.zeros(8)", False),  # a shape is no int-or-tuple size
    ('done: "bool"', "done: bool", True),
    ("done: 'float'", "done: bool", False),
    ("torch.relu(y)", "F.relu(y)", True),
    ("nn.ReLU()(y)", "torch.nn.functional.relu(y)", True),
    ("torch.sigmoid(y)", "F.relu(y)", False),
    ("F.elu(y)", "torch.nn.functional.elu(y)", True),
    ("torch.elu(y)", "F.elu(y)", False),  # elu takes an alpha: not read as one activation
])
def test_torch_code_written_another_way(given, expected, same):
    assert same_code(given, expected) is same


NETWORK = '''
class Network(nn.Module):
    def __init__(self, input_size: int = 4) -> None:
        self.conv1 = nn.Conv2d(input_size, 32, kernel_size=8, stride=4)
        self.relu1 = nn.ReLU()
        self.relu2 = nn.ReLU()
        self.act = nn.ELU()

    def forward(self, x):
        x = self.relu1(self.conv1(x))
        return self.relu2(x)
'''


def test_the_sources_self_attributes_and_activation_modules():
    forward = NETWORK.split("    def forward")[1]
    assert dict(self_attributes("def forward(self, x):" + forward.split(":", 1)[1])) == {
        "relu1": "self.relu1", "conv1": "self.conv1", "relu2": "self.relu2"}
    # a name the source binds itself (x) is never read as self.x
    assert "x" not in dict(self_attributes(NETWORK))
    assert dict(module_functions(NETWORK)) == {"self.relu1": "torch.nn.functional.relu",
                                               "self.relu2": "torch.nn.functional.relu"}


def test_self_left_out_and_the_one_relu_module_of_the_fragment():
    fragment = "self.relu1(self.conv1(x))"
    aliases = (("relu1", "self.relu1"), ("conv1", "self.conv1"), ("relu2", "self.relu2"),
               ("torch.nn.functional.relu", "self.relu1"))
    for typed, verdict in (("relu1(conv1(x))", "right"), ("torch.relu(self.conv1(x))", "right"),
                           ("F.relu(conv1(x))", "right"), ("relu2(conv1(x))", "wrong"),
                           ("self.conv1(torch.relu(x))", "wrong")):
        assert grade_cloze(fragment, typed, aliases=aliases).verdict == verdict, typed


def test_the_answers_a_cloze_asks_to_be_made_precise():
    with pytest.raises(graders.AskAgain, match="whole argument"):
        grade_cloze("replace=False", "False")
    assert grade_cloze("replace=False", "True").verdict == "wrong"
    fragment = "nn.Conv2d(input_size, 32, kernel_size=8, stride=4)"
    with pytest.raises(graders.AskAgain, match="names that number"):
        grade_cloze(fragment, "nn.Conv2d(4, 32, 8, 4)", source=NETWORK)
    # another number than the name's own, or no source that gives it one: wrong
    assert grade_cloze(fragment, "nn.Conv2d(3, 32, 8, 4)", source=NETWORK).verdict == "wrong"
    assert grade_cloze("if x > self.delta:", "if x > 0:", source="def f(x):\n    pass\n"
                       ).verdict == "wrong"


def test_a_case_slip_in_one_long_library_name_is_right_with_its_spelling():
    grade = grade_cloze("optim.RMSprop", "optim.RMSProp")
    assert grade.verdict == "right" and "RMSprop" in grade.detail
    assert grade_cloze("optim.Adam", "optim.adam").verdict != "right"  # a short name
    assert grade_cloze("torch.tensor(x)", "torch.Tensor(x)").verdict != "right"  # both real


def test_a_figure_less_precise_than_asked_and_a_share_for_a_count():
    question = "what is γ⁵⁰ (3 decimals)?"
    assert imprecise("0.61", [0.605], question) == "to 3 decimals, please"
    assert imprecise("0.60", [0.605], question) is None  # not its rounding
    assert imprecise("0.6", [0.605], question) is None  # one decimal: too little to ask
    assert imprecise("0.61", [0.605], "what is γ⁵⁰?") is None  # the question asks no places
    assert imprecise("3.0", [2.98], "y (2 decimals)?") is None
    count = "A batch of 32 … how many have a positive reward?"
    assert imprecise("half", [16.0], count) and imprecise("a quarter", [16.0], count) is None
    assert imprecise("0.5", [16.0], count) is None  # a figure is graded as it stands


def test_a_peg_with_its_working_and_a_name_with_its_formula():
    def peg(given: str) -> str:
        return graders.grade_peg("84", "to_number", "fire", given, lambda w: "84").verdict

    assert peg("84 (f = 8, r = 4)") == "right" and peg("84 (f r)") == "right"
    assert peg("48 (f = 4, r = 8)") == "wrong" and peg("84 (f = 8, r = 5)") == "wrong"
    answers = ["computing the targets y", "targets"]
    assert graders.grade_recall(answers, "the targets y = r + γ max Q_target(s′, a′)").right
    assert not graders.grade_recall(answers, "the greedy action = argmax Q_online(s, a)").right


def _segment(lines: list[bytes], node: ast.expr) -> str:
    """`ast.get_source_segment(source, node)` from the source's lines split once (the stdlib
    splits the whole source again on every call: seconds for a module's thousands of nodes)."""
    first, last = node.lineno - 1, node.end_lineno - 1
    if first == last:
        return lines[first][node.col_offset:node.end_col_offset].decode()
    return b"".join([lines[first][node.col_offset:], *lines[first + 1:last],
                     lines[last][:node.end_col_offset]]).decode()


def test_the_expressions_of_a_source_are_those_ast_finds():
    import dqn.replay

    source = inspect.getsource(dqn.replay)  # its docstrings hold s′: columns count bytes
    tree = ast.parse(source)
    lines = [line.encode() for line in re.findall(r"[^\r\n]*(?:\r\n|\r|\n)|[^\r\n]+$", source)]
    nodes = [node for node in ast.walk(tree) if isinstance(node, ast.expr)]
    some = nodes[::max(1, len(nodes) // 50)]  # the oracle itself, against the stdlib's
    assert [_segment(lines, node) for node in some] == [
        ast.get_source_segment(source, node) for node in some]
    assert _expressions(source) == frozenset(_squeeze(_segment(lines, node)) for node in nodes)
    assert _expressions("def (") is None
