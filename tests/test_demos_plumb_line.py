"""Plumb Line demos and predictions, run on the real dqn code (real Pong, real buffers, real agent)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from palace.demos.base import DemoParamError, get_demo, room_demos
from palace.demos.blocks import Image, Series, Table, Text
from palace.predictions import plumb_line as predictions

ROOM = "palace.demos.plumb_line"


def run(name: str, **params):
    return get_demo(f"{ROOM}:{name}").run(**params)


def text_of(blocks) -> str:
    return "\n".join(b.markdown for b in blocks if isinstance(b, Text))


def table(blocks, index: int = 0) -> Table:
    return [b for b in blocks if isinstance(b, Table)][index]


def test_room_has_its_nine_demos_in_order():
    names = [d.name for d in room_demos("plumb-line")]
    assert names == ["epsilon_greedy_counts", "buffer_memory", "sampling_speed", "binary_buffer",
                     "experience_tuple", "fill_buffer", "correlation", "frame_buffer", "your_buffer"]


@pytest.mark.slow
def test_importing_is_cheap_and_a_pong_demo_prints_nothing():
    # One fresh interpreter: importing loads no torch/gym; running a Pong demo writes nothing
    # to the terminal (ALE's banner would scribble over the TUI).
    code = ("import sys, palace.demos.plumb_line, palace.predictions.plumb_line\n"
            "heavy = sorted(m for m in ('torch', 'gymnasium', 'ale_py') if m in sys.modules)\n"
            "from palace.demos.base import get_demo\n"
            "get_demo('palace.demos.plumb_line:experience_tuple').run()\n"
            "sys.stderr.write(repr(heavy))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stderr == "[]"
    assert out.stdout == ""


# ---------------------------------------------------------------- epsilon_greedy_counts


@pytest.mark.slow  # ~1.2 CPU-s (1000 draws on real Pong states); the extremes test of the same demo stays fast
def test_epsilon_greedy_default_splits_draws_and_greedy_picks_the_argmax():
    blocks = run("epsilon_greedy_counts")
    rows = {row[0]: row for row in table(blocks).rows}
    random_total, greedy_total = rows["total"][1], rows["total"][2]
    assert random_total + greedy_total == 1000
    assert 0.85 < random_total / 1000 < 0.95  # ε = 0.9
    # Every greedy pick is the one action with the largest Q-value; random picks hit all three.
    q = {name: float(rows[name][4]) for name in ("NOOP", "DOWN", "UP")}
    best = max(q, key=q.get)
    assert rows[best][2] == greedy_total
    assert all(rows[name][2] == 0 for name in q if name != best)
    assert all(rows[name][1] > 150 for name in q)
    assert f"**{best}**" in text_of(blocks)


def test_epsilon_greedy_extremes_and_reproducibility():
    all_random = run("epsilon_greedy_counts", epsilon=1.0, draws=300, seed=3)
    assert table(all_random).rows[-1][1:3] == [300, 0]
    never_random = run("epsilon_greedy_counts", epsilon="0", draws=40)
    assert table(never_random).rows[-1][1:3] == [0, 40]
    again = run("epsilon_greedy_counts", epsilon=1.0, draws=300, seed=3)
    assert table(again).rows == table(all_random).rows


def test_epsilon_out_of_range_is_refused_with_its_bounds():
    with pytest.raises(DemoParamError, match=r"epsilon = 1.5 is out of range: expected float in \[0, 1\]"):
        run("epsilon_greedy_counts", epsilon=1.5)


# ---------------------------------------------------------------- buffer_memory


def test_buffer_memory_measures_the_article_arithmetic():
    blocks = run("buffer_memory")
    rows = {row[0]: row[1:] for row in table(blocks).rows}
    assert rows["states"] == ["28.2 kB", "112.9 kB"]  # 28,224 B vs 112,896 B
    assert rows["rewards"] == ["4 B", "4 B"]  # rewards stay float32 in both
    assert rows["one transition"] == ["56.5 kB", "225.8 kB"]  # 2·28,224 + 1 + 4 + 1
    assert rows["50,000 transitions"] == ["2.82 GB", "11.29 GB"]
    text = text_of(blocks)
    assert "**7,056 B** as uint8, **28,224 B** as float32" in text
    assert "saves **75.0%**" in text
    assert "batch max 1 (torch.float32)" in text and "keep max 255 (torch.uint8)" in text


def test_buffer_memory_for_one_frame_and_a_small_buffer():
    blocks = run("buffer_memory", buffer_size=1000, frames=1)
    rows = {row[0]: row[1:] for row in table(blocks).rows}
    assert rows["states"] == ["7,056 B", "28.2 kB"]
    assert rows["1,000 transitions"] == ["14.12 MB", "56.45 MB"]  # (2·7,056 + 6) B and (2·28,224 + 6) B, times 1,000


def test_bytes_per_transition_prediction_is_measured():
    assert predictions.bytes_per_transition() == 2 * 28_224 + 1 + 4 + 1


# ---------------------------------------------------------------- sampling_speed


def test_sampling_speed_compares_both_buffers_and_shows_the_deque_walk():
    blocks = run("sampling_speed", repeats=3)
    rows = table(blocks).rows
    assert [r[0] for r in rows] == ["ReplayBuffer.sample_batch", "same tensors, tensor[index]",
                                    "deque + torch.stack"]
    # sample_batch gathers with index_select (its _gather), not fancy indexing.
    assert rows[0][2].startswith("index_select") and "fancy" in rows[1][2]
    assert all(r[1].endswith(" ms") for r in rows)
    series = next(b for b in blocks if isinstance(b, Series))
    assert series.x == [1_000.0, 10_000.0, 100_000.0, 1_000_000.0]
    # A middle element of a million-long deque is hundreds of blocks away; a tensor slot is not.
    assert series.lines["deque"][-1] > 5 * series.lines["tensor"][-1]
    assert series.lines["deque"][-1] > series.lines["deque"][0]


def test_sampling_speed_small_buffer_and_bounds():
    blocks = run("sampling_speed", buffer_size=100, batch_size=8, repeats=1)
    assert "A batch of 8 from 100 Pong transitions" == table(blocks).title
    with pytest.raises(DemoParamError, match="buffer_size"):
        run("sampling_speed", buffer_size=5_000_000)


# ---------------------------------------------------------------- binary_buffer


@pytest.mark.slow  # ~0.7 CPU-s; the same demo's 50/50 batch at other values stays fast
def test_binary_buffer_forces_half_a_batch_of_wins():
    blocks = run("binary_buffer")
    rows = {row[0]: row for row in table(blocks).rows}
    assert rows["BinaryReplayBuffer (50/50)"][1:] == ["16.00", "50.0%"]
    from palace.demos.plumb_line import rewarding_shares

    shares = rewarding_shares(2000, 0.02, 0.02, 32, 50, seed=0)
    assert shares["binary"] == 0.5
    # The uniform buffer mirrors the stream: a few percent, nowhere near a half.
    assert abs(shares["plain"] - shares["natural"]) < 0.02
    assert shares["win_side"] == shares["wins"]
    assert shares["win_side"] + shares["other_side"] == 2000


def test_binary_buffer_other_values_and_too_few_wins():
    blocks = run("binary_buffer", win_rate=0.1, batch_size=16, batches=5)
    rows = {row[0]: row for row in table(blocks).rows}
    assert rows["BinaryReplayBuffer (50/50)"][1] == "8.00"
    with pytest.raises(DemoParamError, match="win_rate"):
        run("binary_buffer", win_rate=0.001, stream_length=200)


def test_binary_prediction_counts_wins_in_one_batch():
    assert predictions.binary_wins_in_batch() == 16


# ---------------------------------------------------------------- experience_tuple


def test_experience_tuple_from_real_pong():
    blocks = run("experience_tuple")
    rows = {row[0]: row[1:] for row in table(blocks).rows}
    assert rows["s (state)"][0] == "(4, 84, 84) torch.uint8"
    assert rows["s (state)"][1].startswith("(1, 4, 84, 84) torch.float32")
    assert rows["a (action)"][0] == "env 2 = RIGHT"  # UP is env RIGHT
    assert "model index 2 (torch.int64)" in rows["a (action)"][1]
    assert rows["done"][0] == "False"
    image = next(b for b in blocks if isinstance(b, Image))
    assert image.pixels.shape == (2 * 84, 4 * 84) and image.pixels.dtype == np.uint8
    assert image.pixels.max() > image.pixels.min()  # real frames, not zeros


def test_experience_tuple_down_maps_back_and_bad_action_is_refused():
    blocks = run("experience_tuple", action="DOWN", seed=7)
    rows = {row[0]: row[1:] for row in table(blocks).rows}
    assert rows["a (action)"][0] == "env 3 = LEFT"
    assert "map_env2model(3) = 1" in rows["a (action)"][1]
    with pytest.raises(DemoParamError, match="action = 'FIRE' is not one of: NOOP, DOWN, UP"):
        run("experience_tuple", action="FIRE")


# ---------------------------------------------------------------- fill_buffer


def test_fill_buffer_stores_the_percent_of_capacity_from_real_pong():
    blocks = run("fill_buffer")
    text = text_of(blocks)
    assert "stored **40 transitions** (int(200 × 20 / 100))" in text
    assert "False before, **True** after" in text
    rows = table(blocks).rows
    assert [r[0] for r in rows] == ["NOOP", "DOWN", "UP"]
    assert sum(r[1] for r in rows) == 40
    assert all(r[1] > 0 for r in rows)  # random play tries every action


def test_fill_buffer_zero_percent_and_bounds():
    blocks = run("fill_buffer", percent=0, buffer_size=10)
    assert "stored **0 transitions**" in text_of(blocks)
    with pytest.raises(DemoParamError, match="percent"):
        run("fill_buffer", percent=120)


# ---------------------------------------------------------------- correlation


@pytest.mark.slow  # ~2 CPU-s of real Pong (the correlation demo's small-batch test stays fast)
def test_correlation_consecutive_batches_are_alike_random_ones_are_not():
    blocks = run("correlation")
    rows = table(blocks).rows
    consecutive, random_batch = float(rows[0][1]), float(rows[1][1])
    assert consecutive > random_batch + 0.1  # real Pong: neighbours look alike
    assert abs(random_batch) < 0.1
    assert rows[0][2] == "32" and int(rows[1][2]) > 100  # the random batch spans the memory
    series = next(b for b in blocks if isinstance(b, Series))
    by_lag = series.lines["s_t vs s_t+lag"]
    assert len(by_lag) == 30 and by_lag[0] > by_lag[-1] + 0.1


def test_correlation_small_batch_and_bounds():
    blocks = run("correlation", batch_size=4, seed=9)
    assert table(blocks).columns[0] == "batch of 4"
    with pytest.raises(DemoParamError, match="batch_size"):
        run("correlation", batch_size=1)


# ---------------------------------------------------------------- predictions


@pytest.mark.parametrize(("name", "expected"), [
    ("map_leftfire", 3),
    ("model_index_one_to_env", 3),
    ("env_three_to_model", 1),
    ("len_after_wrap", 5),
    ("distinct_in_batch", 32),
    ("fresh_states_shape", (10, 4, 84, 84)),
    ("stored_max_after_sampling", 255),
    ("greedy_q_shape", (1, 3)),
    ("pong_state_shape", (4, 84, 84)),
    ("env_actions_reduced_to_noop", 2),
    ("fill_twenty_percent", 40),
])
def test_predictions(name, expected):
    assert getattr(predictions, name)() == expected


def test_frame_buffer_demo_measures_both_buffers_and_rebuilds_the_real_state():
    blocks = get_demo("palace.demos.plumb_line:frame_buffer").run(steps=20)
    table = next(b for b in blocks if isinstance(b, Table))
    assert table.rows[0][1] == "56,454" and table.rows[1][1] == "7,064"
    image = next(b for b in blocks if isinstance(b, Image))
    assert image.pixels.shape == (84, 336)
    assert image.caption.endswith("True")


def test_your_buffer_shows_the_learners_own_transitions(palace_home):
    import torch

    from dqn.actions import map_env2model
    from dqn.replay import Experience, ReplayBuffer
    from palace.pong import BUFFER_FILE

    demo_ = get_demo("palace.demos.plumb_line:your_buffer")
    assert "not played yet" in demo_.run()[0].markdown
    buffer = ReplayBuffer(50, (4, 84, 84), 4, map_env2model=map_env2model, seed=0)
    state = torch.zeros((4, 84, 84), dtype=torch.uint8)
    for i in range(12):
        buffer.store(Experience(state, 2, 1.0 if i == 3 else 0.0, state, False))
    buffer.save(palace_home / BUFFER_FILE)
    blocks = demo_.run(batch_size=4)
    assert "**12** of your transitions" in blocks[0].markdown and "scored 1 points" in blocks[0].markdown
    table = next(b for b in blocks if isinstance(b, Table))
    assert len(table.rows) == 4 and {row[1] for row in table.rows} == {"UP"}
    with pytest.raises(DemoParamError, match="holds only 12"):
        demo_.run(batch_size=20)
