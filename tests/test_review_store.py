"""The review database: creation, migrations, refusing broken or foreign files untouched,
two connections at once, and a SIGKILL mid-session losing nothing committed."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

from palace.errors import PalaceError
from palace.review import scheduler, store


def test_a_fresh_database_is_ours_in_wal_at_the_current_version(palace_home):
    conn = store.connect()
    assert store.db_path() == palace_home / store.DB_NAME
    assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert conn.execute("PRAGMA user_version").fetchone()[0] == store.SCHEMA_VERSION
    assert conn.execute("PRAGMA application_id").fetchone()[0] == store.APPLICATION_ID
    assert conn.execute("PRAGMA busy_timeout").fetchone()[0] == store.BUSY_TIMEOUT_MS
    conn.close()
    assert store.inspect(store.db_path()) == store.SCHEMA_VERSION
    store.connect().close()  # reopening a current database changes nothing


def _make_v1(path: Path) -> None:
    conn = sqlite3.connect(path)
    conn.executescript(store.MIGRATIONS[0])
    prior = json.dumps({"card": {}, "reps": 1, "lapses": 0, "first_review": "x",
                        "stability": 25.5})
    conn.execute("INSERT INTO prompt_state VALUES ('a.b.c', 2, NULL, 30.0, 5.0, "
                 "'2030-01-01T00:00:00.000000Z', '2026-01-01T00:00:00.000000Z', 2, 0, "
                 "'2025-12-01T00:00:00.000000Z')")
    rows = [("a.b.c", "2025-12-01T00:00:00.000000Z", 3, None),
            ("a.b.c", "2026-01-01T00:00:00.000000Z", 3, prior),
            ("a.b.c", "2026-01-01T00:00:00.000000Z", 3, prior)]  # a v1 double import
    conn.executemany("INSERT INTO reviews (prompt_id, reviewed_at, rating, prior_state) "
                     "VALUES (?, ?, ?, ?)", rows)
    conn.execute(f"PRAGMA application_id = {store.APPLICATION_ID}")
    conn.execute("PRAGMA user_version = 1")
    conn.commit()
    conn.close()


def test_migration_from_v1_keeps_history_and_backfills(palace_home):
    path = store.db_path()
    _make_v1(path)
    assert store.inspect(path) == 1
    conn = store.connect()
    assert conn.execute("PRAGMA user_version").fetchone()[0] == store.SCHEMA_VERSION
    rows = conn.execute("SELECT reviewed_at, stability_before FROM reviews ORDER BY id").fetchall()
    assert [tuple(r) for r in rows] == [("2025-12-01T00:00:00.000000Z", None),
                                        ("2026-01-01T00:00:00.000000Z", 25.5)]
    assert scheduler.new_limit(conn) == scheduler.DEFAULT_NEW_LIMIT  # settings table exists
    scheduler.set_new_limit(conn, 7)
    assert scheduler.new_limit(conn) == 7
    state = scheduler.load_state(conn, "a.b.c")
    assert state is not None and state.card.stability == 30.0 and state.reps == 2
    assert conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"


def _refused(path: Path, *words: str) -> str:
    before = path.read_bytes()
    with pytest.raises(PalaceError) as info:
        store.connect()
    message = str(info.value)
    assert "\n" not in message and str(path) in message and "mv " in message
    for word in words:
        assert word in message
    assert path.read_bytes() == before, "a refused database file must be left untouched"
    assert not Path(f"{path}-wal").exists() and not Path(f"{path}-shm").exists()
    return message


def test_a_file_that_is_not_sqlite_is_refused_untouched(palace_home):
    path = store.db_path()
    path.write_bytes(b"my shopping list\n" * 100)
    _refused(path, "not a SQLite database")


def test_a_corrupt_database_is_refused_untouched(palace_home):
    path = store.db_path()
    conn = store.connect()
    scheduler.rate(conn, scheduler.make_scheduler(conn), "x.y.z", 3)
    conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    conn.close()
    data = bytearray(path.read_bytes())
    page = 4096
    data[page + 8: page * 2] = b"\xde\xad\xbe\xef" * ((page - 8) // 4)  # scribble over page 2
    path.write_bytes(bytes(data))
    _refused(path, "corrupt")


def test_a_truncated_database_is_refused_untouched(palace_home):
    path = store.db_path()
    conn = store.connect()
    conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    conn.close()
    path.write_bytes(path.read_bytes()[:100])
    _refused(path)


def test_another_programs_database_is_refused_untouched(palace_home):
    path = store.db_path()
    conn = sqlite3.connect(path)
    conn.execute("CREATE TABLE recipes (name TEXT)")
    conn.execute("INSERT INTO recipes VALUES ('soup')")
    conn.commit()
    conn.close()
    _refused(path, "not a DQN Palace review database")


def test_a_newer_schema_is_refused_untouched(palace_home):
    path = store.db_path()
    store.connect().close()
    conn = sqlite3.connect(path)
    conn.execute(f"PRAGMA user_version = {store.SCHEMA_VERSION + 1}")
    conn.commit()
    conn.close()
    _refused(path, "newer")


def test_an_empty_file_becomes_a_database(palace_home):
    store.db_path().write_bytes(b"")
    conn = store.connect()
    assert conn.execute("PRAGMA user_version").fetchone()[0] == store.SCHEMA_VERSION


_INSTANCE = """
import sys
from palace.review import scheduler, store
conn = store.connect()
sched = scheduler.make_scheduler(conn)
for i in range(300):
    scheduler.rate(conn, sched, f"{sys.argv[1]}.card.{i % 5}", 1 + i % 4)
