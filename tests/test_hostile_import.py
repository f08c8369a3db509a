"""Hostile backups for `palace import`: every bad value is one line naming the file and the
place in it, with a non-zero exit, and the review database is left byte-identical."""

from __future__ import annotations

import copy
import json
from datetime import timedelta
from pathlib import Path

import pytest

from palace.cli import main
from palace.content import load_palace
from palace.review import scheduler, store


@pytest.fixture
def base(tmp_path, palace_home):
    """A real backup of two rated prompts, and the database file as bytes once closed."""
    ids = [p.id for p in load_palace().prompts()[:2]]
    conn = store.connect()
    sched = scheduler.make_scheduler(conn)
    start = scheduler.now_utc() - timedelta(days=3)
    for i, prompt_id in enumerate(ids):
        scheduler.rate(conn, sched, prompt_id, 3, answer="a", verdict="right", duration_ms=900,
                       when=start + timedelta(hours=i))
    conn.close()
    assert main(["export", str(tmp_path / "base.json")]) == 0
    document = json.loads((tmp_path / "base.json").read_text(encoding="utf-8"))
    db = palace_home / store.DB_NAME
    return document, db


def _db_bytes(db: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in db.parent.iterdir() if p.name.startswith(db.name)}


def _set(document: dict, where: str, value) -> dict:
    doc = copy.deepcopy(document)
    target = doc
    *parts, last = where.split("/")
    for part in parts:
        target = target[int(part)] if isinstance(target, list) else target[part]
    if isinstance(target, list):
        target[int(last)] = value
    else:
        target[last] = value
    return doc


CASES = [  # (where in the document, the value, words the one-line error must hold)
    ("settings", {"new_limit": "abc"}, "settings.new_limit: 'abc' is not a int"),
    ("settings", {"desired_retention": "2.5"}, "settings.desired_retention: '2.5' is outside"),
    ("settings", ["new_limit", 5], "settings: expected an object of settings"),
    ("settings", {"theme": "dark"}, "settings.theme: unknown setting"),
    ("settings", {"flip": "recall,poetry"}, "settings.flip: 'recall,poetry' is not 'all' or prompt kinds"),
    ("settings", {"flip": 1}, "settings.flip: expected str"),
    ("settings", {"new_limit": 5}, "settings.new_limit: expected str"),
    ("version", "1", "export version '1'"),
    ("version", True, "export version True"),
    ("version", 1.5, "export version 1.5"),
    ("prompt_states/0/stability", 0, "prompt_states[0].stability: 0.0 must be a finite number"),
    ("prompt_states/0/stability", -1.0, "prompt_states[0].stability: -1.0 must be"),
    ("prompt_states/0/difficulty", 11, "prompt_states[0].difficulty: 11.0 must be"),
    ("prompt_states/0/due", "0001-01-01T00:00:00Z", "prompt_states[0].due: '0001-01-01T00:00:00Z' "
                                                   "is outside the years"),
    ("prompt_states/0/due", "tomorrow", "prompt_states[0].due: not a timestamp"),
    ("prompt_states/0/reps", 2**63, "prompt_states[0].reps: expected 0–2147483647"),
    ("prompt_states/0/lapses", -1, "prompt_states[0].lapses: expected 0–2147483647, got -1"),
    ("prompt_states/0/state", 9, "prompt_states[0].state: expected 1–3, got 9"),
    ("prompt_states/0/prompt_id", 123, "prompt_states[0].prompt_id: expected str, got 123"),
    ("prompt_states/0/prompt_id", "", "prompt_states[0].prompt_id: '' is not a prompt id"),
    ("prompt_states", "all of them", "prompt_states: expected list"),
    ("reviews/0/rating", 7, "reviews[0].rating: expected 1–4, got 7"),
    ("reviews/0/duration_ms", -5, "reviews[0].duration_ms: expected 0–"),
    ("reviews/0/reviewed_at", "2199-13-40T00:00:00Z", "reviews[0].reviewed_at: not a timestamp"),
    ("reviews/0/prior_state", "{not json", "reviews[0].prior_state: not the JSON"),
    ("reviews/0/answer", "x" * 30_000, "reviews[0].answer: a text of 30000 characters"),
    ("reviews/0/stability_before", -3, "reviews[0].stability_before: -3.0 must be"),
    ("reviews/0", "a review", "reviews[0]: expected dict"),
]


@pytest.mark.parametrize("where, value, words", CASES, ids=[f"{c[0]}={str(c[1])[:20]}"
                                                             for c in CASES])
def test_a_bad_value_is_one_line_and_changes_nothing(tmp_path, capsys, base, where, value, words):
    document, db = base
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(_set(document, where, value)), encoding="utf-8")
    before, file_before = _db_bytes(db), bad.read_bytes()
    assert main(["import", str(bad)]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith(f"palace: error: {bad}: ") and words in err[0], err[0]
    assert _db_bytes(db) == before  # byte-identical, and no file appeared beside it
    assert bad.read_bytes() == file_before


@pytest.mark.parametrize("text, words", [
    ('{"format": "dqn-palace-reviews", "version": 1, "prompt_states": [], "reviews": [], '
     '"x": NaN}', "NaN is not a number JSON allows"),
    ('{"format": "dqn-palace-reviews", "version": 1, "prompt_states": [{"stability": '
     'Infinity}], "reviews": []}', "Infinity is not a number JSON allows"),
    ('{"format": "dqn-palace-reviews", "version": ' + "9" * 5000 + "}", "digits"),
    ("[" * 100_000 + "]" * 100_000, "nested too deeply"),
    ('{"format": "dqn-palace-reviews", "version": 1, "reviews": [', "not valid JSON"),
    ("\udcff", "cannot read"),
])
def test_json_that_python_reads_badly_is_one_line(tmp_path, capsys, base, text, words):
    _, db = base
    bad = tmp_path / "bad.json"
    bad.write_bytes(text.encode("utf-8", "surrogateescape"))
    before = _db_bytes(db)
    assert main(["import", str(bad)]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(bad) in err[0] and words in err[0], err
    assert _db_bytes(db) == before


def test_unknown_prompt_ids_are_kept_and_reported(tmp_path, capsys, base):
    document, _ = base
    doc = copy.deepcopy(document)
    for item in doc["reviews"] + doc["prompt_states"]:
        item["prompt_id"] = "gone-room.card.p" if item is doc["reviews"][0] or \
            item is doc["prompt_states"][0] else item["prompt_id"]
    path = tmp_path / "odd.json"
    path.write_text(json.dumps(doc), encoding="utf-8")
    assert main(["import", str(path)]) == 0
    captured = capsys.readouterr()
    warning = captured.err.strip().splitlines()
    assert len(warning) == 1 and "1 prompt ids this palace does not know (gone-room.card.p)" \
        in warning[0]
    assert "imported 1 reviews" in captured.out


def test_stats_survive_a_zero_nan_or_negative_stability_in_the_database(capsys, base):
    conn = store.connect()
    ids = [p.id for p in load_palace().prompts()[2:6]]
    now = scheduler.to_text(scheduler.now_utc())
    for prompt_id, stability in zip(ids, (0.0, float("nan"), float("inf"), -2.0), strict=True):
        conn.execute("INSERT INTO prompt_state VALUES (?, 2, NULL, ?, 5.0, ?, ?, 1, 0, ?)",
                     (prompt_id, stability, now, now, now))
    conn.close()
    assert main(["stats"]) == 0
    out = capsys.readouterr().out
    assert "Due today" in out or "due" in out.lower()
