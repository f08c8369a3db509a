"""The Workshop's check server: `python -m palace.workshop.server --idle SECONDS`.

Started detached by a one-shot `palace workshop check` (client.py) so that the next one-shot
check answers as fast as the Workshop screen's: this light process (it never imports torch)
keeps runner.py's prepared spare child waiting, and runs one check at a time with
`runner.run_check`, the same safety as everywhere else (the learner's code only in a child with
its limits set before it runs, one job per child, a killed spare replaced).

It listens on `PALACE_HOME/workshop/server.sock` (the folder 0700, checked as the client does),
holds an flock on `server.lock` for its whole life (a second server exits at once), answers
only a peer of its own uid (SO_PEERCRED; any other is dropped unanswered), and reads one JSON
line per connection, at most 4 KiB:

    {"v": 1, "op": "check", "exercise": ID, "levels": [1, 2] | null, "fingerprint": HEX}
    {"v": 1, "op": "status"}     {"v": 1, "op": "stop"}

A check names an exercise and levels only: the file is the one in this server's PALACE_HOME
(never a path or code from the socket). Replies are JSON lines with a `kind`: `accepted`, then
`event` (the check's own events, as the CLI prints them) and `report` (the CheckReport);
`refused` (a malformed request: one message, the server keeps running); `stale` (the client's
fingerprint differs: this server runs other code, and exits); `status`; `stopping`.

It exits after `--idle` seconds without a check, when its PALACE_HOME or its socket is gone
(or replaced), on `stop`, SIGTERM, SIGINT or SIGHUP, and when a client's fingerprint is not its
own; on the way out it kills its children with their process groups, removes their temp
folders (runner.shutdown) and its own socket.
"""

from __future__ import annotations

import argparse
import fcntl
import json
import os
import re
import signal
import socket
import stat
import sys
import threading
import time
import traceback
from pathlib import Path
from typing import Any

from palace.workshop import client

MAX_REQUEST = 4096  # bytes in a request line
REQUEST_TIMEOUT = 300.0  # seconds a client may take to send its line (it connects first thing,
# then finds its exercise: seconds on a machine whose cores are taken)
SEND_TIMEOUT = 120.0  # seconds a line to the client may wait for room in the socket
LOCK_WAIT = 15.0  # seconds to wait for the lock (a stale server on its way out still holds it)
ID = re.compile(r"[a-z0-9][a-z0-9-]{0,63}\Z")
KEYS = {"check": {"v", "op", "exercise", "levels", "fingerprint"}, "status": {"v", "op"},
        "stop": {"v", "op"}}


class BadRequest(Exception):
    """A request this server does not run: its message goes back as one `refused` line."""


def _send(conn: socket.socket, message: dict[str, Any]) -> None:
    conn.sendall((json.dumps(message) + "\n").encode())


def _read_line(conn: socket.socket) -> bytes:
    data = b""
    while b"\n" not in data:
        chunk = conn.recv(MAX_REQUEST + 1 - len(data))
        if not chunk:
            break
        data += chunk
        if len(data) > MAX_REQUEST:
            raise BadRequest(f"a request is one line of at most {MAX_REQUEST} bytes")
    return data.split(b"\n", 1)[0]


def _drain(conn: socket.socket, limit: int = 1 << 20) -> None:
    """Read what the client still sends (a little of it): a socket closed with unread data
    resets the connection, and the client would lose the reply it was sent."""
    conn.shutdown(socket.SHUT_WR)
    conn.settimeout(1.0)
    while limit > 0:
        chunk = conn.recv(65536)
        if not chunk:
            break
        limit -= len(chunk)


class _ClientGone(Exception):
    pass


