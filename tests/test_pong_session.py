"""Pong on real ALE: keys become actions, the paddle moves, the agent's view and Q-values are real."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import torch
from pong_agents import paddle_y

from dqn.replay import ReplayBuffer
from palace.pong import DOWN, NOOP, UP, ActionHold, PongSession, load_pong_agent


def test_a_tap_plays_its_action_for_a_few_frames_then_falls_back_to_noop():
    hold = ActionHold(tap_frames=2, repeat_hold=0.08)
    hold.press(UP, now=10.0)
    assert [hold.current(10.0) for _ in range(4)] == [UP, UP, NOOP, NOOP]
    hold.press(UP, now=10.5)  # a second tap, not a repeat: again two frames only
    assert [hold.current(10.5) for _ in range(3)] == [UP, UP, NOOP]


def test_auto_repeat_keeps_the_action_continuous_and_the_other_key_switches_at_once():
    hold = ActionHold(tap_frames=2, repeat_hold=0.08)
    hold.press(UP, now=0.0)
    # the terminal's auto-repeat: after its delay, a repeat every 1/30 s
    for t in [0.5 + k / 30 for k in range(10)]:
        hold.press(UP, now=t)
        for frame in range(2):
            assert hold.current(t + frame / 60) == UP
    last = 0.5 + 9 / 30
    assert hold.current(last + 0.07) == UP and hold.current(last + 0.09) == NOOP
    hold.press(DOWN, now=2.0)
    assert hold.current(2.0) == DOWN


def test_bad_hold_settings_are_refused():
    with pytest.raises(ValueError, match="hold times"):
        ActionHold(repeat_hold=0.0)
    with pytest.raises(ValueError, match="tap_frames"):
        ActionHold(tap_frames=0)


def _paddle_path(events: list[float], seconds: float) -> list[int]:
    """Our paddle's RAM y at each drawn frame (32/s) of a real game, UP pressed at `events`."""
    game = PongSession(seed=0, record=False, draw_fps=32)
    try:
        now = 100.0
        for _ in range(40):  # park the paddle at the bottom, so UP has the whole court
            game.hold.press(DOWN, now)
            game.tick(now)
            now += 1 / 32
        game.hold.release()
        for _ in range(40):
            game.tick(now)
            now += 1 / 32
        path, start, pending = [], now, sorted(events)
        while now < start + seconds:
            while pending and pending[0] <= now - start:
                game.hold.press(UP, now)
                pending.pop(0)
            game.tick(now)
            path.append(paddle_y(game))
            now += 1 / 32
        return path
    finally:
        game.close()


@pytest.mark.slow  # ~1.5 CPU-s of real Pong (w/s moving the paddle and the hold tests stay fast)
def test_a_tap_moves_the_paddle_a_few_pixels_and_a_held_key_moves_it_steadily():
    tap = _paddle_path([0.0], 0.8)
    assert 3 <= tap[0] - tap[-1] <= 20, f"a tap moved {tap[0] - tap[-1]} px of the 165 px court"
    held = _paddle_path([0.0] + [0.5 + k / 30 for k in range(10)], 1.0)
    moves = [a - b for a, b in zip(held, held[1:], strict=False)]
    repeats = moves[18:26]  # 0.56–0.81 s: the auto-repeat stream
    assert all(m > 0 for m in repeats), f"a held key stalls: {moves}"
    assert sum(repeats) > 40


@pytest.fixture(scope="module")
def session():
    game = PongSession(seed=0, record=True)
    yield game
    game.close()


def play(game: PongSession, action: int, ticks: int) -> None:
    now = 1000.0
    for _ in range(ticks):
        if action != NOOP:
            game.hold.press(action, now)
        game.tick(now)
        now += 1 / 30


def test_w_moves_our_paddle_up_and_s_moves_it_down(session):
    session.reset()
    start = paddle_y(session)
    play(session, UP, 20)
    assert session.last_action == UP
    high = paddle_y(session)
    assert high < start - 20  # smaller RAM y is higher on screen
    play(session, DOWN, 30)
    assert session.last_action == DOWN
    assert paddle_y(session) > high + 40


def test_no_key_sends_noop(session):
    session.reset()
    session.hold.release()
    play(session, NOOP, 5)
    assert session.last_action == NOOP


