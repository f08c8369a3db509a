"""The learner's data folder under hostile conditions: odd --data-dir values, a database that
is a folder, read-only, foreign or refused mid-migration (left byte-identical, nothing created
beside it), four processes creating a fresh folder at once, stale temp files, saved games."""

from __future__ import annotations

import os
import shutil
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from palace.cli import main
from palace.review import store

PY = [sys.executable]
AS_UNPRIVILEGED = ["setpriv", "--bounding-set=-dac_override,-dac_read_search"] \
    if os.geteuid() == 0 else []  # root ignores file modes; without these two it cannot


def _cli(args: list[str], home: Path, *, unprivileged: bool = False, timeout: float = 120):
    code = "import sys; from palace.cli import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.run((AS_UNPRIVILEGED if unprivileged else []) + PY + ["-c", code, *args],
                          capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, "PALACE_HOME": str(home)})


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("palace: error: ")
    return lines[0]


def _folder_bytes(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


def test_an_empty_data_dir_is_an_error_not_the_real_folder(capsys, palace_home):
    assert main(["--data-dir", "", "stats"]) != 0
    assert "--data-dir: an empty path" in _one_line(capsys.readouterr().err)
    assert not list(palace_home.iterdir())


def test_a_data_dir_that_is_a_file(tmp_path, capsys):
    plain = tmp_path / "plain"
    plain.write_bytes(b"mine")
    assert main(["--data-dir", str(plain), "stats"]) != 0
    line = _one_line(capsys.readouterr().err)
    assert str(plain) in line and "is a file, not a folder" in line
    assert plain.read_bytes() == b"mine"


def test_a_data_dir_of_an_unknown_user(capsys):
    assert main(["--data-dir", "~no-such-user-h17/x", "stats"]) != 0
    assert "no such user's home folder" in _one_line(capsys.readouterr().err)


def test_the_database_a_folder(capsys, palace_home):
    (palace_home / store.DB_NAME).mkdir()
    assert main(["stats"]) != 0
    line = _one_line(capsys.readouterr().err)
    assert store.DB_NAME in line and "is a folder" in line


@pytest.mark.slow
def test_a_data_dir_below_a_read_only_parent(tmp_path):
    parent = tmp_path / "locked"
    parent.mkdir()
    parent.chmod(0o555)
    try:
        done = _cli(["--data-dir", str(parent / "home"), "stats"], tmp_path, unprivileged=True)
    finally:
        parent.chmod(0o755)
    assert done.returncode != 0
    line = _one_line(done.stderr)
    assert str(parent / "home") in line and "cannot create the data folder" in line
    assert not (parent / "home").exists()


@pytest.mark.slow
def test_a_read_only_database_opens_read_only_and_refuses_writes(tmp_path):
    home = tmp_path / "home"
    home.mkdir()
    store.connect(home / store.DB_NAME).close()
    db = home / store.DB_NAME
    db.chmod(0o444)
    home.chmod(0o555)
    before = _folder_bytes(home)
    try:
        stats = _cli(["stats"], home, unprivileged=True)
        limit = _cli(["review", "--new-limit", "5"], home, unprivileged=True)
    finally:
        home.chmod(0o755)
        db.chmod(0o644)
    assert stats.returncode == 0, stats.stderr  # reading works
    assert limit.returncode != 0
    assert "read-only" in _one_line(limit.stderr)
    assert _folder_bytes(home) == before


@pytest.mark.slow
def test_a_migration_that_fails_leaves_the_file_byte_identical(tmp_path):
    """A version-1 file whose upgrade cannot run (a `settings` table is already there)."""
    db = tmp_path / store.DB_NAME
    conn = sqlite3.connect(db)
    for statement in store._statements(store._V1):
        conn.execute(statement)
    conn.execute("CREATE TABLE settings (key TEXT)")
    conn.execute(f"PRAGMA application_id = {store.APPLICATION_ID}")
    conn.execute("PRAGMA user_version = 1")
    conn.commit()
    conn.close()
    before = _folder_bytes(tmp_path)
    done = _cli(["stats"], tmp_path)
    assert done.returncode != 0
    line = _one_line(done.stderr)
    assert str(db) in line and "it was left as it was" in line
    assert _folder_bytes(tmp_path) == before  # same bytes, and no -wal/-shm/-journal beside it


@pytest.mark.slow
@pytest.mark.parametrize("content", [b"not a database at all", b"SQLite format 3\x00" + b"\xff" * 200])
def test_a_refused_file_gets_nothing_created_beside_it(tmp_path, content):
    (tmp_path / store.DB_NAME).write_bytes(content)
    before = _folder_bytes(tmp_path)
    done = _cli(["stats"], tmp_path)
    assert done.returncode != 0 and store.DB_NAME in _one_line(done.stderr)
    assert _folder_bytes(tmp_path) == before


@pytest.mark.slow
def test_four_processes_creating_a_fresh_folder_at_once(tmp_path):
    code = ("import sys; from pathlib import Path; from palace.review import store; "
            "c = store.connect(Path(sys.argv[1]) / store.DB_NAME); "
            "c.execute('SELECT count(*) FROM prompt_state').fetchone(); c.close()")
    failures = []
    for round_ in range(6):
        home = tmp_path / f"fresh-{round_}"
        home.mkdir()
        procs = [subprocess.Popen(PY + ["-c", code, str(home)], stderr=subprocess.PIPE,
                                  text=True) for _ in range(4)]
        for proc in procs:
            _, err = proc.communicate(timeout=120)
            if proc.returncode != 0:
                failures.append(err.strip().splitlines()[-1:])
    assert failures == []


def test_resume_cleans_temp_files_an_interrupted_save_left(tmp_path):
    import argparse
    import json

    from dqn.config import get_preset
    from palace.commands.train import validate

    run = tmp_path / "run"
    run.mkdir()
    (run / "last").write_bytes(b"checkpoint")
    (run / "config.json").write_text(json.dumps(get_preset("cartpole").to_dict()),
                                     encoding="utf-8")
    stale = [run / ".last.123.ab12cd34.tmp", run / ".replay-400.pt.9.ffee.tmp",
             run / ".metrics.csv.x1y2.tmp"]
    fresh = run / ".last.456.deadbeef.tmp"  # a save under way in another process
    for path in stale + [fresh]:
        path.write_bytes(b"half")
    old = time.time() - 7200
    for path in stale:
        os.utime(path, (old, old))
    args = argparse.Namespace(steps=None, episodes=None, device=None, resume=str(run),
                              preset=None, seed=None, overrides=[], run_dir=None)
    validate(args)
    assert [p.exists() for p in stale] == [False, False, False] and fresh.exists()
    assert (run / "last").read_bytes() == b"checkpoint"


@pytest.mark.slow  # 320 frames of real Pong: ~10 s in a full CI run (test_pong_session keeps storing a game)
def test_saved_games_append_up_to_the_capacity(tmp_path):
    from dqn.replay import ReplayBuffer
    from palace import pong
    from palace.pong import BUFFER_FILE, PongSession

    def one_game(frames: int) -> PongSession:
        session = PongSession(mode="play", seed=1, max_frames=frames)
        for _ in range(frames):
            session.hold.press(pong.UP, 0.0)
            session.tick(0.0)
        return session

    first = one_game(200)
    first.save_buffer(tmp_path)
    n1 = len(ReplayBuffer.from_file(tmp_path / BUFFER_FILE))
    second = one_game(120)
    second.save_buffer(tmp_path)
    saved = ReplayBuffer.from_file(tmp_path / BUFFER_FILE)
    n2 = len(second.replay_buffer)
    assert n1 == len(first.replay_buffer) > 0 and n2 > 0
    assert len(saved) == n1 + n2 == second.saved_total  # appended, not replaced
    assert saved.size == pong.BUFFER_CAPACITY
    assert bool((saved.states[n1] == second.replay_buffer.states[0]).all())
    second.save_buffer(tmp_path)  # nothing new since: nothing appended twice
    assert len(ReplayBuffer.from_file(tmp_path / BUFFER_FILE)) == n1 + n2
    first.close()
    second.close()


def test_an_unreadable_saved_buffer_is_never_replaced(tmp_path):
    from dqn.replay import ReplayFileError
    from palace import pong
    from palace.pong import BUFFER_FILE, PongSession

    path = tmp_path / BUFFER_FILE
    path.write_bytes(b"someone's damaged buffer")
    session = PongSession(mode="play", seed=1, max_frames=60)
    for _ in range(60):
        session.hold.press(pong.UP, 0.0)
        session.tick(0.0)
    with pytest.raises(ReplayFileError):
        session.save_buffer(tmp_path)
    assert path.read_bytes() == b"someone's damaged buffer"
    session.close()
    shutil.rmtree(tmp_path, ignore_errors=True)


def test_opening_the_palace_cleans_a_stale_pong_buffer_temp(palace_home):
    stale = palace_home / ".my-pong-buffer.pth.77.0a1b2c3d.tmp"
    fresh = palace_home / ".my-pong-buffer.pth.78.0a1b2c3e.tmp"  # a save under way right now
    for path in (stale, fresh):
        path.write_bytes(b"half a buffer")
    old = time.time() - 7200
    os.utime(stale, (old, old))
    store.connect().close()
    assert not stale.exists() and fresh.exists()
