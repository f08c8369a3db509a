"""`palace train`: refusals before any work, real short runs, resume, and Ctrl-C."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from palace.cli import main

REPO = Path(__file__).resolve().parents[1]


def _refused(capsys, argv: list[str]) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("palace: error: ")
    return lines[0]


@pytest.mark.parametrize(("argv", "words"), [
    (["--preset", "cartpole", "--steps", "-5"], "--steps: must be at least 1, got -5"),
    (["--preset", "cartpole", "--steps", "0"], "--steps: must be at least 1"),
    (["--preset", "cartpole", "--steps", "many"], "--steps: expected a whole number"),
    (["--preset", "cartpole", "--episodes", "-1"], "--episodes: must be at least 1"),
    (["--preset", "cartpole", "--steps", "10", "--episodes", "2"], "not both"),
    (["--preset", "pacman"], "unknown preset 'pacman'; presets: seed, nature, pong, cartpole"),
    (["--steps", "10"], "--preset is required"),
    (["--preset", "cartpole", "--set", "gama=0.9"], "unknown config key 'gama'"),
    (["--preset", "cartpole", "--set", "gamma=high"], "gamma: cannot read 'high'"),
    (["--preset", "cartpole", "--set", "batch_size=2.5"], "batch_size: cannot read '2.5'"),
    (["--preset", "cartpole", "--set", "gamma=1.5"], "gamma: 1.5 is out of range"),
    (["--preset", "cartpole", "--set", "gamma"], "expected KEY=VALUE"),
    (["--preset", "cartpole", "--seed", "-3"], "seed: -3 is out of range"),
    (["--resume", "no/such/run"], "--resume no/such/run: no such run folder"),
])
def test_bad_values_are_refused_in_one_line(capsys, tmp_path, argv, words):
    line = _refused(capsys, ["train", "--run-dir", str(tmp_path / "run"), *argv]
                    if "--resume" not in argv else ["train", *argv])
    assert words in line
    assert not (tmp_path / "run" / "last").exists()


def test_unwritable_run_dir_is_refused(capsys, tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    line = _refused(capsys, ["train", "--preset", "cartpole", "--run-dir", str(blocker / "run")])
    assert f"--run-dir {blocker / 'run'}: cannot write there" in line


def test_resume_needs_a_last_checkpoint_and_no_new_config(capsys, tmp_path):
    assert "no `last` checkpoint" in _refused(capsys, ["train", "--resume", str(tmp_path)])
    (tmp_path / "last").write_bytes(b"")
    assert "--preset cannot be combined with --resume" in _refused(
        capsys, ["train", "--resume", str(tmp_path), "--preset", "cartpole"])
    assert "no config.json" in _refused(capsys, ["train", "--resume", str(tmp_path)])


@pytest.mark.slow
def test_refusals_happen_before_torch_is_imported():
    code = (
        "import sys\n"
        "from palace.cli import main\n"
        "codes = [main(['train', '--preset', 'cartpole', '--steps', '-1']),\n"
        "         main(['train', '--preset', 'nope']),\n"
        "         main(['train', '--preset', 'cartpole', '--set', 'lr=1']),\n"
        "         main(['eval', 'missing.pt'])]\n"
        "print(codes, 'torch' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=REPO, timeout=120)
    assert out.stdout.strip() == "[2, 2, 2, 2] False", out.stderr


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


# Three real training runs and a plot, ~6 CPU-s: slow (the full-disk test keeps palace train end
# to end in the fast loop)
@pytest.mark.slow
def test_a_short_cartpole_run_writes_everything_and_resumes(capsys, tmp_path):
    from PIL import Image

    from dqn.checkpoint import load_agent, load_checkpoint

    run = tmp_path / "run"
    assert main(["train", "--preset", "cartpole", "--steps", "300", "--run-dir", str(run),
                 "--seed", "7", "--set", "checkpoint_min_episodes=2"]) == 0
    out = capsys.readouterr().out
    assert f"saved {run / 'last'}" in out
    config = json.loads((run / "config.json").read_text())
    assert (config["preset"], config["total_steps"], config["seed"]) == ("cartpole", 300, 7)
    rows = _rows(run / "metrics.csv")
    assert list(rows[0]) == ["episode", "step", "frames", "total_reward", "mean_loss", "epsilon",
                             "length", "wall_time"]
    assert [int(r["episode"]) for r in rows] == list(range(1, len(rows) + 1))
    assert all(int(r["step"]) <= 300 for r in rows) and len(rows) >= 3
    assert sum(int(r["length"]) for r in rows) == int(rows[-1]["step"])
    with Image.open(run / "metrics.png") as png:
        assert png.format == "PNG" and png.width > 400
    last = load_agent(run / "last")
    assert last.step == 300 and last.episode == len(rows)  # the unfinished episode is dropped
    assert load_checkpoint(run / "best")["episode"] >= 2
    assert any(run.glob("replay-300.pt"))

    # The same folder again is refused (it would overwrite the run); --resume continues it.
    assert "already holds a run" in _refused(
        capsys, ["train", "--preset", "cartpole", "--run-dir", str(run)])
    assert main(["train", "--resume", str(run), "--steps", "450"]) == 0
    capsys.readouterr()
    resumed = load_agent(run / "last")
    assert resumed.step == 450 and resumed.epsilon < last.epsilon
    more = _rows(run / "metrics.csv")
    assert more[: len(rows)] == rows
    assert [int(r["episode"]) for r in more] == list(range(1, len(more) + 1))
    assert int(more[len(rows)]["step"]) > 300
    assert json.loads((run / "config.json").read_text())["total_steps"] == 450
    assert sorted(p.name for p in run.glob("replay-*.pt")) == ["replay-450.pt"]
    before = (run / "last").read_bytes()
    assert main(["train", "--resume", str(run), "--steps", "400"]) == 0
    assert "already at 450 steps (budget 400); nothing to do" in capsys.readouterr().out
    assert (run / "last").read_bytes() == before


# 60 steps of the seed preset and a whole game of Pong in eval, ~9 CPU-s: slow (test_dqn_agent
# trains the seed pipeline in the fast loop)
@pytest.mark.slow
def test_a_short_real_pong_run_with_the_seed_preset(capsys, tmp_path):
    """The article's pipeline end to end on real ALE Pong: fill, train, checkpoint, eval."""
    from dqn.checkpoint import load_agent

    run = tmp_path / "pong"
    assert main(["train", "--preset", "seed", "--steps", "60", "--run-dir", str(run),
                 "--set", "buffer_size=400", "--set", "batch_size=8",
                 "--set", "fill_percent=10"]) == 0
    agent = load_agent(run / "last", expect_obs_shape=(4, 84, 84), expect_n_actions=3)
    assert agent.step == 60 and agent.frames == 60 * 20  # 4 stacked blocks of 5 frames a step
    assert json.loads((run / "config.json").read_text())["buffer_size"] == 400
    # Pong's first 60 steps finish no episode: the CSV has its header and no rows yet.
    assert _rows(run / "metrics.csv") == []
    capsys.readouterr()

    # And `palace eval` plays one whole real game with it, recording ALE's own frames.
    from PIL import Image

    gif = tmp_path / "pong.gif"
    assert main(["eval", str(run / "last"), "--episodes", "1", "--gif", str(gif)]) == 0
    out = capsys.readouterr().out
    score = float(out.split("returns: ")[1].splitlines()[0])
    assert -21 <= score <= 21 and score == int(score)
    with Image.open(gif) as image:
        assert image.size == (160, 210) and image.is_animated