def test_the_side_panel_state_is_the_articles_preprocessing_of_the_live_frames(session):
    session.reset()
    play(session, UP, 15)  # 30 frames: six kept frames (every 5th)
    state = session.state
    assert state.shape == (4, 84, 84) and state.dtype == np.uint8
    wrapper = session.view._wrapper
    expected_newest = wrapper._resize_frame(wrapper._grayscale_frame(session.frame))[0].numpy()
    assert np.array_equal(state[-1], expected_newest)  # frame 30 is a kept one
    assert not np.array_equal(state[0], state[-1])  # the stack spans time


def test_q_values_come_from_the_loaded_network(session):
    session.reset()
    play(session, NOOP, 10)
    with torch.inference_mode():
        x = torch.from_numpy(session.state).float().div(255).unsqueeze(0)
        expected = session._network(x)[0].numpy()
    assert session.q_values.shape == (3,)
    assert np.allclose(session.q_values, expected)


def test_a_game_ends_with_game_over_and_restart_clears_it():
    game = PongSession(seed=1, max_frames=40, record=False)
    for _ in range(30):
        tick = game.tick(0.0)
    assert tick.game_over and game.frame_number == 40
    frames = game.frame_number
    game.tick(0.0)
    assert game.frame_number == frames  # nothing runs after game over
    game.reset()
    assert not game.game_over and game.frame_number == 0
    game.close()


