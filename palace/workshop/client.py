"""The one-shot `palace workshop check`'s side of the check server (server.py).

A fresh process cannot answer a check in under 5 s: Python, torch and the torch._dynamo that
torch's first optimizer step imports take longer than that before anything is checked. So the
first one-shot check runs the way it always did (a child of its own) and starts a server that
keeps a prepared spare child waiting; the next check asks that server over an AF_UNIX socket.

Everything lives in `PALACE_HOME/workshop/` (mode 0700): `server.sock`, `server.lock` (the
server holds an flock on it for its whole life, so there are never two, and writes its pid in
it), `server.log`. A folder that is a link, not the user's own, or writable by others is
refused (one line; the check runs without the server). The request names an exercise id and
levels only; the server finds the file in its own PALACE_HOME. `$PALACE_WORKSHOP_SERVER_IDLE`
is how long the server waits for the next check (seconds, default 600; 0: no server at all).
"""

from __future__ import annotations

import fcntl
import hashlib
import importlib.util
import json
import os
import socket
import stat
import struct
import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from palace.errors import PalaceError

ENV_IDLE = "PALACE_WORKSHOP_SERVER_IDLE"
ENV_FINGERPRINT = "PALACE_WORKSHOP_FINGERPRINT"  # set: the fingerprint itself (see fingerprint())
DEFAULT_IDLE = 600  # seconds the server waits for the next check
MAX_IDLE = 24 * 3600
FOLDER, SOCKET, LOCK, LOG = "workshop", "server.sock", "server.lock", "server.log"
VERSION = 1  # of the protocol: one JSON request line, JSON lines back
HELLO_TIMEOUT = 60.0  # seconds for the server's first line (a busy machine is slow to schedule it)
LOG_LIMIT = 1 << 20  # bytes: a longer log is emptied when the next server starts
SOCKET_PATH_MAX = 107  # bytes in sockaddr_un.sun_path, less the final NUL
_started: list[subprocess.Popen] = []  # servers this process started (not waited for)


class Refused(Exception):
    """The server's folder or socket is not safe to use: one line, the check runs without it."""


class Stale(Exception):
    """The server runs other code than this command would: it exits, a new one is started."""


def idle_seconds() -> int:
    """$PALACE_WORKSHOP_SERVER_IDLE: whole seconds, 0 for no server; bad values are an error."""
    raw = os.environ.get(ENV_IDLE, "").strip()
    if not raw:
        return DEFAULT_IDLE
    try:
        value = int(raw)
    except ValueError:
        raise PalaceError(f"${ENV_IDLE}={raw!r}: expected whole seconds (0 turns the check "
                          "server off)") from None
    if not 0 <= value <= MAX_IDLE:
        raise PalaceError(f"${ENV_IDLE}={value}: expected 0 to {MAX_IDLE} seconds (0 turns the "
                          "check server off)")
    return value


def home() -> Path:
    from palace import paths

    return Path(os.path.abspath(paths.data_dir()))


def server_dir(create: bool = True) -> Path:
    """PALACE_HOME/workshop, made with mode 0700; Refused if it is not safe to use."""
    folder = home() / FOLDER
    if create:
        try:
            os.mkdir(folder, 0o700)
        except FileExistsError:
            pass
    check_dir(folder)
    if len(os.fsencode(folder / SOCKET)) > SOCKET_PATH_MAX:
        raise Refused(f"{folder / SOCKET}: too long for a socket's name ({SOCKET_PATH_MAX} bytes)")
    return folder


def check_dir(folder: Path) -> None:
    try:
        info = os.lstat(folder)
    except OSError as exc:
        raise Refused(f"{folder}: cannot look at it ({exc.strerror or exc})") from None
    if stat.S_ISLNK(info.st_mode):
        raise Refused(f"{folder}: a symbolic link, not the check server's own folder")
    if not stat.S_ISDIR(info.st_mode):
        raise Refused(f"{folder}: not a folder")
    if info.st_uid != os.getuid():
        raise Refused(f"{folder}: owned by uid {info.st_uid}, not by you (uid {os.getuid()})")
    if info.st_mode & 0o022:
        raise Refused(f"{folder}: writable by others (mode {stat.S_IMODE(info.st_mode):o}); "
                      "`chmod 700` it")


def open_lock(folder: Path) -> int:
    """The lock file's descriptor (a regular file of ours, never through a link)."""
    fd = os.open(folder / LOCK, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o600)
    info = os.fstat(fd)
    if not stat.S_ISREG(info.st_mode) or info.st_uid != os.getuid():
        os.close(fd)
        raise Refused(f"{folder / LOCK}: not a regular file of yours")
    return fd


