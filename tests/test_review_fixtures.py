"""A small real palace (two rooms, every prompt kind) shared by the review tests.

Built from palace.content's own dataclasses, so it is exactly what load_palace() returns;
the cloze and predict prompts point at the real dqn code and the real prediction functions.
"""

from __future__ import annotations

from palace.content import Card, Palace, Prompt, Room


def _prompt(card: str, room: str, slug: str, kind: str, question: str, **fields) -> Prompt:
    return Prompt(id=f"{card}.{slug}", card_id=card, room_id=room, kind=kind, question=question,
                  **fields)


def make_palace(extra_recall: int = 0) -> Palace:
    """Room 'table' (recall, choice, order, peg ×2) and room 'stone' (cloze, predict, recall×n)."""
    t, s = "table", "stone"
    hop, fish = "table.hopscotch", "table.fish"
    shaper, robot = "stone.shaper", "stone.robot"
    table_cards = (
        Card(id=hop, room_id=t, object="Hopscotch", concept="Frame skipping",
             story="A robot hops over four squares and lands on the fifth.",
             meaning="Repeat each action for 4 frames.", why="Saves compute.", prompts=(
                 _prompt(hop, t, "skip", "recall", "How many frames are skipped?",
                         answers=("4", "four")),
                 _prompt(hop, t, "which", "choice", "Which frame is kept?",
                         options=("the first", "the last", "a random one"), answer="b"),
                 _prompt(hop, t, "steps", "order", "Order the preprocessing steps.",
                         items=("skip", "grayscale", "resize", "stack")),
             )),
        Card(id=fish, room_id=t, object="Grayscale fish", concept="Grayscale",
             story="A grey fish swims by the fire.", meaning="One channel.", why="Colour adds "
             "little.", prompts=(
                 _prompt(fish, t, "peg84", "peg", "Give a peg word for 84.", number="84",
                         direction="to_word"),
                 _prompt(fish, t, "ear", "peg", "Which number does 'ear' encode?", number="4",
                         direction="to_number"),
             )),
    )
    stone_recalls = tuple(
        _prompt(robot, s, f"extra{i}", "recall", f"Extra question {i}?", answers=(str(i),))
        for i in range(extra_recall))
    stone_cards = (
        Card(id=shaper, room_id=s, object="Old sculptor", concept="Epsilon decay",
             story="The albatross flies away with the ball, then sits.",
             meaning="ε shrinks each episode.", why="Explore less over time.",
             code=("dqn.schedules:exponential_epsilon",), prompts=(
                 _prompt(shaper, s, "cloze", "cloze", "Fill in the decay.",
                         code="dqn.schedules:exponential_epsilon",
                         fragment="epsilon * epsilon_decay"),
                 _prompt(shaper, s, "gamma", "recall", "What is gamma?", answers=("0.99",)),
             )),
        Card(id=robot, room_id=s, object="Robot", concept="Action mapping", story="A robot "
             "points left and fires.", meaning="LEFTFIRE acts as LEFT.", why="Fewer actions.",
             prompts=(
                 _prompt(robot, s, "leftfire", "predict", "map_env_action(5)?",
                         compute="palace.predictions.plumb_line:map_leftfire"),
                 *stone_recalls,
             )),
    )
    return Palace(title="Test palace", rooms=(
        Room(id=t, name="Table", number=1, topic="t", intro="i", cards=table_cards),
        Room(id=s, name="Stone", number=2, topic="s", intro="i", cards=stone_cards),
    ))


def test_the_test_palace_is_well_formed():
    palace = make_palace(extra_recall=2)
    ids = [p.id for p in palace.prompts()]
    assert len(ids) == len(set(ids)) == 10
    assert {p.kind for p in palace.prompts()} == {"recall", "choice", "order", "cloze",
                                                  "predict", "peg"}
    assert palace.card("stone.robot").prompts[0].kind == "predict"
