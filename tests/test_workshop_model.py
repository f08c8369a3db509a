"""The Workshop's exercises as data: the shipped ones load and fit the palace; bad ones are refused."""

from __future__ import annotations

import pytest

from palace.content import content_root, load_palace
from palace.errors import PalaceError
from palace.workshop.model import find_exercise, load_exercises, parse_workshop

GOOD = '''
[[exercises]]
id = "x-one"
room = "stone"
card = "stone.tea-done"
function = "dqn.agent:AgentDQN._sample_targets"
kind = "repair"
title = "t"
task = "do it"
hints = ["one"]
levels = [1]

  [exercises.bug]
  what = "w"
  find = "a"
  replace = "b"
'''


def parse(tmp_path, text):
    (tmp_path / "room.toml").write_text(text, encoding="utf-8")
    issues = []
    exercises = parse_workshop(tmp_path, issues)
    return exercises, [str(i) for i in issues]


def test_the_shipped_exercises_cover_every_room_three_times_and_name_real_cards():
    exercises = load_exercises()
    palace = load_palace()
    assert len(exercises) >= 18
    for room in palace.rooms:
        assert sum(e.room == room.id for e in exercises) >= 3, room.id
    for exercise in exercises:
        assert palace.card(exercise.card).room_id == exercise.room
        assert exercise.function.split(".")[0] in ("dqn", "palace")
    assert {e.kind for e in exercises} == {"build", "repair"}
    numbers = [palace.room(e.room).number for e in exercises]
    assert numbers == sorted(numbers), "listed along the route, room 1 first"


def test_an_exercise_is_found_by_id_or_by_its_number_and_an_unknown_one_is_one_line():
    exercises = load_exercises()
    assert find_exercise(exercises[0].id) is exercises[0]
    assert find_exercise("2") is exercises[1]
    with pytest.raises(PalaceError, match="no exercise 'done-mis'.*st-done-missing"):
        find_exercise("done-mis")


def test_a_good_table_loads(tmp_path):
    exercises, issues = parse(tmp_path, GOOD)
    assert issues == []
    assert exercises[0].bug.find == "a" and exercises[0].name == "_sample_targets"


@pytest.mark.parametrize("change, message", [
    (('kind = "repair"', 'kind = "fix"'), "room.toml:7: kind 'fix' is not one of build, repair"),
    (('function = "dqn.agent:AgentDQN._sample_targets"', 'function = "os:system"'),
     "room.toml:6: function 'os:system': content may only name code in the project's own packages"),
    (('levels = [1]', 'levels = [2, 7]'), "room.toml:11: levels: a list of distinct levels"),
    (('hints = ["one"]', 'hints = []'), "room.toml:10: hints: give at least one hint"),
    (('title = "t"', 'titel = "t"'), "room.toml:8: unknown key 'titel'"),
    (('  find = "a"', '  find = "b"'), "room.toml:13: bug: replace is the same as find"),
    (('levels = [1]', 'levels = [1]\nimports = ["import os"]'), "room.toml:12: imports: 'import os'"),
    (('id = "x-one"', 'id = "X One"'), "room.toml:3: id 'X One': use lower-case"),
])
def test_a_bad_table_is_refused_naming_file_line_and_what(tmp_path, change, message):
    old, new = change
    assert old in GOOD
    exercises, issues = parse(tmp_path, GOOD.replace(old, new))
    assert exercises == []
    assert any(message in issue for issue in issues), issues


def test_a_repair_without_its_bug_and_a_duplicate_id_are_refused(tmp_path):
    no_bug = GOOD.split("  [exercises.bug]")[0]
    _, issues = parse(tmp_path, no_bug)
    assert any("a repair exercise needs a [exercises.bug] table" in i for i in issues)
    exercises, issues = parse(tmp_path, GOOD + GOOD)
    assert len(exercises) == 1
    assert any("exercise id 'x-one' is also used at" in i for i in issues)


def test_a_toml_syntax_error_is_reported_at_its_line(tmp_path):
    _, issues = parse(tmp_path, GOOD.replace('title = "t"', 'title = "t'))
    assert any("room.toml:8: TOML syntax error" in i for i in issues), issues


def test_the_content_folder_holds_the_workshop():
    assert (content_root() / "workshop").is_dir()