def server_alive(folder: Path) -> bool:
    """True while a server holds the lock (running, or starting up)."""
    try:
        fd = open_lock(folder)
    except (OSError, Refused):
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(fd)  # (closing drops a lock we took)
    return False


def own_socket(path: Path) -> bool:
    """True when `path` is a socket of ours, False when there is none; Refused otherwise."""
    try:
        info = os.lstat(path)
    except FileNotFoundError:
        return False
    if not stat.S_ISSOCK(info.st_mode) or info.st_uid != os.getuid():
        raise Refused(f"{path}: not a socket of yours; move it away")
    return True


def remove_stale_socket(path: Path) -> bool:
    """Remove `path` if it is a socket of ours (a dead server's); anything else stays."""
    if not own_socket(path):
        return False
    path.unlink()
    return True


def fingerprint() -> str:
    """What a check would run: the palace version, this Python, and the name, mtime and size of
    every .py file of the code a check imports (all of `dqn`, `palace/workshop`, the modules at
    the top of `palace`, and `palace/review/kinds`, which reading the content needs) and every
    file of content/workshop. The rest of `palace` (screens, graders, demos, commands) is left
    out: a check never runs it, and editing it need not replace a server.

    `$PALACE_WORKSHOP_FINGERPRINT`, when set, is taken as the fingerprint instead: for a
    checkout whose other files are being edited while a test of the server runs (the test of
    freshness itself sends a fingerprint of its own)."""
    import palace
    from palace.workshop.model import workshop_root

    fixed = os.environ.get(ENV_FINGERPRINT)
    if fixed:
        return hashlib.sha256(f"fixed\0{fixed}".encode()).hexdigest()
    digest = hashlib.sha256(f"{VERSION}\0{palace.__version__}\0{sys.executable}\n".encode())
    top = Path(palace.__file__).parent
    files = list(top.glob("*.py")) + list((top / "workshop").rglob("*.py"))
    files += list((top / "review" / "kinds").rglob("*.py"))
    spec = importlib.util.find_spec("dqn")  # (without importing it)
    if spec is not None and spec.origin:
        files += Path(spec.origin).parent.rglob("*.py")
    files += [p for p in workshop_root().rglob("*") if p.is_file()]
    for path in sorted(files):
        info = path.stat()
        digest.update(f"{path}\0{info.st_mtime_ns}\0{info.st_size}\n".encode())
    return digest.hexdigest()


def peer_uid(conn: socket.socket) -> int:
    _pid, uid, _gid = struct.unpack("3i", conn.getsockopt(socket.SOL_SOCKET, socket.SO_PEERCRED,
                                                          struct.calcsize("3i")))
    return uid


def connect(folder: Path) -> socket.socket | None:
    """A connection to the running server, or None (none there; a dead one's socket removed)."""
    path = folder / SOCKET
    if not own_socket(path):
        return None
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    sock.settimeout(HELLO_TIMEOUT)
    try:
        sock.connect(str(path))
        if peer_uid(sock) != os.getuid():
            raise Refused(f"{path}: the server there runs as another user")
    except ConnectionRefusedError:  # nobody listens: a server that died
        sock.close()
        if not server_alive(folder):
            remove_stale_socket(path)
        return None
    except OSError:
        sock.close()
        return None
    except Refused:
        sock.close()
        raise
    return sock


def lines(sock: socket.socket) -> Iterator[dict[str, Any]]:
    """The server's JSON lines (a line that is not a JSON object ends the stream)."""
    with sock.makefile("r", encoding="utf-8", newline="\n") as stream:
        for line in stream:
            try:
                message = json.loads(line)
            except json.JSONDecodeError:
                return
            if not isinstance(message, dict):
                return
            yield message


def ask(sock: socket.socket, request: dict[str, Any]) -> Iterator[dict[str, Any]]:
    sock.sendall((json.dumps({"v": VERSION, **request}) + "\n").encode())
    return lines(sock)