class Server:
    def __init__(self, folder: Path, idle: float, check_timeout: float | None = None) -> None:
        from palace.workshop.model import load_exercises

        self.folder, self.idle, self.check_timeout = folder, idle, check_timeout
        self.home = folder.parent
        self.path = folder / client.SOCKET
        self.exercises = {e.id: e for e in load_exercises()}
        self.fingerprint = client.fingerprint()
        self.check_lock = threading.Lock()
        self.busy = 0  # checks under way (or waiting for the one under way)
        self.open: set[int] = set()  # connections being answered: not idle then
        self.last = time.monotonic()  # the end of the last check (or the start)
        self.why: str | None = None  # set: the main loop ends
        self.killed = False  # a signal ended the check under way: its report is not sent
        self.sock: socket.socket | None = None
        self.ids: tuple[int, int] = (0, 0)  # the socket's and the home's inode

    # ------------------------------------------------------------------ requests
    def parse(self, line: bytes) -> dict[str, Any]:
        try:
            request = json.loads(line.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError):
            raise BadRequest("a request is one JSON object on one line") from None
        if not isinstance(request, dict):
            raise BadRequest("a request is one JSON object on one line")
        op = request.get("op")
        if not isinstance(op, str) or op not in KEYS:
            raise BadRequest(f"op: expected one of {', '.join(sorted(KEYS))}")
        if request.get("v") != client.VERSION:
            raise BadRequest(f"v: this server speaks version {client.VERSION}")
        extra = sorted(set(request) - KEYS[op])
        if extra:
            raise BadRequest(f"{op}: unknown field {extra[0][:40]!r}")
        if op != "check":
            return request
        exercise_id = request.get("exercise")
        if not isinstance(exercise_id, str) or not ID.match(exercise_id):
            raise BadRequest("exercise: expected an exercise id (lower-case letters, digits, -)")
        exercise = self.exercises.get(exercise_id)
        if exercise is None:
            raise BadRequest(f"exercise: no exercise {exercise_id!r}")
        levels = request.get("levels")
        if levels is not None:
            if (not isinstance(levels, list) or not levels
                    or not all(type(n) is int for n in levels)):
                raise BadRequest("levels: expected null or a list of level numbers")
            missing = [n for n in levels if n not in exercise.levels]
            if missing:
                raise BadRequest(f"levels: {exercise_id} has no level {missing[0]}")
            levels = sorted(set(levels))
        if not isinstance(request.get("fingerprint"), str):
            raise BadRequest("fingerprint: expected the client's code fingerprint")
        return {**request, "exercise": exercise, "levels": levels}

    def handle(self, conn: socket.socket) -> None:
        key = id(conn)  # (alive until this returns)
        self.open.add(key)  # (a set's add and discard are atomic: no lock needed)
        try:
            self._handle(conn)
        finally:
            self.open.discard(key)

    def _handle(self, conn: socket.socket) -> None:
        with conn:
            try:
                conn.settimeout(REQUEST_TIMEOUT)
                if client.peer_uid(conn) != os.getuid():
                    return  # dropped, unanswered
                try:
                    request = self.parse(_read_line(conn))
                except BadRequest as exc:
                    _send(conn, {"kind": "refused", "message": str(exc)})
                    _drain(conn)
                    return
                op = request["op"]
                if op == "status":
                    from palace.workshop import runner

                    _send(conn, {"kind": "status", "pid": os.getpid(), "spare": runner.spare_pid(),
                                 "ready": runner.spare_ready(0), "busy": self.busy,
                                 "idle": self.idle, "home": str(self.home)})
                elif op == "stop":
                    _send(conn, {"kind": "stopping", "pid": os.getpid()})
                    self.why = "asked to stop"
                elif request["fingerprint"] != self.fingerprint:
                    _send(conn, {"kind": "stale", "message": "this server runs other code; it exits"})
                    self.retire("a client runs other code")
                else:
                    self.check(conn, request["exercise"], request["levels"])
            except OSError:
                pass  # the client went away
            except Exception:  # noqa: BLE001 - logged; the server keeps serving
                traceback.print_exc()
                try:
                    _send(conn, {"kind": "refused", "message": "the server failed on this request"})
                except OSError:
                    pass

    def check(self, conn: socket.socket, exercise: Any, levels: list[int] | None) -> None:
        from palace.errors import PalaceError
        from palace.workshop import runner
        from palace.workshop.files import exercise_path

        try:
            path = exercise_path(exercise)
        except PalaceError as exc:
            _send(conn, {"kind": "refused", "message": str(exc)})
            return
        try:
            regular = stat.S_ISREG(os.lstat(path).st_mode)
        except FileNotFoundError:
            regular = False
        if not regular:
            _send(conn, {"kind": "refused", "message": f"{path}: no such exercise file "
                         "(or not a regular file)"})
            return
        _send(conn, {"kind": "accepted", "queued": self.check_lock.locked()})
        conn.settimeout(SEND_TIMEOUT)  # a client that stops reading ends its check, not the server

        def forward(event: dict[str, Any]) -> None:
            try:
                _send(conn, {"kind": "event", "event": event})
            except OSError:
                raise _ClientGone from None  # run_check kills the child on the way out

        with self.check_lock:
            self.busy += 1
            try:
                report = runner.run_check(exercise, path, levels, on_event=forward,
                                          timeout=self.check_timeout, keep_warm=True)
                if self.killed:
                    return  # not the learner's result: the client sees the end and checks itself
                data = dict(vars(report))
                data["level_seconds"] = {str(k): v for k, v in report.level_seconds.items()}
                _send(conn, {"kind": "report", "report": data})
            except _ClientGone:
                runner.warm_up()
            finally:
                self.busy -= 1
                self.last = time.monotonic()

    # ------------------------------------------------------------------ life
    def retire(self, why: str) -> None:
        """Take no more connections (the socket goes now, so a new server can bind), and end
        once the check under way, if any, is over."""
        sock, self.sock = self.sock, None
        if sock is not None:
            self.unlink_own_socket()
            sock.close()
        self.why = self.why or why

    def unlink_own_socket(self) -> None:
        try:
            info = os.lstat(self.path)
        except FileNotFoundError:
            return
        if stat.S_ISSOCK(info.st_mode) and info.st_ino == self.ids[0]:
            self.path.unlink()

    def gone(self) -> str | None:
        try:
            if os.stat(self.home).st_ino != self.ids[1]:
                return "its PALACE_HOME was replaced"
        except OSError:
            return "its PALACE_HOME is gone"
        if self.sock is not None:
            try:
                if os.lstat(self.path).st_ino != self.ids[0]:
                    return "its socket was replaced"
            except OSError:
                return "its socket is gone"
        return None

    def serve(self) -> str:
        client.remove_stale_socket(self.path)  # we hold the lock: no live server owns it
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        mask = os.umask(0o177)
        try:
            sock.bind(str(self.path))
        finally:
            os.umask(mask)
        sock.listen(8)
        sock.settimeout(0.5)
        self.sock = sock
        self.ids = (os.lstat(self.path).st_ino, os.stat(self.home).st_ino)
        from palace.workshop import runner

        runner.warm_up()
        while True:
            if self.why is not None and not self.busy:
                break
            if (self.idle and not self.busy and not self.open
                    and time.monotonic() - self.last > self.idle):
                self.why = f"idle for {self.idle:g} s"
                break
            gone = self.gone()
            if gone is not None:
                self.why = gone
                self.sock = None  # (not ours to remove any more)
                sock.close()
                break
            if self.sock is None:
                time.sleep(0.2)  # retiring: the check under way ends first
                continue
            try:
                conn, _ = sock.accept()
            except TimeoutError:
                continue
            except OSError:
                if self.sock is None:
                    continue
                raise
            threading.Thread(target=self.handle, args=(conn,), name="workshop-request",
                             daemon=True).start()
        return self.why or "ended"

    def close(self) -> None:
        from palace.workshop import runner

        runner.shutdown()
        if self.sock is not None:
            self.unlink_own_socket()
            self.sock.close()
            self.sock = None


