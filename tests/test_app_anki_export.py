"""`palace export-anki`: one subdeck per room, stories as paragraphs (no <br> inside sentences)."""

from __future__ import annotations

import json
import sqlite3
import zipfile

from test_review_fixtures import make_palace

from palace.content import load_palace
from palace.review.transfer import _anki_paragraphs, anki_deck_name, export_anki


def test_a_wrapped_story_becomes_one_paragraph_and_blank_lines_split_paragraphs():
    text = "RoboCop springs over the\nfour ears & lands <hard>.\n\nThen he\nrests."
    html = _anki_paragraphs(text)
    assert html == "RoboCop springs over the four ears &amp; lands &lt;hard&gt;.<br><br>Then he rests."


def test_every_real_story_reads_without_a_break_inside_a_sentence():
    for card in load_palace().cards():
        html = _anki_paragraphs(card.story)
        for piece in html.split("<br><br>")[:-1]:
            # a paragraph break only after the end of a sentence
            assert piece.rstrip().endswith((".", "!", "?", ":", '"', "”", ")")), (card.id, piece[-40:])
        assert "<br>" not in html.replace("<br><br>", "")


def test_each_room_is_its_own_subdeck(tmp_path):
    palace = make_palace()
    deck = tmp_path / "palace.apkg"
    assert export_anki(palace, deck) == (len(palace.prompts()), [])
    with zipfile.ZipFile(deck) as archive:
        (tmp_path / "col").write_bytes(archive.read("collection.anki2"))
    col = sqlite3.connect(tmp_path / "col")
    decks = json.loads(col.execute("SELECT decks FROM col").fetchone()[0])
    names = {int(deck_id): deck["name"] for deck_id, deck in decks.items()}
    for room in palace.rooms:
        assert anki_deck_name(palace, room) in names.values()
        assert anki_deck_name(palace, room).endswith(f"::{room.number} {room.name}")
    # every note's card sits in the subdeck of its room
    by_room = {room.id: next(i for i, n in names.items() if n == anki_deck_name(palace, room))
               for room in palace.rooms}
    rows = col.execute("SELECT notes.flds, cards.did FROM notes JOIN cards ON cards.nid = notes.id")
    seen = 0
    for fields, deck_id in rows:
        prompt_id = fields.split("\x1f")[4]
        assert deck_id == by_room[palace.prompt(prompt_id).room_id], prompt_id
        seen += 1
    assert seen == len(palace.prompts())