def served_check(sock: socket.socket, exercise_id: str, levels: Sequence[int] | None,
                 on_event: Callable[[dict[str, Any]], None] | None = None) -> Any:
    """Run a check on the server: the CheckReport, or None when the server stopped before its
    report (the caller runs it itself). Stale: the server runs other code and is exiting."""
    from palace.workshop.runner import TIME_LIMITS, CheckReport

    replies = ask(sock, {"op": "check", "exercise": exercise_id,
                         "levels": None if levels is None else list(levels),
                         "fingerprint": fingerprint()})
    try:
        for message in replies:
            kind = message.get("kind")
            if kind == "stale":
                raise Stale(str(message.get("message", "")))
            if kind == "refused":
                print(f"palace: the check server refused the check: {message.get('message')}; "
                      "checking without it", file=sys.stderr, flush=True)
                return None
            if kind == "accepted":  # the check is under way (or waits for one before it)
                sock.settimeout(sum(TIME_LIMITS.values()) + 120.0)
            elif kind == "event" and isinstance(message.get("event"), dict):
                if on_event is not None:
                    on_event(message["event"])
            elif kind == "report" and isinstance(message.get("report"), dict):
                data = message["report"]
                data["levels"] = tuple(data["levels"])
                data["level_seconds"] = {int(k): v for k, v in data["level_seconds"].items()}
                return CheckReport(**data)
    except (OSError, ValueError, KeyError, TypeError):
        pass
    print("palace: the check server stopped before its report; checking without it",
          file=sys.stderr, flush=True)
    return None


def start_server(folder: Path, idle: int) -> subprocess.Popen:
    """Start the server, detached (its own session; output to server.log), not waited for."""
    from palace.workshop.runner import _project_root

    log = os.open(folder / LOG, os.O_WRONLY | os.O_CREAT | os.O_APPEND | os.O_NOFOLLOW
                  | os.O_CLOEXEC, 0o600)
    try:
        info = os.fstat(log)
        if not stat.S_ISREG(info.st_mode):
            raise Refused(f"{folder / LOG}: not a regular file")
        if info.st_size > LOG_LIMIT:
            os.ftruncate(log, 0)
        env = dict(os.environ, PALACE_HOME=str(folder.parent), PYTHONPATH=_project_root(),
                   PYTHONDONTWRITEBYTECODE="1")
        process = subprocess.Popen(
            [sys.executable, "-m", "palace.workshop.server", "--idle", str(idle)], cwd=folder,
            env=env, stdin=subprocess.DEVNULL, stdout=log, stderr=log, start_new_session=True)
    finally:
        os.close(log)
    _started.append(process)
    return process


def status(folder: Path) -> dict[str, Any] | None:
    """The server's pid, its spare's pid and whether that is ready; None when none answers."""
    sock = connect(folder)
    if sock is None:
        return None
    with sock:
        for message in ask(sock, {"op": "status"}):
            return message if message.get("kind") == "status" else None
    return None


def stop_server(folder: Path, wait: float = 30.0) -> int | None:
    """Ask the server to stop and wait until it has (its lock is free); its pid, or None."""
    sock = connect(folder)
    if sock is None:
        return None
    pid = None
    with sock:
        for message in ask(sock, {"op": "stop"}):
            pid = message.get("pid") if message.get("kind") == "stopping" else None
            break
    deadline = time.monotonic() + wait
    while server_alive(folder) and time.monotonic() < deadline:
        time.sleep(0.1)
    return pid


class Plan:
    """What one `palace workshop check` does about the server: ask it (`sock`), start it after
    a check of its own (`folder` without `sock`), or neither (turned off or refused)."""

    def __init__(self, no_server: bool = False) -> None:
        self.folder: Path | None = None
        self.sock: socket.socket | None = None
        self.replace = False  # the server there runs other code: start one all the same
        self.idle = idle_seconds()
        if no_server or self.idle == 0 or not hasattr(socket, "SO_PEERCRED"):
            return
        try:
            self.folder = server_dir()
            self.sock = connect(self.folder)
        except Refused as exc:
            self.folder = None
            print(f"palace: error: {exc}; checking without the check server", file=sys.stderr,
                  flush=True)

    def check(self, exercise_id: str, levels: Sequence[int] | None,
              on_event: Callable[[dict[str, Any]], None] | None) -> Any:
        """The server's report, or None: then the caller checks and calls `start` after."""
        if self.sock is None:
            return None
        try:
            return served_check(self.sock, exercise_id, levels, on_event)
        except Stale:
            self.replace = True
            return None  # it exits; `start` puts a new one in its place
        finally:
            self.close()

    def start(self) -> None:
        """Start a server for the next check (none when one runs, unless it is on its way out
        for running other code: the new one waits for its lock)."""
        if self.folder is not None and (self.replace or not server_alive(self.folder)):
            try:
                start_server(self.folder, self.idle)
            except (OSError, Refused) as exc:
                print(f"palace: error: cannot start the check server ({exc})", file=sys.stderr)

    def close(self) -> None:
        if self.sock is not None:
            self.sock.close()
            self.sock = None
