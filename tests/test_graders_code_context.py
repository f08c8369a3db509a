"""What the source around a cloze's blank decides (palace/review/code_context.py), the
negative dims of a prompt's `rank`, and recall's other writings (palace/review/text_forms.py):
each rule with the trap next to it.

    python -m pytest -q tests/test_graders_code_context.py
"""

from __future__ import annotations

import textwrap

import pytest

from palace.review import graders
from palace.review.code_context import reads_differently, source_aliases
from palace.review.code_match import same_code
from palace.review.text_forms import rounded_hedge, same_compound

STORE = '''def store(self, x):
    pos = self.pos
    self.items[pos] = x
    self.pos = (pos + 1) % self.size
'''


def test_a_local_alias_is_its_value_until_something_changes_it():
    assert source_aliases(STORE, "self.pos = (pos + 1) % self.size") == (("pos", "self.pos"),)
    aliases = source_aliases(STORE, "self.pos = (pos + 1) % self.size")
    assert same_code("self.pos = (self.pos + 1) % self.size", "self.pos = (pos + 1) % self.size",
                     aliases=aliases)
    # a store to the local name is not a store to the attribute
    assert not same_code("pos = (pos + 1) % self.size", "self.pos = (pos + 1) % self.size",
                         aliases=aliases)
    moved = STORE.replace("    self.items[pos] = x\n", "    self.pos += 1\n")
    assert source_aliases(moved, "self.pos = (pos + 1) % self.size") == ()
    called = STORE.replace("    self.items[pos] = x\n", "    self.reset()\n")
    assert source_aliases(called, "self.pos = (pos + 1) % self.size") == ()


@pytest.mark.parametrize("typed, expected, same", [
    ("cudnn.deterministic = True", "torch.backends.cudnn.deterministic = True", True),
    ("ceil(log(a / b))", "math.ceil(math.log(a / b))", True),
    ("cudnn.benchmark = True", "torch.backends.cudnn.deterministic = True", False),
    ("deterministic = True", "torch.backends.cudnn.deterministic = True", False),  # a local
    ("floor(log(a / b))", "math.ceil(math.log(a / b))", False),
    ("Linear(512)", "nn.LazyLinear(512)", False),
])
def test_a_module_prefix_left_out(typed, expected, same):
    assert bool(same_code(typed, expected)) is same


@pytest.mark.parametrize("typed, rank, same", [
    ("mean(dim=-1)", 3, True), ("mean(axis=2)", 3, True), ("mean(-1)", 3, True),
    ("mean(dim=-1)", None, False),  # no rank said: -1 is only itself
    ("mean(dim=-1)", 4, False), ("mean(dim=-3)", 3, False), ("mean(dim=-4)", 3, False),
])
def test_a_negative_dim_is_read_with_the_prompts_rank(typed, rank, same):
    assert bool(same_code(typed, "mean(dim=2)", rank=rank)) is same


def test_logical_not_is_the_bool_negation():
    assert same_code("torch.logical_not(done).float()", "(1.0 - done.float())")
    assert same_code("done.logical_not().float()", "1 - done.float()")
    assert not same_code("torch.logical_not(done)", "(1.0 - done.float())")
    assert not same_code("np.logical_not(done).float()", "(1.0 - done.float())")


def test_an_expression_that_reads_differently_in_its_place():
    source = "def f(r, g, q, done):\n    return r + g * q * (1.0 - done.float())\n"
    assert reads_differently(source, "(1.0 - done.float())", "1.0 - done.float()")
    assert not reads_differently(source, "(1.0 - done.float())", "(1 - done.float())")
    assert not reads_differently(source, "(1.0 - done.float())", "(~done).float()")


