"""Cloze code compared as code (palace/review/code_match.py) and choice answers in the
learner's own words (palace/review/choice_words.py): each rule and the traps next to it.

    python -m pytest -q tests/test_graders_code_match.py
"""

from __future__ import annotations

import sys

import pytest

from palace.review import graders
from palace.review.choice_words import option_by_meaning, words
from palace.review.code_match import canonical, same_code

SAME = [
    # keyword or positional, against nn.Conv2d's real signature
    ("nn.Conv2d(input_size, 32, 8, 4)", "nn.Conv2d(input_size, 32, kernel_size=8, stride=4)"),
    ("torch.nn.Conv2d(in_channels=input_size, out_channels=32, kernel_size=8, stride=4)",
     "nn.Conv2d(input_size, 32, kernel_size=8, stride=4)"),
    # numpy's Generator.choice, the receiver unknown; a default said out loud
    ("self.rng.choice(self.count, batch_size, replace=False)",
     "self.rng.choice(self.count, size=batch_size, replace=False)"),
    ("rng.choice(n, size=k, replace=True)", "rng.choice(n, size=k)"),
    # torch builtins by their docstring signatures
    ("x.max(1).values", "x.max(dim=1).values"),
    ("gather(1, a.unsqueeze(1))", "gather(dim=1, index=a.unsqueeze(1))"),
    ("torch.cat(frames, 0)", "torch.cat(frames, dim=0)"),
    ("torch.zeros((n,), dtype=torch.float)", "torch.zeros(n, dtype=torch.float32)"),
    ("torch.zeros(n, *shape)", "torch.zeros((n, *shape))"),
    # commuted operands, redundant parentheses, quotes, whole floats
    ("self.pos = (1 + pos) % self.size", "self.pos = (pos + 1) % self.size"),
    ("y = r + (1 - d.float()) * g * q", "y = r + g * q * (1.0 - d.float())"),
    ("max(b * a, m)", "max(m, a * b)"),
    ("a == b", "b == a"),
    ("if t < x:", "if x > t:"),
    ("f('a')", 'f("a")'),
    ("x.div_(255)", "x.div_(255.0)"),
    # annotations
    ("loss: Optional[float]", "loss: float | None"),
    ("loss: None | float", "loss: float | None"),
    # the return keyword left out
    ("TABLE[index]", "return TABLE[index]"),
    # code_rewrites.py: spellings of the same torch code
    ("range(0, n + 1)", "range(n + 1)"),
    ("x.to(torch.float32) / 255", "x.float() / 255"),
    ("x.to(dtype=torch.float)", "x.float()"),
    ("q.amax(dim=1)", "q.max(dim=1).values"),
    ("q.max(1)[0]", "q.amax(1)"),
    ("q.max(dim=1, keepdim=False).values", "q.amax(dim=1)"),
    ("(~done).float()", "1.0 - done.float()"),
    ("p.requires_grad = False", "p.requires_grad_(False)"),
    ("if r > d:", "if float(r) > d:"),
    ("LazyLinear(512)", "nn.LazyLinear(512)"),
    ("t = int(p / 100 * n)", "t = int(n * p / 100)"),
    ("torch.zeros(size=(n, *s), dtype=d)", "torch.zeros((n, *s), dtype=d)"),
]

DIFFERENT = [
    ("nn.Conv2d(input_size, 32, 4, 8)", "nn.Conv2d(input_size, 32, kernel_size=8, stride=4)"),
    ("nn.Conv2d(input_size, 32, 8)", "nn.Conv2d(input_size, 32, kernel_size=8, stride=4)"),
    ("rng.choice(n, k)", "rng.choice(n, size=k, replace=False)"),
    ("x.max(0).values", "x.max(dim=1).values"),
    ("x.max(1, True).values", "x.max(dim=1).values"),
    ("gather(1, a)", "gather(dim=1, index=a.unsqueeze(1))"),
    ("torch.zeros(n, dtype=torch.float16)", "torch.zeros(n, dtype=torch.float32)"),
    ("torch.zeros((*shape, n))", "torch.zeros((n, *shape))"),  # a transposed shape
    ("self.pos = pos + 1 % self.size", "self.pos = (pos + 1) % self.size"),
    ("y = r - g * q * (1.0 - d.float())", "y = r + g * q * (1.0 - d.float())"),
    ("y = r + g * q * (1.0 - d)", "y = r + g * q * (1.0 - d.float())"),
    ("min(m, a * b)", "max(m, a * b)"),
    ("a - b", "b - a"),
    ("'a' + s", "s + 'a'"),  # strings concatenate in order
    ("if x >= t:", "if x > t:"),
    ("q.max(1)[0]", "q.max(1)[0].detach()"),
    ("loss: float", "loss: float | None"),
    ("return TABLE[index]", "TABLE[index]"),  # a return the code does not have
    ("x = TABLE[index]", "return TABLE[index]"),
    # the traps next to each rewrite
    ("range(1, n + 1)", "range(n + 1)"),
    ("x.to(torch.float16)", "x.float()"),
    ("q.amax(dim=0)", "q.max(dim=1).values"),
    ("q.max(1)[1]", "q.amax(1)"),
    ("q.max(dim=1).indices", "q.amax(dim=1)"),
    ("q.max(dim=1, keepdim=True).values", "q.amax(dim=1)"),
    ("~done", "1.0 - done.float()"),
    ("done.float()", "1.0 - done.float()"),
    ("p.requires_grad = True", "p.requires_grad_(False)"),
    ("if int(r) > d:", "if float(r) > d:"),
    ("LazyLinear(3136)", "nn.LazyLinear(512)"),
    ("nn.LazyLinear(512)", "nn.Linear(3136, 512)"),
    ("t = int(p / n * 100)", "t = int(n * p / 100)"),
    ("t = int(n // 100 * p)", "t = int(n * p / 100)"),
    ("x.float() / 255", "x.float().div_(255)"),
    ("f(a, b[0], b[1], b[2])", "f(a, *b)"),
]


