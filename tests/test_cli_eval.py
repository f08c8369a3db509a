"""`palace eval`: mean ± std on a real checkpoint, the GIF, and one-line refusals."""

from __future__ import annotations

import random
import re

import pytest
from cartpole_runs import short_cartpole_run

from palace.cli import main


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    """A real CartPole checkpoint from a short training run (the training session API)."""
    return short_cartpole_run(tmp_path_factory.mktemp("run"), steps=200) / "last"


def _refused(capsys, argv: list[str]) -> str:
    assert main(argv) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("palace: error: "), lines
    return lines[0]


def test_eval_reports_mean_and_std_and_is_reproducible(capsys, checkpoint):
    assert main(["eval", str(checkpoint), "--episodes", "4", "--seed", "3"]) == 0
    out = capsys.readouterr().out
    # The default is the paper's protocol: ε = 0.05 (its coin seeded too: reproducible).
    match = re.search(r"mean return (\d+\.\d\d) ± (\d+\.\d\d) over 4 episodes at ε = 0.05, "
                      r"seed 3", out)
    assert match, out
    returns = [float(r) for r in out.split("returns: ")[1].splitlines()[0].split(",")]
    assert len(returns) == 4 and all(r >= 8 for r in returns)  # CartPole lasts ≥ 8 steps
    mean = sum(returns) / 4
    assert float(match.group(1)) == pytest.approx(mean, abs=0.006)
    assert main(["eval", str(checkpoint), "--episodes", "4", "--seed", "3"]) == 0
    assert capsys.readouterr().out == out  # same seed: the same games, the same coin flips
    wins = re.search(r"won (\d+), lost (\d+), drawn (\d+)", out)
    assert wins and sum(int(g) for g in wins.groups()) == 4
    assert int(wins.group(1)) == sum(r > 0 for r in returns)


def test_eval_at_epsilon_one_plays_randomly(capsys, checkpoint):
    assert main(["eval", str(checkpoint), "--episodes", "3", "--epsilon", "1"]) == 0
    assert "at ε = 1," in capsys.readouterr().out


def test_gif_of_one_episode(capsys, checkpoint, tmp_path):
    from PIL import Image

    gif = tmp_path / "cartpole.gif"
    assert main(["eval", str(checkpoint), "--episodes", "1", "--gif", str(gif)]) == 0
    out = capsys.readouterr().out
    frames = int(re.search(r"\((\d+) frames\)", out).group(1))
    returns = float(out.split("returns: ")[1].splitlines()[0])
    assert frames == returns + 1  # the reset frame, then one per step (CartPole: +1 a step)
    with Image.open(gif) as image:
        assert image.format == "GIF" and image.is_animated and image.size == (300, 200)
    assert [p.name for p in tmp_path.iterdir()] == ["cartpole.gif"]  # no temp file left


@pytest.mark.parametrize(("extra", "words"), [
    (["--episodes", "0"], "--episodes: must be at least 1, got 0"),
    (["--episodes", "two"], "--episodes: expected a whole number"),
    (["--epsilon", "1.5"], "--epsilon: must be in 0..1"),
    (["--epsilon", "nan"], "--epsilon: must be in 0..1"),
    (["--seed", "-2"], "--seed: must be 0 or more"),
    (["--gif", "out.png"], "the file name must end in .gif"),
    (["--gif", "no/such/folder/out.gif"], "folder no/such/folder does not exist"),
])
def test_bad_options_are_refused(capsys, checkpoint, extra, words):
    assert words in _refused(capsys, ["eval", str(checkpoint), *extra])


def test_a_device_the_machine_lacks_is_refused(capsys, checkpoint):
    import torch

    argv = ["eval", str(checkpoint), "--episodes", "1", "--device", "cuda"]
    if torch.cuda.is_available():  # a GPU machine: the same command simply works
        assert main(argv) == 0
    else:
        assert "device 'cuda': this torch" in _refused(capsys, argv)


def test_bad_checkpoints_are_refused_in_one_line(capsys, tmp_path, checkpoint):
    missing = tmp_path / "missing.pt"
    assert f"{missing}: no such checkpoint file" in _refused(capsys, ["eval", str(missing)])
    noise = tmp_path / "noise.pt"
    noise.write_bytes(b"\x00" + random.Random(0).randbytes(2048))
    assert f"{noise}: not a checkpoint" in _refused(capsys, ["eval", str(noise)])
    cut = tmp_path / "cut.pt"
    cut.write_bytes(checkpoint.read_bytes()[:5000])
    assert "truncated or damaged" in _refused(capsys, ["eval", str(cut)])
    line = _refused(capsys, ["eval", str(checkpoint.parent)])
    assert "is a folder" in line and "did you mean" in line
