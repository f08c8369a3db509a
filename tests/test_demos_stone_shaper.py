"""Stone Shaper demos and predictions: real schedules, real seeding, real CartPole episodes."""

from __future__ import annotations

import random

import numpy as np
import pytest

from palace.demos.base import DemoParamError, get_demo, room_demos
from palace.demos.blocks import Series, Table, Text

MODULE = "palace.demos.stone_shaper"


def run(name: str, **params: object) -> list:
    return get_demo(f"{MODULE}:{name}").run(**params)


def of(blocks: list, kind: type) -> list:
    return [b for b in blocks if isinstance(b, kind)]


def test_room_has_its_five_demos() -> None:
    names = [d.name for d in room_demos("stone-shaper")]
    assert names == ["epsilon_decay", "discount_table", "seeding", "episode_summary", "shipped_run"]


def test_epsilon_decay_of_the_seed_preset() -> None:
    blocks = run("epsilon_decay")
    curve = of(blocks, Series)[0]
    assert curve.marks == [(4594.0, "floor at episode 4,594")]
    assert len(curve.lines) == 3  # the chosen decay, the formula card's 0.99, a linear line
    straight = curve.lines["linear, same floor episode"]
    middle = curve.x.index(min(curve.x, key=lambda x: abs(x - 2297)))
    assert straight[middle] == pytest.approx(0.995 - (0.995 - 0.1) * curve.x[middle] / 4594)
    assert straight[-1] == pytest.approx(0.1)
    assert curve.lines["decay 0.9995"][-1] == pytest.approx(0.1)
    rows = dict(of(blocks, Table)[0].rows)
    assert rows["0"] == "0.9950" and rows["1,000"] == "0.6034" and rows["5,000"] == "0.1000"
    assert "**4,594**" in of(blocks, Text)[0].markdown


def test_epsilon_decay_with_the_formula_cards_decay() -> None:
    curve = of(run("epsilon_decay", decay="0.99", episodes="300", linear="no"), Series)[0]
    assert curve.marks[0][0] == 229.0
    assert list(curve.lines) == ["decay 0.99"]
    assert curve.lines["decay 0.99"][228] > 0.1 and curve.lines["decay 0.99"][229] == 0.1


def test_epsilon_decay_refuses_a_floor_above_the_start_and_handles_a_zero_floor() -> None:
    with pytest.raises(DemoParamError, match="epsilon_min"):
        run("epsilon_decay", epsilon_start=0.2, epsilon_min=0.5)
    with pytest.raises(DemoParamError, match="decay"):
        run("epsilon_decay", decay=1.5)
    blocks = run("epsilon_decay", epsilon_min=0.0, episodes=100)
    assert of(blocks, Series)[0].marks == []
    assert "never" in of(blocks, Text)[0].markdown


def test_discount_table_has_the_articles_numbers() -> None:
    blocks = run("discount_table")
    rows = {row[0]: row[2] for row in of(blocks, Table)[0].rows}
    assert rows == {1: "99.0 %", 10: "90.4 %", 50: "60.5 %", 100: "36.6 %"}
    curve = of(blocks, Series)[0]
    assert curve.marks == [(69.0, "half its value at n = 69")]
    assert "100.0" in of(blocks, Text)[0].markdown


def test_discount_table_for_another_gamma() -> None:
    blocks = run("discount_table", gamma="0.9", horizon="20")
    rows = {row[0]: row[1] for row in of(blocks, Table)[0].rows}
    assert rows == {1: "0.9000", 10: "0.3487", 20: "0.1216"}
    assert "10.0" in of(blocks, Text)[0].markdown  # 1 / (1 − 0.9)


def test_seeding_same_seed_same_run_and_the_apps_generators_are_left_alone() -> None:
    random.seed(123)
    np.random.seed(123)
    expected = (random.random(), float(np.random.rand()))
    random.seed(123)
    np.random.seed(123)
    blocks = run("seeding")
    assert (random.random(), float(np.random.rand())) == expected
    first, again, other = [row[1:] for row in of(blocks, Table)[0].rows]
    assert first == again
    assert first != other
    assert "**identical**" in of(blocks, Text)[0].markdown


def test_seeding_with_the_same_number_twice() -> None:
    rows = of(run("seeding", seed=5, other_seed=5, actions=10), Table)[0].rows
    assert rows[0][1:] == rows[1][1:] == rows[2][1:]
    assert len(rows[0][1]) == 10 and set(rows[0][1]) <= {"0", "1"}  # one digit per action
    assert len(rows[0][2].split()) == 8  # a batch of 8 distinct slots
    assert len(set(rows[0][2].split())) == 8


@pytest.mark.parametrize("episodes", [6, 2])
def test_episode_summary_records_real_episodes(episodes: int) -> None:
    blocks = run("episode_summary", episodes=episodes)
    rows = of(blocks, Table)[0].rows
    assert [r[0] for r in rows] == list(range(1, episodes + 1))
    for k, (_, length, step_sum, total, trained, _mean_loss, epsilon) in enumerate(rows, start=1):
        assert float(step_sum) == float(total) == float(length)  # CartPole: +1 per step
        assert trained <= length
        assert float(epsilon) == pytest.approx(0.9 ** k, abs=1e-3)
    assert rows[0][4] < rows[0][1]  # no loss before the buffer holds a batch
    rewards = of(blocks, Series)[0]
    assert rewards.lines["total reward"] == [float(r[3]) for r in rows]


def test_predictions_match_the_cards() -> None:
    from palace.predictions import stone_shaper

    assert stone_shaper.epsilon_after_1000() == 0.603
    assert stone_shaper.episodes_to_floor_seed() == 4594
    assert stone_shaper.episodes_to_floor_099() == 229
    assert stone_shaper.actions_differing_same_seed() == 0
    assert stone_shaper.discount_after_50() == 0.605
    assert stone_shaper.fill_transitions_seed() == 10_000
    assert stone_shaper.network_output_shape() == (2, 3)