def test_a_game_plays_the_frames_of_a_seeded_reset_and_a_restart_replays_them():
    # PongSession resets the emulator without its seed (a seeded reset reloads the ROM): the
    # frames must still be exactly those of gymnasium's seeded reset, game after game.
    import gymnasium as gym

    game = PongSession(seed=4, record=False, draw_fps=60)  # one emulator frame per tick
    reference = gym.make("PongNoFrameskip-v4")
    try:
        games = []
        for _ in range(2):
            frames, actions, now = [game.frame], [], 0.0
            for k in range(240):  # the ball is served, our paddle goes up then down
                game.hold.press((UP, DOWN)[k // 40 % 2], now)
                game.tick(now)
                frames.append(game.frame)
                actions.append(game.last_action)
                now += 1 / 60
            games.append(frames)
            game.reset()
        assert game.frame_number == 0 and set(actions) == {UP, DOWN}
        expected = [reference.reset(seed=4)[0]] + [reference.step(a)[0] for a in actions]
        assert all(np.array_equal(a, b) for a, b in zip(games[0], expected, strict=True))
        assert all(np.array_equal(a, b) for a, b in zip(games[1], games[0], strict=True))
        assert not np.array_equal(games[0][0], games[0][-1])  # the game moved on
    finally:
        game.close()
        reference.close()


def test_your_play_is_stored_as_experience(session, tmp_path):
    session.reset()
    play(session, UP, 30)
    buffer = session.replay_buffer
    assert buffer is not None and len(buffer) >= 10
    path = session.save_buffer(tmp_path)
    loaded = ReplayBuffer.from_file(path)
    assert len(loaded) == len(buffer)
    assert loaded.states.shape[1:] == (4, 84, 84)
    assert int(loaded.actions[len(loaded) - 1]) == UP


def test_watch_mode_with_no_checkpoint_plays_a_random_policy():
    game = PongSession(mode="watch", seed=3, record=False)
    actions = set()
    for _ in range(120):
        game.tick(0.0)
        actions.add(game.last_action)
    assert actions <= {NOOP, UP, DOWN} and len(actions) >= 2
    assert game.replay_buffer is None
    game.close()


@pytest.mark.slow  # a `palace play` process start-up
def test_a_broken_checkpoint_is_refused_in_one_line(tmp_path):
    from dqn.checkpoint import CheckpointError

    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"\x00not a checkpoint")
    with pytest.raises(CheckpointError):
        load_pong_agent(junk)
    result = subprocess.run([sys.executable, "-m", "palace", "play", "--agent", str(junk)],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("palace: error:") and "junk.pt" in lines[0]


@pytest.mark.slow  # a `palace watch` process start-up
def test_absurd_cli_values_are_refused():
    result = subprocess.run([sys.executable, "-m", "palace", "watch", "--epsilon", "3"],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and "--epsilon 3 is outside 0..1" in result.stderr


# ---- agents of either pipeline ----

def test_the_atari_view_builds_the_same_states_as_gymnasiums_wrappers():
    """An agent trained on the atari pipeline is shown the states AtariPreprocessing +
    FrameStackObservation would have given it, from the frames the screen emulates one by one."""
    import gymnasium as gym

    from dqn.envs import register_ale
    from palace.pong_views import AtariView

    register_ale()
    wrapped = gym.wrappers.FrameStackObservation(gym.wrappers.AtariPreprocessing(
        gym.make("PongNoFrameskip-v4", frameskip=1), noop_max=0, frame_skip=4, screen_size=84,
        grayscale_obs=True, terminal_on_life_loss=False, scale_obs=False), stack_size=4)
    raw = gym.make("PongNoFrameskip-v4")
    try:
        expected, _ = wrapped.reset(seed=5)
        frame, _ = raw.reset(seed=5)
        view = AtariView(raw.unwrapped.ale)
        assert np.array_equal(np.asarray(expected), view.reset(frame))
        rng, frame_number, differing = np.random.default_rng(0), 0, 0
        for _ in range(150):  # the ball is served and bounces: the states change
            action = int(rng.integers(6))
            expected, *_ = wrapped.step(action)
            states = []
            for _ in range(4):
                frame, *_ = raw.step(action)
                frame_number += 1
                states.append(view.after_frame(frame, frame_number, False))
            assert states[:3] == [None] * 3, "a new state before the skip was over"
            assert np.array_equal(np.asarray(expected), states[3])
            differing += int(not np.array_equal(states[3][-1], states[3][-2]))
        assert differing > 50
    finally:
        wrapped.close()
        raw.close()


@pytest.mark.slow  # ~1.5 CPU-s of real Pong (the Atari view test stays fast)
def test_a_six_action_atari_agent_plays_with_its_own_actions_and_a_decision_every_4_frames(tmp_path):
    from pong_agents import pong_agent_file

    agent = load_pong_agent(pong_agent_file(tmp_path, "pong"))
    game = PongSession(mode="watch", agent=agent, epsilon=1.0, seed=2, record=False)
    try:
        assert game.view.decision_period == 4 and len(game.q_values) == 6
        assert game.frame_number == 0 and game.env.unwrapped.ale.getEpisodeFrameNumber() > 0, \
            "no no-op start"
        actions = set()
        for _ in range(200):
            tick = game.tick(0.0)
            actions.add(tick.action)
        # every env action the 6-action agent can pick comes up at ε = 1 ...
        assert actions == set(range(6))
        assert tick.q_names == ("NOOP", "FIRE", "UP", "DOWN", "UP+FIRE", "DOWN+FIRE")
        assert tick.greedy in tick.q_names
        # ... and each is held for exactly the 4 frames of one skip
        sent = game.actions_sent
        assert sum(sent.values()) == game.frame_number and game.frame_number % 4 == 0
    finally:
        game.close()
        agent.close()


@pytest.mark.slow  # ~1.8 CPU-s of real Pong (storing your play stays fast)
def test_playing_beside_an_atari_agent_still_records_your_game_the_articles_way(tmp_path):
    from pong_agents import pong_agent_file

    agent = load_pong_agent(pong_agent_file(tmp_path, "pong"))
    game = PongSession(mode="play", agent=agent, seed=0, record=True)
    try:
        for _ in range(60):
            game.hold.press(UP, 0.0)
            game.tick(0.0)
        assert len(game.q_values) == 6  # the agent's Q-values, on its own view
        buffer = game.replay_buffer
        assert buffer is not None and len(buffer) == game.frame_number // 5
        assert set(np.unique(buffer.actions[:len(buffer)])) <= {0, 1, 2}  # 3 model actions
    finally:
        game.close()
        agent.close()


def test_a_cartpole_agent_is_not_a_pong_player(tmp_path):
    from dqn.agent import AgentDQN
    from dqn.checkpoint import CheckpointError, save_weights
    from dqn.config import get_preset

    config = get_preset("cartpole")
    agent = AgentDQN(config, obs_shape=(4,), n_actions=2)
    path = save_weights(tmp_path / "cartpole.pt", agent, config, (4,), 2)
    agent.close()
    with pytest.raises(CheckpointError, match="observations"):
        load_pong_agent(path)


def test_without_a_shipped_agent_watch_says_what_to_do(monkeypatch, tmp_path, capsys):
    import palace.pong
    from palace.cli import main

    monkeypatch.setattr(palace.pong, "SHIPPED_AGENT", tmp_path / "missing.pt")
    assert main(["watch"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing.pt" in err[0] and "--random" in err[0]
    assert main(["watch", "--random", str(tmp_path / "x.pt")]) == 2
    assert "--random plays without an agent" in capsys.readouterr().err
