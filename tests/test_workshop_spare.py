"""The warm spare: a child that has imported torch and trained a few steps of the project's own
code, waiting for ONE check. It is replaced when killed, keeps the limits of a fresh child, runs
none of the learner's code in this process, and leaves nothing behind when the app exits."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from process_support import alive, wait_until

from palace.workshop import runner
from palace.workshop.files import ensure_file, write_file
from palace.workshop.model import find_exercise
from palace.workshop.source import STANDARD_IMPORTS, reference_code

pytestmark = pytest.mark.slow
READY = 600.0  # seconds a spare may take to import torch on a busy 2-core machine


def ready_spare() -> int:
    runner.warm_up()
    assert runner.spare_ready(READY), "the spare did not get ready"
    pid = runner.spare_pid()
    assert pid is not None
    return pid


def gone(pid: int) -> bool:
    """The process has ended (or is a zombie left to init: it runs nothing)."""
    return not alive(pid)


def learner(exercise_id: str, body: str):
    exercise = find_exercise(exercise_id)
    path = ensure_file(exercise)
    write_file(path, "\n".join(STANDARD_IMPORTS) + "\n\n" + body)
    return exercise, path


def take_and_close_spare() -> None:
    child = runner._take_spare()
    if child is not None:
        child.close()


def test_a_killed_spare_is_replaced_and_the_next_check_runs_in_the_new_one_not_here(tmp_path):
    killed = ready_spare()
    os.killpg(killed, signal.SIGKILL)
    assert wait_until(lambda: runner.spare_pid() not in (None, killed), 30), "no new spare"
    fresh = ready_spare()
    assert fresh != killed and gone(killed)  # reaped: no zombie of ours
    marks = tmp_path / "pids"
    exercise, path = learner("ss-exponential", textwrap.dedent(f'''
        import os
        with open({str(marks)!r}, "a") as f:
            f.write(f"import {{os.getpid()}}\\n")

        def exponential_epsilon(epsilon, epsilon_min, epsilon_decay):
            with open({str(marks)!r}, "a") as f:
                f.write(f"call {{os.getpid()}}\\n")
            return max(epsilon_min, epsilon * epsilon_decay)
    '''))
    report = runner.run_check(exercise, path, keep_warm=True)
    assert report.passed, (report.error, report.failures())
    seen = {line.split()[1] for line in marks.read_text().splitlines()}
    assert seen == {str(fresh)}  # the learner's module and function ran in the spare only
    assert str(os.getpid()) not in seen
    assert not [name for name in sys.modules if name.startswith("workshop_learner")]
    assert gone(fresh)  # used once
    assert runner.spare_pid() not in (None, fresh)  # the next one is on its way
    take_and_close_spare()


def test_an_endless_loop_and_a_huge_allocation_in_a_spare_end_in_the_clear_messages():
    ready_spare()
    exercise, path = learner("ss-exponential", "while True:\n    pass\n")
    report = runner.run_check(exercise, path, timeout=20, keep_warm=True)
    assert report.error == "the check was stopped after 20 s (an endless loop, or far too slow)"
    ready_spare()
    exercise, path = learner("ss-exponential",
                             "def exponential_epsilon(e, m, d):\n    return len(bytearray(64 << 30))\n")
    report = runner.run_check(exercise, path)
    assert not report.passed and report.failures()
    assert all("raised MemoryError" in c["message"] for c in report.failures())


def test_a_spare_draws_what_a_fresh_child_draws():
    """Its few training steps leave the random states as a fresh process has them, so a check
    says the same in a spare and in a fresh child."""
    exercise = find_exercise("pl-sample")
    path = ensure_file(exercise)
    write_file(path, reference_code(exercise))
    cold = runner.run_check(exercise, path, levels=(1,))
    ready_spare()
    warm = runner.run_check(exercise, path, levels=(1,))
    assert cold.passed and warm.passed

    def said(report):
        return [(c["name"], c["ok"], c["message"]) for c in report.cases]
    assert said(warm) == said(cold)


SCRIPT = """
import sys, threading, time
from palace.workshop import runner
from palace.workshop.files import ensure_file, write_file
from palace.workshop.model import find_exercise

exercise = find_exercise("ss-exponential")
path = ensure_file(exercise)
write_file(path, "while True:\\n    pass\\n")
runner.warm_up()
assert runner.spare_ready(600)
spare = runner.spare_pid()
print("spare", spare, flush=True)
threading.Thread(target=runner.run_check, args=(exercise, path)).start()  # not a daemon
time.sleep(2)
runner.warm_up()  # a new spare, importing torch, while the check loops
time.sleep(1)
print("children", " ".join(str(c.process.pid) for c in runner._live), flush=True)
print("folders", " ".join(c.workdir for c in runner._live), flush=True)
"""


def test_nothing_is_left_running_when_the_process_exits_mid_check(tmp_path):
    """A check looping in a (non-daemon) thread and a spare still importing: the exit kills
    both at once (not at the check's time limit) and removes their temp folders."""
    started = time.monotonic()
    done = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                          timeout=900, env={**os.environ, "PALACE_HOME": str(tmp_path)})
    assert done.returncode == 0, done.stderr[-2000:]
    lines = dict(line.split(" ", 1) for line in done.stdout.splitlines() if " " in line)
    pids = [int(p) for p in lines["children"].split()]
    assert len(pids) == 2 and int(lines["spare"]) in pids  # the spare runs the check, a new one waits
    assert time.monotonic() - started < 600
    assert wait_until(lambda: all(gone(p) for p in pids), 10), [p for p in pids if not gone(p)]
    assert not any(Path(folder).exists() for folder in lines["folders"].split())


def test_a_spare_whose_parent_is_killed_exits_by_itself(tmp_path):
    script = ("from palace.workshop import runner\nimport time\nrunner.warm_up()\n"
              "assert runner.spare_ready(600)\nprint(runner.spare_pid(), flush=True)\n"
              "print(runner._spare[0].workdir, flush=True)\ntime.sleep(600)\n")
    parent = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True,
                              env={**os.environ, "PALACE_HOME": str(tmp_path)})
    try:
        assert parent.stdout is not None
        spare = int(parent.stdout.readline())
        folder = Path(parent.stdout.readline().strip())
        assert not gone(spare) and folder.is_dir()
        parent.kill()  # no exit hook runs
        parent.wait()
        assert wait_until(lambda: gone(spare), 30)
        assert not folder.exists()  # the spare removed its own temp folder
    finally:
        parent.kill()
        parent.wait()
