"""The Workshop's check server (palace/workshop/server.py, client.py): a one-shot `palace
workshop check` asks it when it runs, and starts it when it does not. Real processes, a real
AF_UNIX socket, a real spare child; every test has its own PALACE_HOME and TMPDIR, and the
`servers` fixture ends every server a test started, even when the test fails."""

from __future__ import annotations

import json
import os
import signal
import socket
import stat
import subprocess
import sys
from pathlib import Path

import pytest
from process_support import alive, wait_until

from palace.cli import main
from palace.workshop import client

START = 180.0  # seconds a server may take to start on a busy 2-core machine
READY = 600.0  # seconds its spare may take to import torch and train its few steps there


def is_server(pid: int) -> bool:
    try:
        return b"palace.workshop.server" in Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return False


class Servers:
    """Starts servers and remembers every pid it saw, to end them all after the test."""

    def __init__(self, folder: Path, tmp: Path) -> None:
        self.folder, self.tmp = folder, tmp
        self.seen: set[int] = set()

    def start(self, idle: float = 120, check_timeout: float | None = None,
              **env_extra: str) -> subprocess.Popen:
        from palace.workshop.runner import _project_root

        args = [sys.executable, "-m", "palace.workshop.server", "--idle", str(idle)]
        if check_timeout is not None:
            args += ["--check-timeout", str(check_timeout)]
        env = dict(os.environ, PALACE_HOME=str(self.folder.parent), PYTHONPATH=_project_root(),
                   **env_extra)
        with open(self.folder / client.LOG, "ab") as log:
            process = subprocess.Popen(args, cwd=self.folder, env=env, stdin=subprocess.DEVNULL,
                                       stdout=log, stderr=log, start_new_session=True)
        self.seen.add(process.pid)
        return process

    def status(self, seconds: float = START, until=lambda s: True) -> dict:
        found: list[dict] = []

        def answered() -> bool:
            try:
                status = client.status(self.folder)
            except (OSError, client.Refused):
                return False
            if status is not None:
                self.seen.update(p for p in (status["pid"], status["spare"]) if p)
                if until(status):
                    found[:] = [status]
                    return True
            return False
        assert wait_until(answered, seconds), f"no such status in {seconds:.0f} s: {self.log()}"
        return found[0]

    def log(self) -> str:
        try:
            return (self.folder / client.LOG).read_text(encoding="utf-8")[-2000:]
        except OSError:
            return ""

    def leftovers(self) -> list[str]:
        return sorted(p.name for p in self.tmp.glob("palace-workshop-*"))

    def end_all(self) -> None:
        try:
            self.seen.add(int((self.folder / client.LOCK).read_text().strip() or 0))
        except (OSError, ValueError):
            pass
        for pid in self.seen:
            if pid and alive(pid) and is_server(pid):
                os.kill(pid, signal.SIGTERM)
        for pid in self.seen:
            if pid and not wait_until(lambda p=pid: not alive(p), 60) and is_server(pid):
                os.killpg(pid, signal.SIGKILL)  # (its spare, a session of its own, ends itself)


@pytest.fixture
def servers(palace_home, tmp_path, monkeypatch):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setenv("TMPDIR", str(tmp))  # the servers' and their children's temp folders
    monkeypatch.setenv(client.ENV_IDLE, "120")
    # Other files of this checkout may be edited while a test runs; the test of freshness
    # sends a fingerprint of its own, and test_the_fingerprint_* checks the real one.
    monkeypatch.setenv(client.ENV_FINGERPRINT, f"test {tmp}")
    tracker = Servers(client.server_dir(), tmp)
    yield tracker
    tracker.end_all()


def raw(folder: Path, data: bytes) -> list[dict]:
    """Send raw bytes as a request; every JSON line the server answers, until it hangs up."""
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as sock:
        sock.settimeout(60)
        sock.connect(str(folder / client.SOCKET))
        sock.sendall(data)
        try:
            sock.shutdown(socket.SHUT_WR)
        except OSError:
            pass
        received = b""
        while chunk := sock.recv(65536):
            received += chunk
    return [json.loads(line) for line in received.decode().splitlines()]


