"""Workshop progress travels with `palace export` / `palace import` (real SQLite, the real CLI):
written, read back, merged without losing a pass, and a malformed entry is one error that
changes nothing."""

from __future__ import annotations

import json
import sqlite3

import pytest

from palace import paths
from palace.cli import main
from palace.errors import PalaceError
from palace.review import store
from palace.review.transfer import export_json, import_json
from palace.workshop.progress import load_progress, next_hint, record_check


def _rows(home) -> list[tuple]:
    raw = sqlite3.connect(home / store.DB_NAME)
    try:
        return raw.execute("SELECT * FROM workshop_progress ORDER BY exercise_id").fetchall()
    finally:
        raw.close()


def test_export_writes_workshop_progress_and_import_reads_it_back(palace_home, tmp_path, capsys):
    record_check("st-sync", False, [1], now=1_700_000_000.0)
    record_check("st-sync", True, [1, 2], now=1_700_000_060.0)
    record_check("dt-resize", False, [], now=1_700_000_100.0)
    next_hint("dt-resize", 3)
    backup = tmp_path / "backup.json"
    assert main(["export", str(backup)]) == 0
    written = json.loads(backup.read_text())["workshop_progress"]
    assert [e["exercise_id"] for e in written] == ["dt-resize", "st-sync"]
    assert written[1]["passed_at"] == 1_700_000_060.0 and written[1]["levels"] == [1, 2]
    before = _rows(palace_home)

    other = tmp_path / "other-home"
    paths.set_data_dir(other)
    assert main(["import", str(backup)]) == 0
    assert "2 workshop exercises' progress added or merged" in capsys.readouterr().out
    assert _rows(other) == before
    progress = load_progress()
    assert progress["st-sync"]["status"] == "passing" and progress["st-sync"]["seconds_to_pass"] == 60.0
    assert progress["dt-resize"]["hints_shown"] == 1
    assert main(["import", str(backup)]) == 0  # twice: nothing changes
    assert "0 workshop exercises' progress" in capsys.readouterr().out
    assert _rows(other) == before


def test_import_merges_keeping_the_earlier_pass_and_this_folder_s_status(palace_home, tmp_path):
    record_check("st-sync", True, [1, 2], now=1_700_000_500.0)  # passed there
    conn = store.connect()
    backup = tmp_path / "there.json"
    export_json(conn, backup)
    conn.close()

    paths.set_data_dir(tmp_path / "here")
    record_check("st-sync", False, [1], now=1_700_000_000.0)  # here: failing, first checked earlier
    record_check("st-sync", False, [1], now=1_700_000_900.0)
    record_check("st-sync", False, [], now=1_700_000_950.0)
    conn = store.connect()
    try:
        result = import_json(conn, backup, known_exercises={"st-sync"})
    finally:
        conn.close()
    assert result.exercises_updated == 1 and result.unknown_exercises == ()
    entry = load_progress()["st-sync"]
    assert entry["status"] == "failing" and entry["levels"] == []  # this folder's file
    assert entry["attempts"] == 3 and entry["failures"] == 3  # the larger counts
    assert entry["first_check"] == 1_700_000_000.0  # the earlier first check
    assert entry["passed_at"] == 1_700_000_500.0 and entry["seconds_to_pass"] == 0.0  # a pass is kept


@pytest.mark.parametrize(("change", "message"), [
    (lambda e: e.update(status="done"), r"workshop_progress\[1\]\.status: expected one of new, failing, passing"),
    (lambda e: e.update(attempts=-1), r"workshop_progress\[1\]\.attempts: expected a whole number"),
    (lambda e: e.update(attempts=True), r"workshop_progress\[1\]\.attempts: expected a whole number"),
    (lambda e: e.update(passed_at=1e300), r"workshop_progress\[1\]\.passed_at: 1e\+300 must be a finite number"),
    (lambda e: e.update(levels=[1, 7]), r"workshop_progress\[1\]\.levels: expected a list of levels 1–3"),
    (lambda e: e.update(exercise_id="../x"), r"workshop_progress\[1\]\.exercise_id: '\.\./x' is not an exercise id"),
    (lambda e: e.update(exercise_id="dt-resize"), r"workshop_progress\[1\]\.exercise_id: 'dt-resize' is listed twice"),
    (lambda e: e.update(passed_at=1_600_000_000.0), r"workshop_progress\[1\]\.passed_at: before its first_check"),
    (lambda e: e.update(secret="x"), r"workshop_progress\[1\]: unknown field 'secret'"),
])
def test_a_malformed_entry_is_one_line_and_nothing_is_stored(palace_home, tmp_path, capsys, change, message):
    record_check("dt-resize", False, [], now=1_700_000_000.0)
    record_check("st-sync", True, [1, 2], now=1_700_000_060.0)
    backup = tmp_path / "backup.json"
    assert main(["export", str(backup)]) == 0
    document = json.loads(backup.read_text())
    document["workshop_progress"][0]["attempts"] = 50  # would be merged…
    change(document["workshop_progress"][1])  # …but this entry is bad, so nothing is
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(document))
    before = _rows(palace_home)
    capsys.readouterr()
    assert main(["import", str(bad)]) != 0
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1, err
    with pytest.raises(PalaceError, match=message):
        conn = store.connect()
        try:
            import_json(conn, bad)
        finally:
            conn.close()
    assert _rows(palace_home) == before


def test_an_export_without_workshop_progress_still_imports(palace_home, tmp_path):
    record_check("st-sync", True, [1], now=1_700_000_000.0)
    old = tmp_path / "old.json"
    old.write_text(json.dumps({"format": "dqn-palace-reviews", "version": 1, "settings": {},
                               "prompt_states": [], "reviews": []}))
    before = _rows(palace_home)
    conn = store.connect()
    try:
        assert import_json(conn, old).exercises_updated == 0
    finally:
        conn.close()
    assert _rows(palace_home) == before


def test_unknown_exercises_are_kept_and_named(palace_home, tmp_path, capsys):
    record_check("gone-exercise", True, [1], now=1_700_000_000.0)
    backup = tmp_path / "backup.json"
    assert main(["export", str(backup)]) == 0
    paths.set_data_dir(tmp_path / "other")
    capsys.readouterr()
    assert main(["import", str(backup)]) == 0
    assert "1 workshop exercises this palace does not know (gone-exercise)" in capsys.readouterr().err
    assert load_progress()["gone-exercise"]["passed_at"] == 1_700_000_000.0
