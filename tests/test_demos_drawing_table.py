"""Drawing Table demos and predictions, run on the real ALE Pong emulator and the real wrapper."""

from __future__ import annotations

import numpy as np
import pytest

from palace.demos.base import DemoParamError, get_demo, room_demos
from palace.demos.blocks import Image, Table, Text

MODULE = "palace.demos.drawing_table"


def run(name: str, **params: object) -> list:
    return get_demo(f"{MODULE}:{name}").run(**params)


def tables(blocks: list) -> list[Table]:
    return [b for b in blocks if isinstance(b, Table)]


def images(blocks: list) -> list[Image]:
    return [b for b in blocks if isinstance(b, Image)]


def text(blocks: list) -> str:
    return "\n".join(b.markdown for b in blocks if isinstance(b, Text))


def test_room_has_its_five_demos() -> None:
    names = [d.name for d in room_demos("drawing-table")]
    assert names == ["preprocessing_steps", "skip_frames", "frame_stack", "action_space", "reward_signal"]


def test_preprocessing_steps_counts_pixels_of_a_real_frame() -> None:
    blocks = run("preprocessing_steps")
    raw, gray, small = images(blocks)
    assert raw.pixels.shape == (210, 160, 3)
    assert gray.pixels.shape == (210, 160)
    assert small.pixels.shape == (84, 84)
    rows = tables(blocks)[0].rows
    assert [r[2] for r in rows] == ["100,800", "33,600", "7,056"]
    assert [r[1] for r in rows] == ["210×160×3", "1×210×160", "1×84×84"]
    assert rows[2][4] == "−79%"
    # The gray frame really is the truncated channel mean of the raw frame.
    assert np.array_equal(gray.pixels, raw.pixels.astype(np.float32).mean(axis=2).astype(np.uint8))
    assert "79.0%" in text(blocks) and "ball is at row" in text(blocks)


def test_preprocessing_steps_before_the_serve_and_bilinear() -> None:
    nearest = images(run("preprocessing_steps", frame=80))[2].pixels
    blocks = run("preprocessing_steps", frame="80", interpolation="bilinear")
    bilinear = images(blocks)[2].pixels
    assert bilinear.shape == (84, 84)
    assert not np.array_equal(nearest, bilinear)  # bilinear blends neighbours, nearest copies one
    assert "not in play" in text(run("preprocessing_steps", frame=0))


def test_skip_frames_counts_emulator_frames_and_ball_jumps() -> None:
    blocks = run("skip_frames")
    assert len(images(blocks)) == 4
    rows = {r[0]: r for r in tables(blocks)[0].rows}
    assert sorted(rows) == [0, 2, 4, 8]
    assert rows[4][1:4] == [5, 20, 20]  # skip + 1 frames per block, 20 per agent step
    assert rows[0][1:4] == [1, 4, 4]
    jumps = [float(rows[s][4]) for s in (0, 2, 4, 8)]
    assert jumps == sorted(jumps) and jumps[0] < jumps[-1]  # larger skips, larger ball jumps
    assert "20 emulator frames" in text(blocks)


def test_skip_frames_other_values() -> None:
    blocks = run("skip_frames", skip=6, blocks=3)
    assert len(images(blocks)) == 3
    rows = {r[0]: r for r in tables(blocks)[0].rows}
    assert rows[6][1:4] == [7, 21, 28]


def test_frame_stack_reset_padding_and_uint8_trap() -> None:
    blocks = run("frame_stack")
    assert [img.pixels.shape for img in images(blocks)] == [(84, 84)] * 4
    state_table, trap_table = tables(blocks)
    assert "(4, 84, 84) uint8" in state_table.title
    assert any(r[3] not in ("—", "0") for r in state_table.rows)  # the ball moved between slices
    said = text(blocks)
    assert "all four slices equal = True" in said
    assert "reward 1 (padding adds no reward" in said
    correct, bug = trap_table.rows
    assert int(correct[1].replace(",", "")) > 20_000 and correct[2] > 200
    assert bug[1:] == ["0", 0]  # floats in [0, 1) cast to uint8 are all zero


def test_frame_stack_right_after_reset_is_four_copies() -> None:
    blocks = run("frame_stack", steps=0)
    slices = [img.pixels for img in images(blocks)]
    assert all(np.array_equal(slices[0], s) for s in slices[1:])
    assert [r[3] for r in tables(blocks)[0].rows] == ["—", "0", "0", "0"]


def test_action_space_maps_counts_and_fire_check() -> None:
    blocks = run("action_space")
    mapping, counts, fire = tables(blocks)
    assert [r[2] for r in mapping.rows] == [0, 0, 2, 3, 2, 3]
    assert [r[4] for r in mapping.rows] == [0, 0, 2, 1, 2, 1]
    assert sum(r[1] for r in counts.rows) == 1_000
    assert all(250 < r[1] < 420 for r in counts.rows)  # each model action gets about a third
    assert [r[2] for r in fire.rows] == ["yes", "yes", "yes"]  # FIRE never changes the picture
    assert all(len(r[3].split(", ")) == 1 for r in fire.rows)  # one byte of RAM notices the button


def test_action_space_other_values() -> None:
    blocks = run("action_space", draws=10, check_frames=0, seed=3)
    assert sum(r[1] for r in tables(blocks)[1].rows) == 10


def test_reward_signal_of_a_random_agent() -> None:
    from palace.demos.blocks import Series

    for params in ({}, {"steps": 40, "seed": 3}):
        blocks = run("reward_signal", **params)
        series = next(b for b in blocks if isinstance(b, Series))
        steps, frames, won, lost, silent = tables(blocks)[0].rows[0]
        assert steps == params.get("steps", 25) and frames == 20 * steps
        assert won + lost + silent == steps and lost >= 1  # a random agent loses points quickly
        assert set(series.lines["reward"]) <= {-1.0, 0.0, 1.0}
        assert series.lines["running total"][-1] == won - lost
        assert len(series.marks) == won + lost


@pytest.mark.parametrize(("name", "params"), [
    ("skip_frames", {"skip": 13}),
    ("preprocessing_steps", {"interpolation": "bicubic"}),
    ("frame_stack", {"steps": -1}),
    ("action_space", {"draws": "many"}),
    ("reward_signal", {"steps": 61}),
])
def test_bad_values_are_refused_with_a_message(name: str, params: dict) -> None:
    with pytest.raises(DemoParamError, match=next(iter(params))):
        run(name, **params)


def test_predictions_match_the_code() -> None:
    from palace.predictions import drawing_table as p

    assert p.raw_frame_shape() == (210, 160, 3)
    assert p.model_to_env_actions() == (0, 3, 2)
    assert p.frames_per_agent_step() == 20
    assert p.grayscale_shape() == (1, 210, 160)
    assert p.resized_pixel_count() == 7_056
    assert p.reset_state_shape() == (4, 84, 84)
    assert p.normalised_pixel_as_uint8() == 0
    assert p.max_episode_frames() == 108_000


def test_ball_position_on_an_empty_court() -> None:
    from palace.demos.drawing_table import ball_position

    court = np.zeros((210, 160, 3), dtype=np.uint8)
    assert ball_position(court) is None
    court[100:104, 50:52] = 236
    assert ball_position(court) == (101.5, 50.5)