def cli(*argv: str, idle: str = "120") -> subprocess.CompletedProcess:
    env = dict(os.environ, **{client.ENV_IDLE: idle})
    return subprocess.run([sys.executable, "-m", "palace", "workshop", *argv], env=env,
                          capture_output=True, text=True, timeout=1500)


# ---------------------------------------------------------------- fast: no check runs


def test_a_malformed_request_gets_one_error_line_and_the_server_keeps_serving(servers):
    servers.start()
    first = servers.status()
    good = {"v": 1, "op": "check", "exercise": "ss-linear", "levels": None, "fingerprint": "x"}
    bad = [b"not json\n", b"[1, 2]\n", b"\xff\xfe\n", b"{}\n", b'{"v": 1, "op": "rm -rf"}\n',
           json.dumps({**good, "v": 2}).encode() + b"\n",
           json.dumps({**good, "file": "/etc/passwd"}).encode() + b"\n",  # no path over the socket
           json.dumps({**good, "exercise": "../../etc/passwd"}).encode() + b"\n",
           json.dumps({**good, "exercise": "no-such"}).encode() + b"\n",
           json.dumps({**good, "levels": [3]}).encode() + b"\n",
           json.dumps({**good, "levels": ["1"]}).encode() + b"\n",
           json.dumps({**good, "levels": [True]}).encode() + b"\n",
           json.dumps({**good, "fingerprint": None}).encode() + b"\n",
           b"x" * 5000 + b"\n", b""]
    for data in bad:
        replies = raw(servers.folder, data)
        assert len(replies) == 1 and replies[0]["kind"] == "refused", (data[:60], replies)
        assert "Traceback" not in replies[0]["message"]
    again = servers.status()
    assert again["pid"] == first["pid"] and alive(first["pid"])
    assert "Traceback" not in servers.log()
    # The server itself never loads torch (its spare child does).
    assert "libtorch" not in Path(f"/proc/{first['pid']}/maps").read_text()


def test_a_server_running_other_code_exits_and_a_new_one_takes_its_place(servers):
    client.start_server(servers.folder, 120)
    old = servers.status()
    request = {"v": 1, "op": "check", "exercise": "ss-linear", "levels": None,
               "fingerprint": "0" * 64}
    assert [r["kind"] for r in raw(servers.folder, json.dumps(request).encode() + b"\n")] == ["stale"]
    assert wait_until(lambda: not alive(old["pid"]), START), servers.log()
    assert not (servers.folder / client.SOCKET).exists()
    assert wait_until(lambda: not alive(old["spare"]), 30)
    client.start_server(servers.folder, 120)
    new = servers.status()
    assert new["pid"] != old["pid"]


def test_the_fingerprint_follows_the_code_a_check_runs(monkeypatch):
    monkeypatch.delenv(client.ENV_FINGERPRINT, raising=False)
    from palace.workshop.model import workshop_root

    before = client.fingerprint()
    assert client.fingerprint() == before
    path = sorted(workshop_root().glob("*.toml"))[0]
    info = os.stat(path)
    try:
        os.utime(path, ns=(info.st_atime_ns, info.st_mtime_ns + 1_000_000_000))
        assert client.fingerprint() != before
    finally:
        os.utime(path, ns=(info.st_atime_ns, info.st_mtime_ns))
    monkeypatch.setenv(client.ENV_FINGERPRINT, "x")
    assert client.fingerprint() != before


def test_a_dead_servers_socket_is_removed_and_replaced(servers):
    path = servers.folder / client.SOCKET
    dead = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    dead.bind(str(path))
    dead.close()  # the file stays; nobody listens: ECONNREFUSED
    assert client.connect(servers.folder) is None and not path.exists()
    dead = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    dead.bind(str(path))
    dead.close()
    servers.start()
    assert servers.status()["pid"]
    assert stat.S_ISSOCK(os.lstat(path).st_mode)


