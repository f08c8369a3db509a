"""The review database: the one place that opens SQLite.

One file, `reviews.sqlite3` in the data folder. WAL journal; every rating is written in its own
`BEGIN IMMEDIATE` transaction and committed before the caller moves on; `busy_timeout` lets two
app instances share the file. Before anything is written, an existing file is inspected
read-only (SQLite header, `application_id`, expected tables, `user_version`,
`integrity_check`): a file that is corrupt, not ours, or from a newer palace is refused with
a one-line `PalaceError` and left byte-for-byte untouched.
"""

from __future__ import annotations

import os
import sqlite3
import threading
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path

from palace import paths
from palace.errors import PalaceError, one_line

DB_NAME = "reviews.sqlite3"
APPLICATION_ID = 0x44514E50  # "DQNP": marks the file as ours
BUSY_TIMEOUT_MS = 5000
SQLITE_HEADER = b"SQLite format 3\x00"

# Schema history. Each entry upgrades from version i to i+1; never edit one that has shipped.
_V1 = """
CREATE TABLE prompt_state (
    prompt_id   TEXT PRIMARY KEY,
    state       INTEGER NOT NULL,
    step        INTEGER,
    stability   REAL,
    difficulty  REAL,
    due         TEXT NOT NULL,
    last_review TEXT,
    reps        INTEGER NOT NULL DEFAULT 0,
    lapses      INTEGER NOT NULL DEFAULT 0,
    first_review TEXT NOT NULL
);
CREATE TABLE reviews (
    id          INTEGER PRIMARY KEY,
    prompt_id   TEXT NOT NULL,
    reviewed_at TEXT NOT NULL,
    rating      INTEGER NOT NULL CHECK (rating BETWEEN 1 AND 4),
    answer      TEXT NOT NULL DEFAULT '',
    verdict     TEXT NOT NULL DEFAULT '',
    duration_ms INTEGER,
    prior_state TEXT
);
CREATE INDEX reviews_by_prompt ON reviews (prompt_id, reviewed_at);
"""
# v2: settings live in the database (new-prompt limit, desired retention); the stability a
# prompt had when it was reviewed is a column so true retention is one indexed query; a review
# is unique per (prompt, instant) so importing a backup twice cannot duplicate it.
_V2 = """
CREATE TABLE settings (key TEXT PRIMARY KEY, value TEXT NOT NULL);
ALTER TABLE reviews ADD COLUMN stability_before REAL;
UPDATE reviews SET stability_before = json_extract(prior_state, '$.stability')
    WHERE prior_state IS NOT NULL;
DELETE FROM reviews WHERE id NOT IN (SELECT min(id) FROM reviews GROUP BY prompt_id, reviewed_at);
DROP INDEX reviews_by_prompt;
CREATE UNIQUE INDEX reviews_by_prompt ON reviews (prompt_id, reviewed_at);
CREATE INDEX reviews_by_time ON reviews (reviewed_at);
CREATE INDEX prompt_state_by_due ON prompt_state (due);
"""
# v3: the Workshop's progress per exercise (it was exercises/progress.json beside the files),
# so a pass can count toward a card's mastery in the same queries as the reviews.
_V3 = """
CREATE TABLE workshop_progress (
    exercise_id     TEXT PRIMARY KEY,
    status          TEXT NOT NULL DEFAULT 'new' CHECK (status IN ('new', 'failing', 'passing')),
    attempts        INTEGER NOT NULL DEFAULT 0,
    failures        INTEGER NOT NULL DEFAULT 0,
    first_check     REAL,
    passed_at       REAL,
    seconds_to_pass REAL,
    levels          TEXT NOT NULL DEFAULT '[]',
    hints_shown     INTEGER NOT NULL DEFAULT 0
)
"""
MIGRATIONS: list[str] = [_V1, _V2, _V3]
SCHEMA_VERSION = len(MIGRATIONS)
EXPECTED_TABLES = {"prompt_state", "reviews"}


def db_path() -> Path:
    return paths.data_dir() / DB_NAME


def _move_aside_hint(path: Path) -> str:
    return f"move it aside (mv '{path}' '{path}.bad') and palace starts a fresh one"


