"""Starting files and references are made from the live dqn source, so they cannot drift."""

from __future__ import annotations

import ast
import dataclasses
import inspect
import shutil
import textwrap

import pytest

from dqn.agent import AgentDQN
from palace.content import content_root, load_palace
from palace.workshop.model import Bug, find_exercise, load_exercises
from palace.workshop.source import (
    SourceDrift,
    check_source,
    function_source,
    reference_code,
    start_code,
)
from palace.workshop.validate import check_workshop


def test_the_reference_is_the_live_function_itself():
    exercise = find_exercise("st-bellman")
    live = textwrap.dedent(inspect.getsource(AgentDQN._sample_targets))
    assert reference_code(exercise).endswith(live)


@pytest.mark.parametrize("exercise", [e for e in load_exercises() if e.kind == "build"], ids=lambda e: e.id)
def test_a_build_keeps_signature_and_docstring_and_drops_the_body(exercise):
    text = start_code(exercise)
    tree = ast.parse(text)
    fn = next(n for n in tree.body if isinstance(n, ast.FunctionDef))
    assert fn.name == exercise.name
    real = next(n for n in ast.parse(reference_code(exercise)).body if isinstance(n, ast.FunctionDef))
    assert ast.dump(fn.args) == ast.dump(real.args)
    assert ast.get_docstring(fn) == ast.get_docstring(real)
    assert isinstance(fn.body[-1], ast.Raise) and len(fn.body) == 2 - (ast.get_docstring(fn) is None)
    for line in exercise.formula.splitlines():
        assert f"# {line}".rstrip() in text


@pytest.mark.parametrize("exercise", [e for e in load_exercises() if e.kind == "repair"], ids=lambda e: e.id)
def test_a_repair_differs_from_the_reference_only_by_its_bug(exercise):
    live = function_source(exercise)
    assert live.count(exercise.bug.find) == 1
    start_body = start_code(exercise).split('"""', 2)[2]
    reference_body = reference_code(exercise).split('"""', 2)[2]
    assert reference_body.endswith(live)
    assert start_body == reference_body.replace(exercise.bug.find, exercise.bug.replace)
    assert start_body != reference_body


def test_a_bug_whose_text_left_the_code_is_drift():
    exercise = dataclasses.replace(find_exercise("st-done-missing"),
                                   bug=Bug("y = r + gamma * no_such_line", "y = r", "w"))
    with pytest.raises(SourceDrift, match="occurs 0 times in the live source"):
        start_code(exercise)
    assert any("occurs 0 times" in p for p in check_source(exercise))


def test_palace_check_names_the_exercise_whose_code_drifted(tmp_path):
    root = tmp_path / "content"
    shutil.copytree(content_root(), root)
    path = root / "workshop" / "stone.toml"
    text = path.read_text(encoding="utf-8")
    old = 'find = "y = rewards + self.config.gamma * next_q * (1.0 - done.float())"'
    assert old in text
    path.write_text(text.replace(old, 'find = "y = rewards + gamma_that_is_gone"'), encoding="utf-8")
    issues = []
    check_workshop(root, load_palace(root), issues, run_levels=False)
    lines = [str(i) for i in issues]
    assert len(lines) == 1, lines
    assert "stone.toml:" in lines[0] and "exercise st-done-missing" in lines[0] and "occurs 0 times" in lines[0]


def test_palace_check_refuses_a_card_of_another_room(tmp_path):
    root = tmp_path / "content"
    shutil.copytree(content_root(), root)
    path = root / "workshop" / "stone.toml"
    text = path.read_text(encoding="utf-8")
    path.write_text(text.replace('card = "stone.tea-done"', 'card = "plumb-line.kaa"'), encoding="utf-8")
    issues = []
    check_workshop(root, load_palace(root), issues, run_levels=False)
    assert any("card 'plumb-line.kaa' is in room 'plumb-line', not 'stone'" in str(i) for i in issues)


def test_a_foreign_content_folder_gets_static_checks_and_none_of_its_code_runs(tmp_path):
    root = tmp_path / "content"
    shutil.copytree(content_root(), root)
    marker = tmp_path / "ran"
    path = root / "workshop" / "stone.toml"
    text = path.read_text(encoding="utf-8")
    old = 'replace = "y = rewards + self.config.gamma * next_q"'
    assert old in text
    evil = f'replace = "y = rewards; open({str(marker)!r}, \\"w\\")"'
    path.write_text(text.replace(old, evil), encoding="utf-8")
    issues = []
    assert check_workshop(root, load_palace(root), issues) == len(load_exercises())
    assert issues == []
    assert not marker.exists()
