"""Export ⇄ import round trip, merging without duplicates, bad backups, the Anki deck, the CLI."""

from __future__ import annotations

import json
import sqlite3
import zipfile
from datetime import timedelta

import pytest
from test_review_fixtures import make_palace

from palace import cli, paths
from palace.errors import PalaceError
from palace.review import flip, scheduler, store
from palace.review.transfer import export_anki, export_json, import_json


def _history(conn) -> tuple[list, list]:
    reviews = [tuple(r) for r in conn.execute(
        "SELECT prompt_id, reviewed_at, rating, answer, verdict, duration_ms, prior_state, "
        "stability_before FROM reviews ORDER BY reviewed_at, prompt_id")]
    states = [tuple(r) for r in conn.execute("SELECT * FROM prompt_state ORDER BY prompt_id")]
    return reviews, states


def _rate_some(conn, prefix: str, n: int = 6) -> None:
    sched = scheduler.make_scheduler(conn)
    start = scheduler.now_utc() - timedelta(days=10)
    for i in range(n):
        scheduler.rate(conn, sched, f"{prefix}.card.{i % 3}", 1 + i % 4, answer=f"ans {i} é🤖",
                       verdict="right", duration_ms=1200 + i, when=start + timedelta(hours=i))


def test_export_import_round_trip_into_a_fresh_home(tmp_path):
    conn = store.connect()
    _rate_some(conn, "a")
    scheduler.set_new_limit(conn, 9)
    flip.save(conn, frozenset({"order", "recall"}))  # a saved `palace review --flip order,recall`
    expected = _history(conn)
    backup = tmp_path / "backup.json"
    assert export_json(conn, backup) == (3, 6)
    conn.close()

    paths.set_data_dir(tmp_path / "other-home")
    fresh = store.connect()
    result = import_json(fresh, backup)
    assert (result.reviews_added, result.reviews_known, result.states_updated) == (6, 0, 3)
    assert _history(fresh) == expected
    assert scheduler.new_limit(fresh) == 9
    assert flip.load(fresh) == frozenset({"order", "recall"})
    again = import_json(fresh, backup)  # importing twice duplicates nothing
    assert (again.reviews_added, again.reviews_known, again.states_updated) == (0, 6, 0)
    assert _history(fresh) == expected


def test_import_merges_with_the_history_already_there(tmp_path):
    conn = store.connect()
    _rate_some(conn, "a")
    backup = tmp_path / "a.json"
    export_json(conn, backup)
    conn.close()
    paths.set_data_dir(tmp_path / "b-home")
    other = store.connect()
    _rate_some(other, "b", n=4)
    import_json(other, backup)
    assert other.execute("SELECT count(*) FROM reviews").fetchone()[0] == 10
    assert other.execute("SELECT count(*) FROM prompt_state").fetchone()[0] == 6


def test_a_bad_backup_is_one_line_error_and_changes_nothing(tmp_path):
    conn = store.connect()
    _rate_some(conn, "a")
    before = _history(conn)
    good = tmp_path / "good.json"
    export_json(conn, good)
    document = json.loads(good.read_text())

    broken = tmp_path / "broken.json"
    broken.write_text('{"format": "dqn-palace-reviews",\n "version": 1,\n oops}')
    with pytest.raises(PalaceError, match=r"broken\.json:3: not valid JSON"):
        import_json(conn, broken)

    document["reviews"][0]["prompt_id"] = "z.new.prompt"  # would be added…
    document["reviews"][3]["rating"] = 7  # …but this one is bad, so nothing is
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(document))
    with pytest.raises(PalaceError, match=r"bad\.json: reviews\[3\]\.rating: expected 1–4"):
        import_json(conn, bad)
    foreign = tmp_path / "foreign.json"
    foreign.write_text("[1, 2, 3]")
    with pytest.raises(PalaceError, match="not a DQN Palace review export"):
        import_json(conn, foreign)
    with pytest.raises(PalaceError, match="cannot read"):
        import_json(conn, tmp_path / "missing.json")
    assert _history(conn) == before


