"""The Pong agent that ships with the palace: small, safe to load, installed with the wheel, and
it beats Pong's built-in player.

(bench/ship_pong.py --ship replaces the agent; these tests stay and check whichever ships.)
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


def test_the_shipped_agent_is_a_small_half_precision_weights_only_file():
    import torch

    from dqn.checkpoint import load_checkpoint
    from palace.pong import SHIPPED_AGENT, load_pong_agent

    assert SHIPPED_AGENT.stat().st_size <= 8 * 1024 * 1024
    payload = load_checkpoint(SHIPPED_AGENT)  # torch.load(weights_only=True) inside
    assert payload["contents"] == "weights"
    weights = payload["agent"]["q_online"]
    assert all(t.dtype == torch.float16 for t in weights.values() if t.is_floating_point())
    agent = load_pong_agent(SHIPPED_AGENT)
    try:
        assert agent.n_actions == 6 and agent.config.pipeline == "atari"
        assert agent.config.preset == "pong"
    finally:
        agent.close()


def test_the_shipped_run_files_describe_the_shipped_agent():
    import json

    from palace.pong import SHIPPED_AGENT
    from palace.shipped import RUN_DIR, shipped_summary

    summary = shipped_summary()
    # The best evaluation: above 0, it beats the built-in player on average (the +18 target
    # and where each evaluation stands are in docs/RESULTS.md).
    assert summary is not None and summary.eval_mean > 0
    config = json.loads((RUN_DIR / "config.json").read_text(encoding="utf-8"))
    from dqn.checkpoint import load_checkpoint

    shipped = load_checkpoint(SHIPPED_AGENT)
    assert shipped["config"] == config  # the agent is the run's, settings and all
    assert shipped["step"] == summary.eval_step  # ... and its best evaluation's checkpoint
    assert (RUN_DIR / "metrics.png").stat().st_size > 10_000


@pytest.mark.slow  # a whole game of Pong: 15 CPU-s, ~17 s in a CI run (the format tests stay fast)
def test_the_shipped_agent_wins_a_seeded_game():
    """One game on the evaluation protocol (ε = 0.05, no-op starts), seed 0: it scores more
    points than the computer."""
    from dqn.envs import make_env
    from dqn.training import evaluate
    from palace.pong import SHIPPED_AGENT, load_pong_agent

    agent = load_pong_agent(SHIPPED_AGENT)
    env = make_env(agent.config)
    try:
        result = evaluate(agent, env, episodes=1, epsilon=0.05, seed=0)
    finally:
        env.close()
        agent.close()
    assert result.returns[0] > 0, f"lost its seeded game: {result.returns[0]:+.0f}"


@pytest.mark.slow
def test_the_shipped_agent_wins_on_the_watch_screens_session():
    """What `palace watch` shows: the same agent, fed frame by frame by the Pong screen's own
    session (its AtariView), wins a seeded game."""
    from palace.pong import SHIPPED_AGENT, PongSession, load_pong_agent

    agent = load_pong_agent(SHIPPED_AGENT)
    game = PongSession(mode="watch", agent=agent, epsilon=0.05, seed=0, speed=4.0, record=False)
    try:
        while not game.game_over:
            game.tick(0.0)
        computer, agent_points = game.score
    finally:
        game.close()
        agent.close()
    assert agent_points > computer, f"computer {computer}, agent {agent_points}"


@pytest.mark.slow
def test_an_installed_wheel_ships_the_agent_and_palace_eval_plays_it(tmp_path):
    from wheel_support import build_wheel

    wheel = build_wheel(tmp_path, REPO)
    site = tmp_path / "site"
    installed = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--quiet",
                                "--target", str(site), str(wheel)], capture_output=True,
                               text=True, timeout=240)
    assert installed.returncode == 0, installed.stderr
    assert (site / "palace" / "agents" / "pong.pt").is_file()
    assert (site / "palace" / "agents" / "pong-run" / "eval.csv").is_file()
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {**os.environ, "PYTHONPATH": str(site), "PALACE_HOME": str(tmp_path / "home")}
    played = subprocess.run([sys.executable, "-m", "palace", "eval", "--episodes", "1",
                             "--seed", "0"], cwd=elsewhere, env=env, capture_output=True,
                            text=True, timeout=600)
    assert played.returncode == 0, played.stdout + played.stderr
    assert str(site / "palace" / "agents" / "pong.pt") in played.stdout + played.stderr
    assert "won 1, lost 0" in played.stdout, played.stdout
    shutil.rmtree(site)