def test_something_else_where_the_socket_should_be_is_left_alone(servers, capsys):
    path = servers.folder / client.SOCKET
    path.write_text("keep me", encoding="utf-8")
    with pytest.raises(client.Refused, match="not a socket of yours"):
        client.connect(servers.folder)
    plan = client.Plan()
    err = capsys.readouterr().err
    assert plan.folder is None and plan.sock is None  # no server is started either
    assert err.count("\n") == 1 and "not a socket of yours; move it away; checking without the check server" in err
    assert path.read_text(encoding="utf-8") == "keep me"


@pytest.mark.parametrize("unsafe", ["symlink", "world-writable", "group-writable", "a file"])
def test_an_unsafe_folder_is_refused_in_one_line(unsafe, palace_home, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv(client.ENV_IDLE, "120")
    folder = palace_home / client.FOLDER
    if unsafe == "symlink":
        (tmp_path / "elsewhere").mkdir(mode=0o700)
        os.symlink(tmp_path / "elsewhere", folder)
    elif unsafe == "a file":
        folder.write_text("", encoding="utf-8")
    else:
        folder.mkdir(mode=0o700)
        os.chmod(folder, 0o777 if unsafe == "world-writable" else 0o770)
    with pytest.raises(client.Refused):
        client.server_dir()
    plan = client.Plan()
    err = capsys.readouterr().err
    assert plan.folder is None and plan.sock is None
    assert err.count("\n") == 1 and err.endswith("; checking without the check server\n")
    assert {"symlink": "symbolic link", "a file": "not a folder"}.get(unsafe, "writable by others") in err
    if unsafe == "symlink":
        assert os.listdir(tmp_path / "elsewhere") == []  # nothing made through the link


def test_the_folder_is_made_private(palace_home):
    folder = client.server_dir()
    assert stat.S_IMODE(os.lstat(folder).st_mode) == 0o700


@pytest.mark.slow  # waits out its 10 s idle timeout (the SIGTERM and vanished-home exits stay fast)
def test_the_idle_timeout_ends_the_server_and_leaves_no_process_or_temp_folder(servers):
    servers.start(idle=10)
    status = servers.status(until=lambda s: s["spare"] is not None)
    assert servers.leftovers()  # the spare's temp folder, while it runs
    assert wait_until(lambda: not alive(status["pid"]), START), servers.log()
    assert wait_until(lambda: not alive(status["spare"]), 30)
    assert servers.leftovers() == []
    assert not (servers.folder / client.SOCKET).exists()
    assert "exits (idle for 10 s)" in servers.log()


def test_stop_server_stops_it_and_says_so(servers, capsys):
    servers.start()
    pid = servers.status()["pid"]
    assert main(["workshop", "stop-server"]) == 0
    assert capsys.readouterr().out == f"stopped the Workshop check server (pid {pid})\n"
    assert wait_until(lambda: not alive(pid), 30) and not client.server_alive(servers.folder)
    assert wait_until(lambda: servers.leftovers() == [], 30)
    assert main(["exercise", "stop-server"]) == 0
    assert capsys.readouterr().out == "no Workshop check server is running\n"


def test_sigterm_ends_it_and_a_vanished_palace_home_ends_it(servers, palace_home):
    servers.start()
    pid = servers.status(until=lambda s: s["spare"] is not None)["pid"]
    os.kill(pid, signal.SIGTERM)
    assert wait_until(lambda: not alive(pid), START) and "exits (signal SIGTERM)" in servers.log()
    servers.start()
    status = servers.status(until=lambda s: s["spare"] is not None)
    moved = palace_home.with_name(palace_home.name + "-moved")
    palace_home.rename(moved)
    assert wait_until(lambda: not alive(status["pid"]), START)
    assert wait_until(lambda: not alive(status["spare"]), 30)
    assert "exits (its PALACE_HOME is gone)" in (moved / client.FOLDER / client.LOG).read_text()
    assert wait_until(lambda: servers.leftovers() == [], 30)


@pytest.mark.parametrize("value, words", [("soon", "expected whole seconds"),
                                          ("-5", "expected 0 to 86400 seconds")])
def test_a_bad_idle_setting_is_one_line_and_exit_2(value, words, monkeypatch, capsys, palace_home):
    monkeypatch.setenv(client.ENV_IDLE, value)
    assert main(["workshop", "check", "ss-linear"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err and client.ENV_IDLE in err
    assert not (palace_home / client.FOLDER).exists()


# ---------------------------------------------------------------- slow: real checks


@pytest.mark.slow
def test_the_next_check_is_served_by_the_server_with_the_same_report(servers, palace_home):
    from palace.workshop.files import ensure_file, write_file
    from palace.workshop.model import find_exercise
    from palace.workshop.progress import load_progress
    from palace.workshop.source import reference_code

    exercise = find_exercise("ss-linear")  # levels 1 and 2: the probes run in the spare's workers
    write_file(ensure_file(exercise), reference_code(exercise))
    assert client.status(servers.folder) is None
    cold = cli("check", exercise.id)
    assert cold.returncode == 0, cold.stdout + cold.stderr
    status = servers.status(READY, until=lambda s: s["ready"])  # the cold check started it
    served = cli("check", exercise.id)
    assert served.returncode == 0, served.stdout + served.stderr
    after = servers.status()
    assert after["pid"] == status["pid"] and after["spare"] != status["spare"]  # its spare ran it

    def report(out: str) -> list[str]:
        import re

        return [re.sub(r"\(\d+\.\d s\)", "(_ s)", line) for line in out.splitlines()
                if not line.startswith("time: ")]
    assert report(served.stdout) == report(cold.stdout)
    assert "level 2: " in served.stdout and served.stderr == cold.stderr == ""
    assert load_progress()[exercise.id]["attempts"] == 2  # the CLI records it, as before


@pytest.mark.slow
def test_a_one_shot_check_replaces_a_server_that_runs_other_code(servers):
    servers.start(**{client.ENV_FINGERPRINT: "older code"})
    old = servers.status()
    done = cli("check", "ss-exponential", "--level", "1")  # its fingerprint: the fixture's
    assert done.returncode == 1 and "NotImplementedError" in done.stdout
    assert "a fresh process" in done.stdout and done.stderr == ""  # checked by itself
    assert wait_until(lambda: not alive(old["pid"]), START)
    new = servers.status()  # the one the command started in its place
    assert new["pid"] != old["pid"]
    assert "exits (a client runs other code)" in servers.log()


@pytest.mark.slow
def test_an_endless_loop_ends_with_its_message_and_the_server_stays_up(servers):
    from palace.workshop.files import ensure_file, write_file
    from palace.workshop.model import find_exercise
    from palace.workshop.source import STANDARD_IMPORTS

    exercise = find_exercise("ss-exponential")
    write_file(ensure_file(exercise), "\n".join(STANDARD_IMPORTS) + "\n\n"
               "def exponential_epsilon(epsilon, epsilon_min, epsilon_decay):\n"
               "    while True:\n        pass\n")
    servers.start(check_timeout=20)
    first = servers.status(READY, until=lambda s: s["ready"])
    done = cli("check", exercise.id)
    assert done.returncode == 1
    assert "the check was stopped after 20 s (an endless loop, or far too slow)" in done.stdout
    assert done.stderr == ""
    again = servers.status(READY, until=lambda s: s["ready"] and s["spare"] != first["spare"])
    assert again["pid"] == first["pid"]
    assert not alive(first["spare"])  # the looping child was killed with its process group
    os.kill(first["pid"], signal.SIGTERM)
    assert wait_until(lambda: not alive(first["pid"]), START)
    assert wait_until(lambda: not alive(again["spare"]), 30)
    assert wait_until(lambda: servers.leftovers() == [], 30)


@pytest.mark.slow
def test_an_unsafe_folder_still_checks_without_the_server(palace_home, tmp_path, monkeypatch):
    folder = palace_home / client.FOLDER
    folder.mkdir(mode=0o700)
    os.chmod(folder, 0o777)
    done = cli("check", "ss-exponential", "--level", "1")
    assert done.returncode == 1 and "level 1: behaviour" in done.stdout
    assert "NotImplementedError" in done.stdout
    assert done.stderr.count("\n") == 1 and "writable by others (mode 777)" in done.stderr
    assert os.listdir(folder) == []  # no server was started there