@pytest.mark.parametrize(("given", "expected"), SAME)
def test_the_same_code_written_another_way_is_the_same(given, expected):
    assert same_code(given, expected) is True


@pytest.mark.parametrize(("given", "expected"), DIFFERENT)
def test_a_different_operator_operand_constant_dim_or_shape_stays_different(given, expected):
    assert same_code(given, expected) is False


def test_what_does_not_parse_falls_back_to_the_text():
    assert canonical("with replace=False") is None
    assert same_code("x.max(dim=1", "x.max(dim=1)") is None
    # the grader still compares the text: a spelling slip is close, prose around code is read
    assert graders.grade_cloze("replace=False", "with replace=False").verdict == "right"
    assert graders.grade_cloze("epsilon_decay", "epsilon_decy").verdict == "close"


def test_nothing_the_learner_types_is_imported_or_run(tmp_path, monkeypatch):
    marker = tmp_path / "ran"
    module = tmp_path / "h12d_never_imported.py"
    module.write_text(f"open({str(marker)!r}, 'w').close()\n", encoding="utf-8")
    monkeypatch.syspath_prepend(str(tmp_path))
    for typed in ("h12d_never_imported.f(1)", "__import__('h12d_never_imported')",
                  "torch.h12d_never_imported.zeros(1)", "os.system('touch ran')"):
        assert same_code(typed, "torch.zeros(1)") is False
        graders.grade_cloze("torch.zeros(1)", typed)
    assert "h12d_never_imported" not in sys.modules
    assert not marker.exists()


def test_a_private_name_is_never_looked_up():
    # torch._C is a real attribute; a name starting with '_' is compared by its text only
    assert canonical("torch._C") == canonical("torch._C")
    assert same_code("torch._C", "torch.C") is False


OPTIONS = ["Plays a random action, because u is larger than ε",
           "Plays the action with the largest Q-value of the target network",
           "Plays the previous action again",
           "Plays the action with the largest Q-value of the online network"]


def test_the_words_only_one_option_has_name_it():
    assert option_by_meaning("greedy: argmax of the online network", OPTIONS) == 3
    assert option_by_meaning("argmax of the target net", OPTIONS) == 1
    assert option_by_meaning("a random one", OPTIONS) == 0


def test_a_negation_is_no_evidence_and_blocks_the_option_it_rules_out():
    assert words("no squashing").negated == {"squash"}
    assert option_by_meaning("not random", OPTIONS) is None
    assert option_by_meaning("not the target network", OPTIONS) is None
    assert option_by_meaning("the online one, not the target", OPTIONS) == 3


def test_words_every_option_has_name_nothing():
    assert option_by_meaning("it plays an action", OPTIONS) is None
    assert option_by_meaning("the largest Q-value", OPTIONS) is None  # target or online?


def test_numbers_name_an_option_by_value():
    options = ["Divide it by 4", "Keep it the same", "Multiply it by 4", "Multiply it by 16"]
    assert option_by_meaning("4x the learning rate", options) == 2
    assert option_by_meaning("16x", options) == 3
    assert option_by_meaning("4", options) is None  # in two options


def test_a_one_letter_typo_of_a_long_word_is_right_and_more_is_close():
    answers = ["the Bellman equation"]
    assert graders.grade_recall(answers, "the Belman equation").verdict == "right"
    assert graders.grade_recall(answers, "Bellmann equation").verdict == "right"
    assert graders.grade_recall(answers, "the Belmann equasion").verdict == "close"
    # a short word has no typo to spare: 'max' for 'min' is another answer
    assert graders.grade_recall(["max"], "mix").verdict == "wrong"


def test_the_code_around_the_blank_is_the_fragment_in_its_place():
    from palace.review.cloze_grade import code_around

    source = "def act(self, space):\n    return self.map(int(space.sample()))\n"
    around = code_around(source, "space.sample()")
    for typed in ("int(space.sample())", "return self.map(int(space.sample()))",
                  "self.map(int(space.sample()))"):
        assert graders.grade_cloze("space.sample()", typed, around=around).right, typed
    for typed in ("int(space.sample()) + 1", "self.map(space.sample())", "return int(space)"):
        assert graders.grade_cloze("space.sample()", typed, around=around).verdict == "wrong"
    # whole tokens only: 'max(dim=1)' is not inside 'argmax(dim=1)'
    assert code_around("a = q.argmax(dim=1)\n", "max(dim=1)") == ()
