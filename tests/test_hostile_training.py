"""Hostile training, resume and eval inputs: absurd flags, crafted checkpoints and replay files,
damaged run folders. Each is one line naming what and where, a non-zero exit, before any
network, buffer or environment is built; the run folder's files are left byte-identical."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
import torch

from dqn.agent import AgentDQN
from dqn.checkpoint import (
    CheckpointError,
    load_agent,
    load_checkpoint,
    save_checkpoint,
    write_atomic,
)
from dqn.config import get_preset
from dqn.replay import ReplayBuffer, ReplayFileError
from dqn.replay_frames import FrameReplayBuffer
from palace.cli import main

CARTPOLE = get_preset("cartpole")


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("palace: error: ")
    return err[0]


def _bytes(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


@pytest.fixture
def good(tmp_path):
    agent = AgentDQN(CARTPOLE, (4,), 2, device="cpu")
    return save_checkpoint(tmp_path / "good", agent, CARTPOLE, (4,), 2)


@pytest.mark.parametrize("args, words", [
    (["--seed", "4294967296"], "seed 4294967296: must be 0..4294967295"),
    (["--seed", "-1"], "seed"),
    (["--set", "env_id=NoSuchGame-v0"], "env_id 'NoSuchGame-v0': no such Gymnasium environment"),
    (["--set", "buffer_size=100000000000"], "buffer_size 100,000,000,000: the replay buffer needs"),
    (["--set", "network=cnn"], "network cnn needs image observations"),
    (["--steps", "10", "--episodes", "10"], "give --steps or --episodes, not both"),
    (["--steps", "0"], "--steps: must be at least 1"),
])
def test_train_refuses_before_anything_is_built(tmp_path, capsys, args, words):
    run = tmp_path / "run"
    assert main(["train", "--preset", "cartpole", "--run-dir", str(run), *args]) != 0
    line = _one_line(capsys)
    assert words in line, line
    assert not run.exists() or not list(run.iterdir())


def _resume_dir(tmp_path: Path, good: Path) -> Path:
    run = tmp_path / "run"
    run.mkdir()
    (run / "last").write_bytes(good.read_bytes())
    (run / "config.json").write_text(json.dumps(CARTPOLE.to_dict()), encoding="utf-8")
    return run


@pytest.mark.parametrize("damage, words", [
    (lambda run: ((run / "config.json").unlink(), (run / "config.json").mkdir()),
     "config.json: is a folder"),
    (lambda run: (run / "config.json").write_text("{garbage", encoding="utf-8"),
     "config.json: not a run config"),
    (lambda run: (run / "config.json").write_text("[1, 2]", encoding="utf-8"),
     "config.json: not a run config"),
    (lambda run: (run / "config.json").write_bytes(b"\xff\xfe\x00"), "config.json: not a run config"),
    (lambda run: (run / "config.json").write_text(json.dumps({**CARTPOLE.to_dict(),
                                                             "seed": 2**40}), encoding="utf-8"),
     "seed 1099511627776: must be"),
    (lambda run: (run / "metrics.csv").mkdir(), "metrics.csv: is not a regular file"),
    (lambda run: (run / "metrics.csv").write_text("episode,step\nx,y\n", encoding="utf-8"),
     "metrics.csv: unreadable"),
])
def test_resume_of_a_damaged_run_folder(tmp_path, good, capsys, damage, words):
    run = _resume_dir(tmp_path, good)
    damage(run)
    before = _bytes(run)
    assert main(["train", "--resume", str(run)]) != 0
    line = _one_line(capsys)
    assert words in line, line
    assert _bytes(run) == before


def _crafted(tmp_path: Path, good: Path, name: str, change) -> Path:
    payload = load_checkpoint(good)
    change(payload)
    return write_atomic(tmp_path / name, payload)


@pytest.mark.parametrize("change, words", [
    (lambda p: p["architecture"].update(n_actions=10**20), "actions (this dqn stores 1..256)"),
    (lambda p: p["architecture"].update(n_actions=2**40), "actions (this dqn stores 1..256)"),
    (lambda p: p["config"].update(mlp_hidden=[100_000, 100_000]), "weights do not fit"),
    (lambda p: p["architecture"].update(obs_shape=[10**9]), "observation shape"),
    (lambda p: p["architecture"].update(obs_shape="x"), "architecture description is damaged"),
    (lambda p: p["agent"].update(q_online={"layers.0.weight": "no tensor"}),
     "holds no q_online weights"),
    (lambda p: p["extra"].update(replay_file="../../etc/passwd"), "is not a replay-<step>.pt name"),
    (lambda p: p["extra"].update(replay_file="/etc/passwd"), "is not a replay-<step>.pt name"),
    (lambda p: p["extra"].update(recent_returns=["x", math.nan]), "recent_returns"),
    (lambda p: p["extra"].update(best_mean_return=math.nan), "best_mean_return"),
    (lambda p: p["extra"].update(finished_episodes=-4), "finished_episodes"),
    (lambda p: p["extra"].update(rng={"agent": [3, [1, 2], None], "env": {}, "action_space": {}}),
     "rng holds no random generator states"),
    (lambda p: p.update(extra=[1, 2]), "extra: not a table"),
])
def test_a_crafted_checkpoint_is_refused_before_a_network_is_built(tmp_path, good, capsys,
                                                                   monkeypatch, change, words):
    bad = _crafted(tmp_path, good, "crafted", change)
    built = []
    monkeypatch.setattr("dqn.agent.AgentDQN.__init__",
                        lambda self, *a, **k: built.append(a) or (_ for _ in ()).throw(
                            AssertionError("an agent was built")))
    with pytest.raises(CheckpointError, match=words.replace("(", r"\(").replace(")", r"\)")
                       .replace(".", r"\.")):
        load_agent(bad)
    assert built == []
    monkeypatch.undo()
    assert main(["eval", str(bad), "--episodes", "1"]) != 0
    line = _one_line(capsys)
    assert str(bad) in line and words in line


def test_a_replay_file_claiming_1e10_entries_is_refused_before_allocating(tmp_path):
    buffer = ReplayBuffer(8, (4,), 2, state_dtype=torch.float32, seed=0)
    payload = buffer._payload()
    payload["size"] = 10**10
    path = write_atomic(tmp_path / "replay-1.pt", payload)
    with pytest.raises(ReplayFileError, match=r"replay-1\.pt: claims 10,000,000,000 entries"):
        ReplayBuffer.from_file(path)
    frames = FrameReplayBuffer(16, (84, 84), 4, 2, seed=0)
    payload = torch.load(_save(frames, tmp_path / "replay-2.pt"), weights_only=True)
    payload["size"] = 10**10
    path = write_atomic(tmp_path / "replay-2.pt", payload)
    with pytest.raises(ReplayFileError, match="claims 10,000,000,000 entries"):
        FrameReplayBuffer.from_file(path)


def _save(buffer, path: Path) -> Path:
    buffer.save(path)
    return path


def test_a_replay_file_whose_shape_is_not_its_tensors(tmp_path):
    buffer = ReplayBuffer(8, (4,), 2, state_dtype=torch.float32, seed=0)
    payload = buffer._payload()
    payload["state_shape"] = [4096, 4096, 4096]
    path = write_atomic(tmp_path / "replay-3.pt", payload)
    with pytest.raises(ReplayFileError, match="not that of the tensors it holds"):
        ReplayBuffer.from_file(path)


@pytest.mark.parametrize("argv, words", [
    (["demo", "stone", "--width", "-5"], "--width -5: choose 20..1000"),
    (["play", "--seed", "-5"], "--seed -5: must be 0..4294967295"),
    (["watch", "--seed", "99999999999"], "--seed 99999999999: must be"),
    (["play", "--speed", "nan"], "--speed nan is outside"),
])
def test_absurd_flags_of_the_other_commands(capsys, argv, words):
    assert main(argv) != 0
    assert words in _one_line(capsys)


def test_a_run_dir_with_an_old_best_but_no_last_is_refused(tmp_path, capsys):
    run = tmp_path / "run"
    run.mkdir()
    (run / "best").write_bytes(b"an earlier run's best")
    before = _bytes(run)
    assert main(["train", "--preset", "cartpole", "--run-dir", str(run)]) != 0
    assert "holds best of an earlier run" in _one_line(capsys)
    assert _bytes(run) == before