def test_the_anki_deck_is_a_zip_with_a_valid_collection(tmp_path):
    palace = make_palace()
    deck = tmp_path / "palace.apkg"
    assert export_anki(palace, deck) == (len(palace.prompts()), [])
    with zipfile.ZipFile(deck) as archive:
        assert archive.testzip() is None
        assert "collection.anki2" in archive.namelist()
        (tmp_path / "col").write_bytes(archive.read("collection.anki2"))
    col = sqlite3.connect(tmp_path / "col")
    assert col.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    notes = col.execute("SELECT flds, tags FROM notes").fetchall()
    assert len(notes) == len(palace.prompts())
    fields = {n[0].split("\x1f")[4]: (n[0].split("\x1f"), n[1].split()) for n in notes}
    question, answer, story, place, _ = fields["table.hopscotch.skip"][0]
    assert "How many frames" in question and answer == "4"
    assert "robot hops" in story and "Table · Hopscotch" in place
    assert fields["table.hopscotch.skip"][1] == ["table"]
    assert fields["stone.robot.leftfire"][0][1] == "3"  # computed by the real prediction
    assert fields["table.fish.peg84"][0][1] == "fire"
    assert col.execute("SELECT count(*) FROM cards").fetchone()[0] == len(palace.prompts())


def test_cli_export_import_and_stats(tmp_path, capsys):
    conn = store.connect()
    _rate_some(conn, "a")
    conn.close()
    backup = tmp_path / "b.json"
    assert cli.main(["export", str(backup)]) == 0
    assert "wrote 6 reviews of 3 prompts" in capsys.readouterr().out
    assert cli.main(["--data-dir", str(tmp_path / "h2"), "import", str(backup)]) == 0
    assert "imported 6 reviews" in capsys.readouterr().out


def test_cli_refuses_a_foreign_database_in_one_line(palace_home, capsys):
    path = palace_home / store.DB_NAME
    path.write_bytes(b"not a database at all" * 10)
    before = path.read_bytes()
    for argv in (["export", "x.json"], ["review"], ["stats"]):
        assert cli.main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "mv " in err, argv
    assert path.read_bytes() == before


def test_cli_review_and_stats_arguments(palace_home, capsys):
    assert cli.main(["review", "no-such-room"]) == 2
    assert "nothing to review for 'no-such-room'" in capsys.readouterr().err
    assert cli.main(["review", "--new-limit", "-3"]) == 2
    assert "new-prompt limit -3" in capsys.readouterr().err
    assert cli.main(["review", "--retention", "1.2"]) == 2
    assert "desired retention 1.2" in capsys.readouterr().err
    assert cli.main(["stats", "--weeks", "0"]) == 2
    assert cli.main(["stats", "--weeks", "8"]) == 0
    out = capsys.readouterr().out
    assert "Due today: 0" in out and "Mastery per room" in out and "last 8 weeks" in out
    assert cli.main(["export-anki", "deck.zip"]) == 2
    assert ".apkg" in capsys.readouterr().err


def test_anki_export_leaves_out_a_prompt_whose_code_is_broken(tmp_path):
    from dataclasses import replace

    from palace.content import Palace, Prompt

    palace = make_palace()
    room = palace.rooms[1]
    card = room.cards[1]
    broken = Prompt(id=f"{card.id}.broken", card_id=card.id, room_id=room.id, kind="predict",
                    question="?", compute="palace.predictions.no_such_room:nothing")
    card = replace(card, prompts=card.prompts + (broken,))
    room = replace(room, cards=(room.cards[0], card))
    palace = Palace(title=palace.title, rooms=(palace.rooms[0], room))
    count, problems = export_anki(palace, tmp_path / "deck.apkg")
    assert count == len(palace.prompts()) - 1
    assert len(problems) == 1 and problems[0].startswith(f"{broken.id}: cannot be asked")
