"""Stone demos and predictions, on real Pong transitions and the real AgentDQN update."""

from __future__ import annotations

import pytest

from palace.demos.base import DemoParamError, get_demo, room_demos
from palace.demos.blocks import Series, Table, Text

MODULE = "palace.demos.stone"


def run(name: str, **params: object) -> list:
    return get_demo(f"{MODULE}:{name}").run(**params)


def of(blocks: list, kind: type) -> list:
    return [b for b in blocks if isinstance(b, kind)]


def summary(blocks: list) -> dict[str, str]:
    return {row[0]: row[1] for row in of(blocks, Table)[0].rows}


def test_room_has_its_five_demos() -> None:
    names = [d.name for d in room_demos("stone")]
    assert names == ["bellman_target", "loss_step", "mse_vs_huber", "target_sync", "overlap_lag"]


@pytest.mark.parametrize("steps,every", [(48, 4), (30, 1)])
def test_overlap_lag_shows_the_acting_copy_one_update_behind(steps: int, every: int) -> None:
    blocks = run("overlap_lag", steps=str(steps), train_every=str(every))
    rows = of(blocks, Table)[0].rows
    # Learning starts after step 8: a training step at every multiple of `every` past it.
    assert [row[0] for row in rows] == [t for t in range(9, steps + 1) if t % every == 0]
    assert [row[1] for row in rows] == list(range(1, len(rows) + 1))  # one update each
    assert all(row[3] == 1 for row in rows)  # the acting copy holds the previous update
    assert "identical weights" in of(blocks, Text)[0].markdown


def test_overlap_prediction_is_zero_differing_weights() -> None:
    from palace.predictions.stone import overlap_weight_differences

    assert overlap_weight_differences() == 0


# the default batch costs ~1 CPU-s: slow (CI runs it); the same rows at batch 3 stay fast
@pytest.mark.parametrize("params", [pytest.param({}, marks=pytest.mark.slow), {"batch_size": "3", "seed": "5"}])
def test_bellman_target_rows_add_up(params: dict) -> None:
    from dqn.config import get_preset

    blocks = run("bellman_target", **params)
    table = of(blocks, Table)[0]
    assert len(table.rows) == int(params.get("batch_size", 6))
    gamma = get_preset("seed").gamma
    assert table.title.endswith(f"γ = {gamma:g}")
    for _, action, r, best, mask, y, y_done in table.rows:
        assert action in ("NOOP", "DOWN", "UP")
        best_value, best_action = best.split()
        assert best_action in ("NOOP", "DOWN", "UP")
        assert float(y) == pytest.approx(float(r) + gamma * float(best_value) * float(mask), abs=1e-3)
        assert float(y_done) == float(r)  # the mask leaves only the reward
    note = of(blocks, Text)[0].markdown
    dog = dict(part.split() for part in note.split(";")[0].removeprefix("Row 0: Q_target(s′, ·) = ").split(", "))
    assert len(dog) == 3  # one Q-value per reduced action, and the max is the one in the table
    assert max(float(v) for v in dog.values()) == pytest.approx(float(table.rows[0][3].split()[0]), abs=1e-3)
    assert "no_grad" in of(blocks, Text)[0].markdown


def test_bellman_target_refuses_a_batch_larger_than_its_bound() -> None:
    with pytest.raises(DemoParamError, match="batch_size"):
        run("bellman_target", batch_size=17)


def test_loss_step_keeps_the_target_frozen_and_reports_every_step() -> None:
    blocks = run("loss_step")
    facts = summary(blocks)
    assert facts["largest change of any Q_target value"] == "0.0e+00"
    curve = of(blocks, Series)[0]
    assert curve.x == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
    assert float(facts["loss before any step"]) == pytest.approx(curve.lines["loss"][0], rel=1e-3)


def test_loss_step_with_sgd_falls_on_the_same_batch() -> None:
    blocks = run("loss_step", optimizer="sgd", learning_rate="0.1", steps="3", loss="huber")
    losses = of(blocks, Series)[0].lines["loss"]
    assert len(losses) == 4
    assert all(later < earlier for earlier, later in zip(losses, losses[1:], strict=False))
    assert "down" in summary(blocks)["after 1 step"]


def test_mse_vs_huber_curves_and_gradients() -> None:
    blocks = run("mse_vs_huber")
    loss, gradient = of(blocks, Series)[:2]
    assert loss.x[0] == -4.0 and loss.x[-1] == 4.0 and len(loss.x) == 41
    assert loss.lines["MSE"][-1] == pytest.approx(16.0)
    assert loss.lines["Huber"][-1] == pytest.approx(3.5)  # |e| − ½ beyond 1
    assert max(abs(g) for g in gradient.lines["Huber gradient"]) == pytest.approx(1.0)
    assert gradient.lines["MSE gradient"][-1] == pytest.approx(8.0)  # 2e
    on_batch = of(blocks, Table)[0].rows[0]
    assert float(on_batch[2]) == pytest.approx(float(on_batch[1]) / 2, rel=1e-2)  # small errors


def test_mse_vs_huber_small_errors_are_half_of_mse() -> None:
    loss = of(run("mse_vs_huber", max_error="0.5", points="5"), Series)[0]
    assert loss.lines["Huber"] == pytest.approx([m / 2 for m in loss.lines["MSE"]])


def test_target_sync_gap_grows_then_resets() -> None:
    from dqn.config import get_preset

    blocks = run("target_sync")
    gap = of(blocks, Series)[0]
    assert [m[0] for m in gap.marks] == [3.0, 6.0]
    values = gap.lines["max |Q_online − Q_target|"]
    assert gap.x[0] == 0.0 and values[0] == 0.0  # the twins start as copies
    for step, value in zip(gap.x[1:], values[1:], strict=True):
        if step % 3 == 0:
            assert value == 0.0
        else:
            assert value > 0.0
    schedule = of(blocks, Table)[0]
    seed, nature = get_preset("seed"), get_preset("nature")
    assert schedule.rows[0][1] == f"episode {seed.target_update_interval}"
    assert schedule.rows[1][3] == f"step {2 * nature.target_update_interval:,}"
    assert schedule.rows[0][2] == f"≈ step {seed.target_update_interval * 156:,}"


def test_target_sync_with_another_interval() -> None:
    gap = of(run("target_sync", train_steps=6, sync_every=5, episode_steps=100), Series)[0]
    assert [m[0] for m in gap.marks] == [5.0]
    assert gap.lines["max |Q_online − Q_target|"][5] == 0.0


def test_predictions_match_the_cards() -> None:
    from palace.predictions import stone

    assert stone.sampled_states_shape() == (8, 4, 84, 84)
    assert stone.one_bellman_target() == 2.98
    assert stone.one_bellman_target_done() == 1.0
    assert stone.discount_after_100() == 0.366
    assert stone.max_next_shape() == (6,)
    assert stone.gathered_shape() == (6, 1)
    assert stone.huber_at_three() == 2.5
    assert stone.target_params_with_grad() == 0
    assert stone.twin_gap_after_sync() == 0.0


def test_demo_calls_do_not_leak_into_each_other() -> None:
    # every call starts from the same twins and a fresh optimizer, even after another optimizer
    before = of(run("loss_step", steps=2), Series)[0].lines["loss"]
    run("loss_step", optimizer="sgd", learning_rate="0.1", steps=2)
    run("target_sync", train_steps=3)
    assert of(run("loss_step", steps=2), Series)[0].lines["loss"] == before
