"""The repair dc-optimizer-both (AgentDQN.__init__ builds its optimizer over both twins): fair to
other right ways of handing the optimizer q_online's tensors, and to no wrong one; its file
imports what the live constructor uses (made from the code, so a new helper there is imported).
"""

from __future__ import annotations

import pytest

from palace.workshop.model import find_exercise
from palace.workshop.source import module_imports, reference_code, start_code
from palace.workshop.validate import run_trusted

EXERCISE = find_exercise("dc-optimizer-both")
LINE = "parameters = self.q_online.parameters()"


@pytest.fixture(autouse=True)
def _threads(one_torch_thread):
    yield


def with_line(new: str) -> str:
    text = reference_code(EXERCISE)
    assert text.count(LINE) == 1
    return text.replace(LINE, new)


def test_the_exercise_is_a_level_1_repair_of_the_twins_card():
    assert EXERCISE.kind == "repair" and EXERCISE.levels == (1,)
    assert EXERCISE.card == "drawing-compass.twins" and EXERCISE.function == "dqn.agent:AgentDQN.__init__"
    start, reference = start_code(EXERCISE), reference_code(EXERCISE)
    assert start.count("q_target.parameters()") == reference.count("q_target.parameters()") + 1
    # Every global the constructor uses is imported by the file itself.
    assert any(line.endswith("import optim") or line.endswith(" as optim") for line in module_imports(EXERCISE))


@pytest.mark.parametrize("right", [
    "parameters = list(self.q_online.parameters())",
    "parameters = [p for p in self.q_online.parameters() if p.requires_grad]",
    "parameters = (p for _, p in self.q_online.named_parameters())",
])
def test_another_right_way_passes(right):
    results = run_trusted(EXERCISE, with_line(right), 1)
    assert all(r.ok for r in results), [(r.name, r.message) for r in results if not r.ok]


@pytest.mark.parametrize("wrong, words", [
    ("parameters = [*self.q_online.parameters(), *self.q_target.parameters()]", "expected 6 items, got 12"),
    ("parameters = self.q_target.parameters()", "q_target."),
    ("parameters = list(self.q_online.parameters())[:-2]", "the tensors it trains"),
])
def test_a_wrong_set_of_tensors_fails_saying_which(wrong, words):
    failed = [r for r in run_trusted(EXERCISE, with_line(wrong), 1) if not r.ok]
    assert failed
    assert any(words in r.name + " " + r.message for r in failed), [(r.name, r.message) for r in failed]
    assert all("\n" not in r.message for r in failed)