"""


@pytest.mark.slow
def test_two_instances_rating_at_once_do_not_corrupt_the_file(palace_home):
    """Two processes (two app instances) write to one database at the same time."""
    store.connect().close()
    env = {**os.environ, "PALACE_HOME": str(palace_home)}
    procs = [subprocess.Popen([sys.executable, "-c", _INSTANCE, tag], env=env,
                              stderr=subprocess.PIPE, text=True) for tag in ("one", "two")]
    for proc in procs:
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 0, err
    conn = store.connect()
    assert conn.execute("SELECT count(*) FROM reviews").fetchone()[0] == 600
    assert conn.execute("SELECT count(*) FROM prompt_state").fetchone()[0] == 10
    assert conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"


_RATER = """
import sys
from palace.review import scheduler, store
conn = store.connect()
sched = scheduler.make_scheduler(conn)
for i in range(100000):
    scheduler.rate(conn, sched, f"kill.card.{i % 7}", 1 + i % 4, answer="x" * 50)
    print(i + 1, flush=True)  # printed only after COMMIT returned
"""


@pytest.mark.slow
def test_sigkill_mid_session_loses_no_committed_rating(palace_home):
    env = {**os.environ, "PALACE_HOME": str(palace_home)}
    proc = subprocess.Popen([sys.executable, "-c", _RATER], stdout=subprocess.PIPE, text=True,
                            env=env)
    committed = 0
    assert proc.stdout is not None
    for line in proc.stdout:
        committed = int(line)
        if committed >= 30:
            break
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=10)
    assert proc.returncode == -signal.SIGKILL
    assert store.inspect(store.db_path()) == store.SCHEMA_VERSION  # opens cleanly, read-only
    conn = store.connect()
    assert conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    stored = conn.execute("SELECT count(*) FROM reviews").fetchone()[0]
    assert stored >= committed
    # every prompt's state matches its latest review: no half-written rating
    for prompt_id, reps in conn.execute("SELECT prompt_id, reps FROM prompt_state"):
        n = conn.execute("SELECT count(*) FROM reviews WHERE prompt_id = ?", (prompt_id,))
        assert n.fetchone()[0] == reps


def test_our_mark_without_our_tables_is_refused_untouched(palace_home):
    path = store.db_path()
    conn = sqlite3.connect(path)
    conn.execute(f"PRAGMA application_id = {store.APPLICATION_ID}")
    conn.execute(f"PRAGMA user_version = {store.SCHEMA_VERSION}")
    conn.execute("CREATE TABLE something_else (x)")
    conn.commit()
    conn.close()
    _refused(path, "missing tables")


def test_a_failed_migration_changes_nothing(palace_home, monkeypatch):
    path = store.db_path()
    _make_v1(path)
    monkeypatch.setattr(store, "MIGRATIONS", [store.MIGRATIONS[0], store.MIGRATIONS[1]
                                              + ";\nTHIS IS NOT SQL"])
    before = path.read_bytes()
    with pytest.raises(PalaceError, match="cannot prepare"):
        store.connect()
    monkeypatch.undo()
    assert store.inspect(path) == 1  # still v1, history intact
    conn = sqlite3.connect(path)
    assert conn.execute("SELECT count(*) FROM reviews").fetchone()[0] == 3
    conn.close()
    assert len(path.read_bytes()) == len(before)


def test_threads_opening_a_fresh_database_at_once_all_get_it(tmp_path):
    """The map's and a card's workers open the review database together on a first start."""
    import threading

    for attempt in range(15):
        path = tmp_path / f"fresh-{attempt}.sqlite3"
        start = threading.Barrier(6)
        errors: list[BaseException] = []

        def open_it(path=path, start=start, errors=errors) -> None:
            start.wait()
            try:
                store.connect(path).close()
            except BaseException as exc:  # noqa: BLE001 - reported below, with the attempt
                errors.append(exc)

        threads = [threading.Thread(target=open_it) for _ in range(6)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        assert not errors, f"attempt {attempt}: {errors[0]}"
        assert store.inspect(path) == store.SCHEMA_VERSION