def test_a_field_by_its_name_and_another_real_name():
    assert graders.grade_cloze("done: bool", "done").verdict == "right"
    assert graders.grade_cloze("done: bool", "done: int").verdict == "wrong"
    assert graders.grade_cloze("done: bool", "terminated").verdict == "wrong"
    grade = graders.grade_cloze("nn.LazyLinear(512)", "nn.Linear(512)")
    assert grade.verdict == "wrong"  # a real class, not a spelling slip of the lazy one
    assert graders.grade_cloze("nn.LazyLinear(512)", "nn.LazyLinaer(512)").verdict == "close"


def test_a_missing_bracket_is_asked_for():
    source = "def f(r, g, q, done):\n    return r + g * q * (1.0 - done.float())\n"
    with pytest.raises(graders.AskAgain):
        graders.grade_cloze("(1.0 - done.float())", "1.0 - done.float()", source=source)
    assert graders.grade_cloze("(1.0 - done.float())", "(1 - done.float())",
                               source=source).verdict == "right"


@pytest.mark.parametrize("given, answers, asked", [
    ("about 85 million", ["85185251"], True),
    ("~19", ["18.9"], True),
    ("19", ["18.9"], False),  # not hedged: graded as it stands
    ("about 100k", ["100800"], False),  # one figure says too little
    ("about 84 million", ["85185251"], False),  # not the answer rounded
])
def test_a_hedged_rounding(given, answers, asked):
    assert rounded_hedge(given, answers) is asked


def test_a_compound_only_against_a_side_without_a_preposition():
    assert ("gpu one transfer", "gpu transfer") in same_compound(
        "one transfer to the GPU", "GPU transfer")
    # both keep their 'of': never turned into each other
    assert same_compound("the max of the mean", "the mean of the max") == []
    assert graders.grade_recall(["the mean of the max"], "the max of the mean").verdict == "wrong"
    assert graders.grade_recall(["GPU transfer"], "one transfer to the GPU").verdict == "right"
    assert graders.grade_recall(["18.9"], "18.9 ± 1.3").verdict == "right"
    assert graders.grade_recall(["18.9"], "9.3 ± 1.3").verdict == "wrong"
    assert graders.grade_recall(["the mean"], "a mean, as nn.MSELoss does").verdict == "right"
    assert graders.grade_recall(["the mean"], "a sum, so nothing is averaged").verdict == "wrong"


LEARNER = '''class Learner:
    def __init__(self, agent, dtype):
        self._agent = agent
        self.dtype = dtype

    def swap(self, other):
        self._other = other

    def update(self, batch):
        agent = self._agent
        self.swap(None)
        agent.prepare(batch)
        self._thread.submit(agent.step, *batch)
'''


def test_an_alias_survives_a_method_call_that_cannot_rebind_it():
    source = textwrap.dedent(LEARNER[LEARNER.index("    def update"):])
    fragment = "self._thread.submit(agent.step, *batch)"
    # only __init__ assigns self._agent: self.swap() cannot move it, agent.prepare() mutates
    assert source_aliases(source, fragment, LEARNER) == (("agent", "self._agent"),)
    # without the class any method of self may reassign it
    assert source_aliases(source, fragment) == ()
    rebinding = LEARNER.replace("self._other = other", "self._agent = other")
    assert source_aliases(source, fragment, rebinding) == ()


def test_an_attribute_assigned_from_a_name_is_that_name_after_it_not_before():
    source = "def f(self, dtype):\n    self.dtype = dtype\n    x = zeros(dtype=dtype)\n"
    aliases = source_aliases(source, "x = zeros(dtype=dtype)")
    assert aliases == (("self.dtype", "dtype"),)
    assert same_code("x = zeros(dtype=self.dtype)", "x = zeros(dtype=dtype)", aliases=aliases)
    after = "def f(self, dtype):\n    x = zeros(dtype=dtype)\n    self.dtype = dtype\n"
    assert source_aliases(after, "x = zeros(dtype=dtype)") == ()
    assert not same_code("x = zeros(dtype=self.dtype)", "x = zeros(dtype=dtype)",
                         aliases=source_aliases(after, "x = zeros(dtype=dtype)"))
