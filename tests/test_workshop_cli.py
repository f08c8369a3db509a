"""`palace workshop`: list, show, hint, diff, reset, solution and check, with progress kept in
the review database; bad input is one line and a non-zero exit."""

from __future__ import annotations

import os

import pytest

from palace.cli import main
from palace.workshop.files import exercise_path, write_file
from palace.workshop.model import find_exercise, load_exercises
from palace.workshop.progress import load_progress, record_check
from palace.workshop.source import reference_code, start_code


@pytest.fixture(autouse=True)
def no_check_server(monkeypatch):
    """These checks run in-process, as before: none starts a check server that would outlive
    the test (tests/test_workshop_server.py tests the server)."""
    monkeypatch.setenv("PALACE_WORKSHOP_SERVER_IDLE", "0")


def run(capsys, *argv):
    code = main(["workshop", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_list_shows_every_exercise_as_new_in_route_order(capsys):
    code, out, _ = run(capsys, "list")
    assert code == 0
    lines = out.splitlines()
    assert lines[1].split()[1] == "dt-grayscale" and " new " in lines[1]
    assert f"0 of {len(load_exercises())} passing" in out


def test_show_writes_the_starting_file_into_the_data_folder_never_the_checkout(capsys, palace_home):
    code, out, _ = run(capsys, "show", "st-done-missing")
    assert code == 0
    path = palace_home / "exercises" / "st-done-missing.py"
    assert f"your file: {path}" in out
    assert path.read_text(encoding="utf-8") == start_code(find_exercise("st-done-missing"))


def test_hints_come_one_at_a_time_and_the_last_one_stays(capsys):
    exercise = find_exercise("ss-exponential")
    outs = [run(capsys, "hint", exercise.id)[1] for _ in range(3)]
    assert outs[0].startswith("hint 1 of 2") and outs[1].startswith("hint 2 of 2")
    assert outs[2] == outs[1]
    assert run(capsys, "hint", exercise.id, "--all")[1].count("hint ") == 2


def test_the_solution_waits_for_a_pass_or_three_failed_checks(capsys, palace_home):
    code, _, err = run(capsys, "solution", "st-sync")
    assert code == 2 and err.count("\n") == 1 and "opens after a pass" in err
    code, _, err = run(capsys, "solution", "st-sync", "--give-up")
    assert code == 2 and "0 failed check(s) so far" in err
    for _ in range(3):
        record_check("st-sync", False, [])
    code, out, _ = run(capsys, "solution", "st-sync", "--give-up")
    assert code == 0 and out == reference_code(find_exercise("st-sync"))


def test_reset_keeps_the_learners_version_and_diff_shows_changes(capsys):
    exercise = find_exercise("ss-linear")
    run(capsys, "show", exercise.id)
    path = exercise_path(exercise)
    write_file(path, path.read_text(encoding="utf-8") + "\n# my try\n")
    code, out, _ = run(capsys, "diff", exercise.id)
    assert code == 0 and "+# my try" in out
    code, out, _ = run(capsys, "reset", exercise.id)
    assert code == 0 and "ss-linear.py.bak" in out
    assert path.read_text(encoding="utf-8") == start_code(exercise)
    assert "# my try" in path.with_name("ss-linear.py.bak").read_text(encoding="utf-8")
    assert run(capsys, "diff", exercise.id)[1].strip() == "your file is the starting file"


def test_a_link_where_the_file_should_be_is_refused(capsys, palace_home, tmp_path):
    target = tmp_path / "elsewhere.py"
    target.write_text("keep me", encoding="utf-8")
    (palace_home / "exercises").mkdir()
    os.symlink(target, palace_home / "exercises" / "ss-linear.py")
    code, _, err = run(capsys, "reset", "ss-linear")
    assert code == 2 and "not a regular file" in err
    assert target.read_text(encoding="utf-8") == "keep me"


def test_a_damaged_old_progress_file_is_named_and_left_alone(capsys, palace_home):
    (palace_home / "exercises").mkdir()
    progress = palace_home / "exercises" / "progress.json"
    progress.write_text("{not json", encoding="utf-8")
    code, _, err = run(capsys, "list")
    assert code == 2 and "progress.json: damaged workshop progress" in err
    assert progress.read_text(encoding="utf-8") == "{not json"


@pytest.mark.parametrize("argv, words", [
    (("show", "no-such"), "no exercise 'no-such'"),
    (("check", "ss-linear", "--level", "3"), "ss-linear has no level 3"),
    (("hint",), "give an exercise id"),
])
def test_bad_input_is_one_line_and_exit_2(capsys, argv, words):
    code, _, err = run(capsys, *argv)
    assert code == 2 and words in err and err.count("\n") == 1


@pytest.mark.slow
def test_check_records_a_failure_then_a_pass_and_opens_the_solution(capsys, palace_home):
    exercise = find_exercise("ss-exponential")
    code, out, _ = run(capsys, "check", exercise.id)
    assert code == 1 and "First failing case" in out and "NotImplementedError" in out
    write_file(exercise_path(exercise), reference_code(exercise))
    code, out, _ = run(capsys, "check", exercise.id)
    assert code == 0 and "passed" in out
    # Where the time went: the child's start-up, then each level it ran.
    timing = next(line for line in out.splitlines() if line.startswith("time: "))
    assert "s to start" in timing and "level 1 " in timing
    entry = load_progress()[exercise.id]
    assert entry["attempts"] == 2 and entry["failures"] == 1 and entry["status"] == "passing"
    assert entry["seconds_to_pass"] >= 0
    assert run(capsys, "list")[1].count("passing") >= 1
    assert run(capsys, "solution", exercise.id)[0] == 0


def test_palace_exercise_is_the_same_command(capsys):
    assert main(["exercise", "list"]) == 0
    assert f"0 of {len(load_exercises())} passing" in capsys.readouterr().out