def _lock(folder: Path) -> int | None:
    fd = client.open_lock(folder)
    deadline = time.monotonic() + LOCK_WAIT
    while True:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            break
        except BlockingIOError:
            if time.monotonic() > deadline:
                os.close(fd)
                return None
            time.sleep(0.1)
    os.ftruncate(fd, 0)
    os.write(fd, f"{os.getpid()}\n".encode())
    return fd


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m palace.workshop.server",
                                     description="the Workshop's check server")
    parser.add_argument("--idle", type=float, default=client.DEFAULT_IDLE,
                        help="seconds without a check before it exits (0: never)")
    parser.add_argument("--check-timeout", type=float, default=None,
                        help="seconds a check may take (default: the runner's per-level limits)")
    args = parser.parse_args(argv)
    if args.idle < 0 or (args.check_timeout is not None and args.check_timeout <= 0):
        parser.error("--idle must be 0 or more, --check-timeout more than 0")
    stamp = time.strftime("%Y-%m-%d %H:%M:%S")
    try:
        folder = client.server_dir(create=False)
        lock = _lock(folder)
    except (client.Refused, OSError) as exc:
        print(f"{stamp} workshop server: {exc}", file=sys.stderr, flush=True)
        return 2
    if lock is None:
        print(f"{stamp} workshop server: another server holds {folder / client.LOCK}",
              file=sys.stderr, flush=True)
        return 0
    os.chdir(folder)
    server = Server(folder, args.idle, args.check_timeout)

    def stop(signum: int, _frame: Any) -> None:
        server.why = f"signal {signal.Signals(signum).name}"
        if server.busy:  # a check under way is killed with the rest (its client runs it itself)
            server.killed = True
            server.close()
    for signum in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
        signal.signal(signum, stop)
    print(f"{stamp} workshop server {os.getpid()}: serving {server.path} (idle {args.idle:g} s)",
          file=sys.stderr, flush=True)
    why = "failed"
    try:
        why = server.serve()
    except client.Refused as exc:
        why = str(exc)
    finally:
        server.close()
        print(f"{time.strftime('%Y-%m-%d %H:%M:%S')} workshop server {os.getpid()}: exits ({why})",
              file=sys.stderr, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
