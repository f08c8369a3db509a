"""Drawing Compass demos and predictions, on the real Network, AgentDQN and real Pong states."""

from __future__ import annotations

import pytest

from palace.demos.base import DemoParamError, get_demo, room_demos
from palace.demos.blocks import Table, Text

MODULE = "palace.demos.drawing_compass"


def run(name: str, **params: object) -> list:
    return get_demo(f"{MODULE}:{name}").run(**params)


def tables(blocks: list) -> list[Table]:
    return [b for b in blocks if isinstance(b, Table)]


def text(blocks: list) -> str:
    return "\n".join(b.markdown for b in blocks if isinstance(b, Text))


def test_room_has_its_five_demos() -> None:
    names = [d.name for d in room_demos("drawing-compass")]
    assert names == ["layer_shapes", "max_argmax_dims", "gather_actions", "relu_and_raw_q", "twin_networks"]


def test_layer_shapes_of_the_nature_network() -> None:
    blocks = run("layer_shapes")
    rows = {r[0]: r for r in tables(blocks)[0].rows}
    assert rows["conv1"][2] == "[1, 32, 20, 20]" and rows["conv1"][3] == "8,224"
    assert rows["conv2"][2] == "[1, 64, 9, 9]"
    assert rows["conv3"][2] == "[1, 64, 7, 7]"
    assert rows["flatten"][2] == "[1, 3136]"
    assert rows["linear1"][3] == "1,606,144"
    assert rows["linear2"][2] == "[1, 3]"
    assert "**1,685,667 parameters**" in text(blocks)


def test_layer_shapes_of_the_old_architecture_on_a_batch() -> None:
    blocks = run("layer_shapes", batch=4, architecture="article-old")
    shapes = [r[2] for r in tables(blocks)[0].rows]
    assert "[4, 128, 78, 78]" in shapes and "[4, 165888]" in shapes and shapes[-1] == "[4, 3]"
    assert "**85,185,251 parameters**" in text(blocks)
    nature = run("layer_shapes", batch=4)
    assert [r[2] for r in tables(nature)[0].rows][-1] == "[4, 3]"


def _q_rows(table: Table) -> list[list[float]]:
    return [[float(v) for v in row[1:]] for row in table.rows]


def test_max_argmax_dims_reduce_the_right_axes() -> None:
    blocks = run("max_argmax_dims")
    q_table, reductions = tables(blocks)
    q = _q_rows(q_table)
    assert len(q) == 6 and all(len(row) == 3 for row in q)
    by_call = {r[0]: r for r in reductions.rows}
    assert [by_call[c][2] for c in ("q.max()", "q.argmax()")] == ["[]", "[]"]
    assert by_call["q.max(dim=0).values"][2] == "[3]"
    assert by_call["q.argmax(dim=1)"][2] == "[6]"
    names = ("NOOP", "DOWN", "UP")
    greedy = [names[max(range(3), key=row.__getitem__)] for row in q]
    assert by_call["q.argmax(dim=1)"][1] == ", ".join(greedy)
    assert float(by_call["q.max()"][1]) == max(max(row) for row in q)


def test_max_argmax_dims_other_batch() -> None:
    q_table, reductions = tables(run("max_argmax_dims", batch=3, seed=5))
    assert len(q_table.rows) == 3
    assert {r[0]: r[2] for r in reductions.rows}["q.max(dim=1).values"] == "[3]"


def test_gather_equals_indexing() -> None:
    for params in ({}, {"batch": 10, "seed": 9}):
        blocks = run("gather_actions", **params)
        picks, shapes = tables(blocks)
        for row in picks.rows:
            q = [float(v) for v in row[1].split()]
            action = int(row[2].split()[0])
            assert float(row[3]) == float(row[4]) == q[action]
        assert "agree: **True**" in text(blocks)
    assert dict((r[0], r[1]) for r in shapes.rows)["actions.unsqueeze(1)"] == "[10, 1]"


def test_relu_zeroes_negatives_and_the_output_stays_raw() -> None:
    for params in ({}, {"batch": 2, "seed": 4}):
        relus, outputs = tables(run("relu_and_raw_q", **params))
        assert [r[0] for r in relus.rows] == ["relu1", "relu2", "relu3", "relu4"]
        for _relu, negatives, zero_share, lowest_in, lowest_out in relus.rows:
            assert int(negatives.split(" of ")[0].replace(",", "")) > 0
            assert float(lowest_in) < 0 and float(lowest_out) == 0.0
            assert 0 < int(zero_share.rstrip("%")) < 100
        assert len(outputs.rows) == params.get("batch", 6)
        for row in outputs.rows:
            assert sum(float(v) for v in row[2].split()) == pytest.approx(1.0, abs=0.002)
        assert any(float(v) < 0 for row in outputs.rows for v in row[1].split())  # raw Q can be < 0


def test_twin_networks_equal_apart_equal() -> None:
    blocks = run("twin_networks")
    stages, who = tables(blocks)
    gaps = [float(r[1]) for r in stages.rows]
    assert gaps[0] == 0.0 and gaps[1] > 0.0 and gaps[2] == 0.0
    assert stages.rows[1][3] == stages.rows[0][3]  # the step left q_target's Q-values alone
    assert stages.rows[1][2] != stages.rows[0][2]  # and moved q_online's
    assert stages.rows[2][3] == stages.rows[1][2]  # the sync copied the brain
    rows = {r[0]: r for r in who.rows}
    assert rows["mode"][1:] == ["train", "eval"]
    assert rows["tensors with requires_grad"][1:] == [10, 0]
    assert rows["optimizer"][1] == "RMSprop"


def test_twin_networks_first_step_is_ten_learning_rates() -> None:
    stages = tables(run("twin_networks", learning_rate="0.001", batch=8))[0]
    assert float(stages.rows[1][1]) == pytest.approx(0.01, rel=0.01)


@pytest.mark.parametrize(("name", "params"), [
    ("layer_shapes", {"architecture": "resnet"}),
    ("layer_shapes", {"batch": 0}),
    ("max_argmax_dims", {"batch": 17}),
    ("twin_networks", {"learning_rate": 0.5}),
])
def test_bad_values_are_refused_with_a_message(name: str, params: dict) -> None:
    with pytest.raises(DemoParamError, match=next(iter(params))):
        run(name, **params)


def test_predictions_match_the_code() -> None:
    from palace.predictions import drawing_compass as p

    assert p.network_output_shape() == (6, 3)
    assert p.flatten_size() == 3_136
    assert p.conv1_output_shape() == (1, 32, 20, 20)
    assert p.total_parameters() == 1_685_667
    assert p.unsqueeze0_shape() == (1, 4, 84, 84)
    assert p.unsqueeze1_shape() == (4, 1, 84, 84)
    assert p.argmax_dim1_shape() == (6,)
    assert p.max_dim0_shape() == (3,)
    assert p.gather_shape() == (6, 1)
    assert p.target_trainable_tensors() == 0
    assert p.rmsprop_first_step() == pytest.approx(0.0025, rel=0.01)
    assert p.old_network_parameters() == 85_185_251


def test_static_sizing_agrees_with_a_real_forward() -> None:
    # The old architecture is sized without a forward pass; the same sizing applied to the real
    # Nature network must reproduce what its real forward hooks record.
    import torch

    from palace.demos.drawing_compass import _layer_rows, seeded_network, static_layer_rows

    net = seeded_network(0)
    assert static_layer_rows(net, 2) == _layer_rows(net, torch.zeros(2, 4, 84, 84))
