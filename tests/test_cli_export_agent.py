"""`palace export-agent`: a weights-only file that plays like its checkpoint and cannot resume."""

from __future__ import annotations

import pytest
import torch
from cartpole_runs import short_cartpole_run

from palace.cli import main


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return short_cartpole_run(tmp_path_factory.mktemp("run"), steps=300)


@pytest.mark.parametrize("precision", ["half", "full"])
def test_the_export_plays_like_its_checkpoint(run, tmp_path, capsys, precision):
    from dqn.checkpoint import load_agent, load_checkpoint

    out = tmp_path / "agent.pt"
    argv = ["export-agent", str(run / "last"), str(out)]
    assert main(argv + (["--full-precision"] if precision == "full" else [])) == 0
    said = capsys.readouterr().out
    assert "same greedy action on" in said and str(out) in said
    assert out.stat().st_size < (run / "last").stat().st_size / 2
    payload = load_checkpoint(out)
    dtype = {t.dtype for t in payload["agent"]["q_online"].values()}
    assert dtype == ({torch.float16} if precision == "half" else {torch.float32})
    assert "optimizer" not in payload["agent"] and "q_target" not in payload["agent"]
    original, exported = load_agent(run / "last"), load_agent(out)
    states = torch.randn(256, 4)
    with torch.inference_mode():
        q_original, q_exported = original.q_online(states), exported.q_online(states)
        # The twin of a weights-only agent is a copy of its online network.
        assert torch.equal(exported.q_target(states), q_exported)
    assert torch.allclose(q_original, q_exported, atol=1e-2 if precision == "half" else 0)
    agree = (q_original.argmax(1) == q_exported.argmax(1)).float().mean()
    assert agree >= 0.98
    assert exported.step == original.step
    assert main(["eval", str(out), "--episodes", "2"]) == 0
    assert "mean return" in capsys.readouterr().out


def test_a_weights_only_file_cannot_resume(run, tmp_path, capsys):
    from dqn.checkpoint import CheckpointError
    from dqn.training import resume_session

    folder = tmp_path / "run"
    folder.mkdir()
    assert main(["export-agent", str(run / "last"), str(folder / "last")]) == 0
    with pytest.raises(CheckpointError, match="weights-only file"):
        resume_session(folder)


@pytest.mark.parametrize(("argv", "words"), [
    (["no/such/file", "OUT"], "no such checkpoint file"),
    (["CKPT", "no/such/folder/out.pt"], "does not exist"),
    (["CKPT", "TMP"], "is a folder"),
    (["CKPT", "CKPT"], "is the checkpoint itself"),
])
def test_bad_arguments_are_one_line(run, tmp_path, capsys, argv, words):
    argv = [str(run / "last") if a == "CKPT" else str(tmp_path) if a == "TMP" else a for a in argv]
    assert main(["export-agent", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0]