@pytest.mark.slow
def test_ctrl_c_stops_cleanly_after_saving_last(tmp_path):
    run = tmp_path / "run"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "palace", "train", "--preset", "cartpole", "--steps", "1000000",
         "--run-dir", str(run)], cwd=REPO, env=env, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:  # wait until a few episodes are on disk
            csv_path = run / "metrics.csv"
            if csv_path.exists() and len(csv_path.read_text().splitlines()) > 5:
                break
            time.sleep(0.2)
        else:
            pytest.fail("training did not start within 90 s")
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert f"palace train --resume {run}" in out
    from dqn.checkpoint import load_agent

    agent = load_agent(run / "last")
    assert 0 < agent.step < 1_000_000
    rows = _rows(run / "metrics.csv")
    assert agent.episode == len(rows)


def test_moving_average_is_a_box_filter_that_skips_missing_losses():
    import math

    import numpy as np

    from palace.runlog import moving_average

    assert moving_average([1, 2, 3, 4, 5], 2).tolist() == [1.5, 2.5, 3.5, 4.5]
    assert moving_average([1, 2, 3], 10).tolist() == [2.0]  # window clipped to the data
    smooth = moving_average([math.nan, math.nan, 2.0, 4.0], 2)
    assert math.isnan(smooth[0]) and smooth[1:].tolist() == [2.0, 3.0]
    assert np.allclose(moving_average(np.arange(100.0), 100), [49.5])


