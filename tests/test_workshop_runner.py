"""The learner's file runs in a child process with limits: a loop, a crash, a huge allocation or
a syntax error ends that check with one clear message, and this process goes on."""

from __future__ import annotations

import os
import time

import pytest

from palace.workshop.files import ensure_file, exercise_path, write_file
from palace.workshop.model import find_exercise
from palace.workshop.runner import run_check
from palace.workshop.source import STANDARD_IMPORTS, reference_code

pytestmark = pytest.mark.slow


def learner(exercise_id: str, body: str):
    exercise = find_exercise(exercise_id)
    path = ensure_file(exercise)
    write_file(path, "\n".join(STANDARD_IMPORTS) + "\n\n" + body)
    return exercise, path


def test_the_reference_passes_level_1_in_the_child_and_every_case_is_streamed():
    exercise = find_exercise("ss-exponential")
    path = ensure_file(exercise)
    write_file(path, reference_code(exercise))
    events = []
    report = run_check(exercise, path, on_event=events.append)
    assert report.passed and report.error is None
    assert [e["type"] for e in events][0] == "level" and events[-1]["type"] == "done"
    assert len(report.cases) == sum(e["type"] == "case" for e in events) >= 5


def test_the_starting_file_fails_and_names_its_first_failing_case():
    exercise = find_exercise("dt-padding-reward")
    report = run_check(exercise, ensure_file(exercise))
    assert not report.passed and report.error is None
    first = report.failures()[0]
    assert "expected 1, got 4" in first["message"]


def test_an_endless_loop_is_stopped_at_the_time_limit():
    exercise, path = learner("ss-exponential", "while True:\n    pass\n")
    started = time.perf_counter()
    report = run_check(exercise, path, timeout=30)
    assert time.perf_counter() - started < 60
    assert not report.passed
    assert report.error == "the check was stopped after 30 s (an endless loop, or far too slow)"


def test_a_huge_allocation_ends_in_a_clear_message_and_a_crash_in_its_exit_code():
    exercise, path = learner("ss-exponential",
                             "def exponential_epsilon(e, m, d):\n    return len(bytearray(64 << 30))\n")
    report = run_check(exercise, path)
    assert not report.passed
    assert all("raised MemoryError" in c["message"] for c in report.failures())
    exercise, path = learner("ss-linear", "def linear_epsilon(s, a, b, d):\n    os._exit(3)\n"
                             "import os\n")
    report = run_check(exercise, path)
    assert report.error is not None and report.error.startswith("the check stopped early (exit 3)")


def test_a_syntax_error_and_a_missing_function_are_one_line_each():
    exercise, path = learner("ss-exponential", "def exponential_epsilon(e, m, d)\n    return e\n")
    report = run_check(exercise, path)
    assert report.error is not None and report.error.startswith("ss-exponential.py:")
    assert "syntax error" in report.error
    exercise, path = learner("ss-exponential", "def another_name():\n    return 1\n")
    report = run_check(exercise, path)
    assert report.error == "ss-exponential.py defines no function 'exponential_epsilon'"


def test_the_child_does_not_see_the_palace_data_folder_and_its_prints_do_not_confuse_the_runner(palace_home):
    exercise, path = learner("ss-exponential", '''
def exponential_epsilon(epsilon, epsilon_min, epsilon_decay):
    import os
    print('{"type": "done"}')  # the learner prints: not a protocol line of the child
    print("hello")
    with open(os.path.join(os.environ.get("PALACE_HOME", "."), "written-by-learner"), "w") as f:
        f.write("x")
    return max(epsilon_min, epsilon * epsilon_decay)
''')
    report = run_check(exercise, path)
    assert report.passed, report.failures()
    assert not (palace_home / "written-by-learner").exists()
    assert exercise_path(exercise).parent == palace_home / "exercises"
    assert os.path.exists(path)


def test_a_warm_spare_takes_the_next_check_and_a_new_one_is_started_after(palace_home):
    from palace.workshop import runner

    exercise = find_exercise("ss-exponential")
    path = ensure_file(exercise)
    write_file(path, reference_code(exercise))
    runner.warm_up()
    spare = runner._spare[0]
    report = run_check(exercise, path, keep_warm=True)
    assert report.passed
    assert spare.process.poll() is not None  # it ran this check
    assert runner._spare and runner._spare[0] is not spare  # the next one waits
    runner._take_spare().close()