def inspect(path: Path) -> int:
    """Check an existing file read-only; return its schema version (0 = empty, ours to fill).

    Raises PalaceError, touching nothing, if the file is not a healthy palace database that
    this version can read.
    """
    size = path.stat().st_size
    if size == 0:
        return 0
    with path.open("rb") as fh:
        header = fh.read(len(SQLITE_HEADER))
    if header != SQLITE_HEADER:
        raise PalaceError(f"{path}: not a SQLite database (corrupt or a foreign file); "
                          + _move_aside_hint(path))
    # mode=ro never writes the database. If no -wal file exists, nobody has it open and every
    # commit is in the main file, so immutable=1 reads it without creating -wal/-shm beside it
    # (a refused file must stay exactly as it was). Otherwise (another instance, or a WAL left
    # by a killed process) read through the existing WAL.
    no_wal = not Path(f"{path}-wal").exists()
    uri = f"{path.resolve().as_uri()}?mode=ro" + ("&immutable=1" if no_wal else "")
    try:
        conn = sqlite3.connect(uri, uri=True, timeout=5)
    except sqlite3.Error as exc:
        raise PalaceError(f"{path}: cannot open the review database ({one_line(exc, limit=120)})") from None
    try:
        conn.execute(f"PRAGMA busy_timeout = {BUSY_TIMEOUT_MS}")
        app_id = conn.execute("PRAGMA application_id").fetchone()[0]
        version = conn.execute("PRAGMA user_version").fetchone()[0]
        tables = {row[0] for row in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        if app_id != APPLICATION_ID and (app_id != 0 or tables):
            raise PalaceError(f"{path}: not a DQN Palace review database (another program's "
                              "file); " + _move_aside_hint(path))
        if version > SCHEMA_VERSION:
            raise PalaceError(f"{path}: written by a newer DQN Palace (schema {version}, this one "
                              f"reads up to {SCHEMA_VERSION}); upgrade palace, or "
                              + _move_aside_hint(path))
        if version > 0 and not EXPECTED_TABLES <= tables:
            raise PalaceError(f"{path}: review database is missing tables "
                              f"{sorted(EXPECTED_TABLES - tables)}; " + _move_aside_hint(path))
        problems = [row[0] for row in conn.execute("PRAGMA integrity_check")]
        if problems != ["ok"]:
            first = " ".join(" ".join(problems).replace("*** in database main ***", "").split())
            raise PalaceError(f"{path}: review database is corrupt ({first[:80]}); "
                              + _move_aside_hint(path))
        return version
    except sqlite3.DatabaseError as exc:
        raise PalaceError(f"{path}: review database is unreadable ({one_line(exc, limit=120)}); "
                          + _move_aside_hint(path)) from None
    finally:
        conn.close()


def migrate(conn: sqlite3.Connection) -> None:
    """Bring an open database up to SCHEMA_VERSION, in one transaction."""
    conn.execute("BEGIN IMMEDIATE")
    try:
        version = conn.execute("PRAGMA user_version").fetchone()[0]
        for script in MIGRATIONS[version:]:
            for statement in _statements(script):
                conn.execute(statement)
        conn.execute(f"PRAGMA application_id = {APPLICATION_ID}")
        conn.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
        conn.execute("COMMIT")
    except BaseException:
        conn.execute("ROLLBACK")
        raise


def _statements(script: str) -> list[str]:
    # executescript() would COMMIT our transaction; split instead (no ';' inside our SQL text).
    return [s.strip() for s in script.split(";") if s.strip()]


class PalaceConnection(sqlite3.Connection):
    """A connection that knows whether it may write (`read_only`: the file or its folder is
    not writable, so the palace shows the history and says ratings are not kept)."""

    read_only: bool = False


class DatabaseBusy(PalaceError):
    """Another palace held the write lock longer than busy_timeout: nothing was written."""


def connect(path: Path | None = None, *, upgrade: bool = True) -> PalaceConnection:
    """Open (creating or upgrading if needed) the review database and return the connection.

    The connection is in autocommit mode: write through `transaction(conn)`. A file that is
    not writable opens read-only (`conn.read_only`); one that is refused (corrupt, foreign,
    newer, or a migration that fails) is left byte-for-byte as it was, with no -wal, -shm or
    -journal file left beside it.
    """
    path = db_path() if path is None else path
    # One opening at a time in this process (the map's and a card's workers open the database
    # together on a first start) and across processes (an flock on the data folder itself, so
    # no lock file appears beside the database): `inspect` of a file another opener is
    # creating read it half made, and four processes on a fresh folder hit "database is locked".
    with _OPENING, _folder_lock(path.parent):
        conn = _connect(path, upgrade)
        if not conn.read_only:
            from palace.paths import clean_stale_temps

            # A save of the Pong buffer cut short (a kill) leaves its temp file here.
            clean_stale_temps(path.parent, (".my-pong-buffer.pth.*.tmp",))
        return conn


_OPENING = threading.Lock()
_SIDE_FILES = ("-wal", "-shm", "-journal")


@contextmanager
def _folder_lock(folder: Path) -> Iterator[None]:
    try:
        import fcntl
    except ImportError:  # Windows: the in-process lock only
        yield
        return
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        yield  # the folder's own problem is reported when the file is opened
        return
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # releases the lock


def _connect(path: Path, upgrade: bool) -> PalaceConnection:
    if path.exists() and not path.is_file():
        raise PalaceError(f"{path}: is a folder (or not a regular file), not the review "
                          f"database; {_move_aside_hint(path)}")
    exists = path.exists()
    version = inspect(path) if exists else 0
    folder_writable = os.access(path.parent, os.W_OK | os.X_OK)
    if (exists and not os.access(path, os.W_OK)) or not folder_writable:
        if not exists:
            raise PalaceError(f"{path.parent}: the data folder is not writable, so no review "
                              "database can be created there; use --data-dir DIR")
        return _connect_read_only(path, version)
    before = {suffix for suffix in _SIDE_FILES if Path(f"{path}{suffix}").exists()}
    try:
        conn = sqlite3.connect(path, timeout=BUSY_TIMEOUT_MS / 1000, isolation_level=None,
                               check_same_thread=False, factory=PalaceConnection)
    except sqlite3.Error as exc:
        raise PalaceError(f"{path}: cannot open the review database ({one_line(exc, limit=120)})") from None
    conn.row_factory = sqlite3.Row
    try:
        conn.execute(f"PRAGMA busy_timeout = {BUSY_TIMEOUT_MS}")
        conn.execute("PRAGMA foreign_keys = ON")
        # Migrate first, in the file's own journal mode: a migration that fails rolls back
        # and leaves the file exactly as it was (WAL is switched on only once it is ours).
        if upgrade and version < SCHEMA_VERSION:
            migrate(conn)
        conn.execute("PRAGMA journal_mode = WAL")
        # NORMAL in WAL mode: a killed process loses no commit; only a power cut may drop the
        # last few (FULL would fsync every rating).
        conn.execute("PRAGMA synchronous = NORMAL")
    except sqlite3.DatabaseError as exc:
        conn.close()
        _remove_new_side_files(path, before)
        raise PalaceError(f"{path}: cannot prepare the review database ({one_line(exc, limit=120)}); "
                          "it was left as it was") from None
    except BaseException:
        conn.close()
        _remove_new_side_files(path, before)
        raise
    return conn


def _remove_new_side_files(path: Path, before: set[str]) -> None:
    """The -wal/-shm/-journal files this opening created (SQLite removes them on close; a
    refused file must not keep one it never had)."""
    for suffix in _SIDE_FILES:
        side = Path(f"{path}{suffix}")
        if suffix not in before and side.exists():
            with suppress(OSError):
                side.unlink()


def _connect_read_only(path: Path, version: int) -> PalaceConnection:
    if version < SCHEMA_VERSION:
        raise PalaceError(f"{path}: read-only and written by an older palace (schema {version}), "
                          "so it cannot be upgraded; make it writable (chmod u+w) and try again")
    no_wal = not Path(f"{path}-wal").exists()
    uri = f"{path.resolve().as_uri()}?mode=ro" + ("&immutable=1" if no_wal else "")
    try:
        conn = sqlite3.connect(uri, uri=True, timeout=BUSY_TIMEOUT_MS / 1000, isolation_level=None,
                               check_same_thread=False, factory=PalaceConnection)
        conn.execute(f"PRAGMA busy_timeout = {BUSY_TIMEOUT_MS}")
    except sqlite3.Error as exc:
        raise PalaceError(f"{path}: cannot open the read-only review database "
                          f"({one_line(exc, limit=120)})") from None
    conn.row_factory = sqlite3.Row
    conn.read_only = True
    return conn


@contextmanager
def transaction(conn: sqlite3.Connection) -> Iterator[sqlite3.Connection]:
    """BEGIN IMMEDIATE … COMMIT: the write lock is taken up front, so a second instance waits
    (busy_timeout) instead of failing halfway; on any error nothing is written.

    A lock held past busy_timeout raises DatabaseBusy, a read-only database PalaceError:
    both one line, with nothing written (the caller may queue the write and retry)."""
    if getattr(conn, "read_only", False):
        raise PalaceError("the review database is read-only: nothing can be saved")
    try:
        conn.execute("BEGIN IMMEDIATE")
    except sqlite3.OperationalError as exc:
        if "locked" in str(exc) or "busy" in str(exc):
            raise DatabaseBusy(f"the review database is busy (another palace has held it for "
                               f"over {BUSY_TIMEOUT_MS // 1000} s); nothing was written") from None
        if "readonly" in str(exc).replace(" ", "") or "read-only" in str(exc):
            raise PalaceError("the review database is read-only: nothing can be saved") from None
        raise
    try:
        yield conn
    except BaseException:
        conn.execute("ROLLBACK")
        raise
    conn.execute("COMMIT")


def get_setting(conn: sqlite3.Connection, key: str, default: str) -> str:
    row = conn.execute("SELECT value FROM settings WHERE key = ?", (key,)).fetchone()
    return default if row is None else str(row[0])


def set_setting(conn: sqlite3.Connection, key: str, value: str) -> None:
    with transaction(conn):
        conn.execute("INSERT INTO settings (key, value) VALUES (?, ?) "
                     "ON CONFLICT (key) DO UPDATE SET value = excluded.value", (key, value))