def test_metrics_log_drops_rows_the_resumed_checkpoint_never_saw(tmp_path):
    from dqn.events import EpisodeEvent
    from palace.runlog import MetricsLog, read_metrics

    path = tmp_path / "metrics.csv"
    with MetricsLog(path) as log:
        for episode in range(1, 6):
            log.write(EpisodeEvent(episode, episode * 10, 1.0 * episode, None, 0.5, episode * 10,
                                   10), wall_time=float(episode))
    with MetricsLog(path, keep_episodes=3) as log:  # `last` was saved after episode 3
        log.write(EpisodeEvent(4, 45, 9.0, 0.25, 0.4, 45, 15), wall_time=2.0)
    metrics = read_metrics(path)
    assert metrics["episode"].tolist() == [1, 2, 3, 4]
    assert metrics["total_reward"].tolist() == [1.0, 2.0, 3.0, 9.0]
    assert metrics["wall_time"].tolist() == [1.0, 2.0, 3.0, 5.0]  # time goes on from 3 s
    assert metrics["mean_loss"][-1] == 0.25


def test_help_lists_every_hyperparameter_with_its_help(capsys):
    from dqn.config import Config
    from palace.cli import main

    with pytest.raises(SystemExit) as stop:
        main(["train", "--help"])
    assert stop.value.code == 0
    out = capsys.readouterr().out
    for key, text in Config.help_lines():
        assert f"  {key} " in out, key
        assert " ".join(text.split()[:3]) in " ".join(out.split()), key


def test_a_full_disk_says_what_was_kept(capsys, tmp_path, monkeypatch):
    """The disk fills after the first `last`: one line naming the file, the step and what is kept."""
    import errno

    import dqn.training as training
    from palace.cli import main

    real_save = training.save_checkpoint
    saves = []

    def save_then_fill(path, *args, **kwargs):
        if saves:  # fault injection: the second write finds the disk full
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        saves.append(path)
        return real_save(path, *args, **kwargs)

    monkeypatch.setattr(training, "save_checkpoint", save_then_fill)
    monkeypatch.setattr(training, "LAST_EVERY_S", 0.0)
    run = tmp_path / "run"
    code = main(["train", "--preset", "cartpole", "--steps", "400", "--run-dir", str(run),
                 "--set", "learning_starts=50"])
    err = [line for line in capsys.readouterr().err.splitlines() if line.startswith("palace:")]
    assert code == 2 and len(err) == 1
    assert "No space left on device" in err[0] and str(run / "last") in err[0]
    assert "is kept" in err[0] and f"--resume {run}" in err[0]
    from dqn.checkpoint import load_checkpoint

    kept = load_checkpoint(run / "last")  # the last good `last` is whole and loads
    assert f"from step {kept['step']} is kept" in err[0]
