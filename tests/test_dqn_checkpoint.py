"""Checkpoints: round trip, exact resume, atomic writes, and every kind of bad file refused."""

from __future__ import annotations

import contextlib
import os
import pickle
import random
import warnings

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
from dqn.events import EpisodeEvent
from dqn.training import new_session, resume_session

# Small, fast, and training from the first steps, so the optimizer has real state to save.
CARTPOLE = get_preset("cartpole").with_overrides(
    {"learning_starts": "50", "batch_size": "16", "buffer_size": "500", "episodes": "0",
     "total_steps": "400", "checkpoint_min_episodes": "1", "target_update_interval": "20"}
)


def _trained_session(tmp_path, steps: int = 200):
    session = new_session(CARTPOLE.with_overrides({"total_steps": str(steps)}), tmp_path)
    for _ in session.events():
        pass
    return session


def _optimizer_tensors(optimizer: torch.optim.Optimizer) -> list[torch.Tensor]:
    state = optimizer.state_dict()["state"]
    return [t for key in sorted(state) for t in state[key].values() if torch.is_tensor(t)]


def test_round_trip_gives_the_same_q_values(tmp_path):
    session = _trained_session(tmp_path)
    agent = session.agent
    path = save_checkpoint(tmp_path / "ckpt", agent, session.config, session.obs_shape,
                           session.n_actions, extra={"note": "round trip"})
    loaded = load_agent(path)
    states = torch.randn(32, 4)
    with torch.no_grad():
        assert torch.equal(agent.q_online(states), loaded.q_online(states))
        assert torch.equal(agent.q_target(states), loaded.q_target(states))
    assert (loaded.step, loaded.episode, loaded.epsilon) == (agent.step, agent.episode, agent.epsilon)
    assert loaded.config == session.config
    for mine, theirs in zip(_optimizer_tensors(agent.optimizer),
                            _optimizer_tensors(loaded.optimizer), strict=True):
        assert torch.equal(mine, theirs)
    assert not any(p.requires_grad for p in loaded.q_target.parameters())
    payload = load_checkpoint(path)
    assert payload["versions"]["torch"] == str(torch.__version__)
    assert payload["architecture"]["network"] == "MLPNetwork"
    assert payload["extra"]["note"] == "round trip"


def test_pong_cnn_round_trip_and_architecture_check(tmp_path):
    config = get_preset("seed")
    agent = AgentDQN(config, (4, 84, 84), 3, device="cpu")
    path = save_checkpoint(tmp_path / "pong", agent, config, (4, 84, 84), 3)
    loaded = load_agent(path, expect_obs_shape=(4, 84, 84), expect_n_actions=3)
    frames = torch.randint(0, 256, (2, 4, 84, 84)).float() / 255
    with torch.no_grad():
        assert torch.equal(agent.q_online(frames), loaded.q_online(frames))
    with pytest.raises(CheckpointError, match="expected 2 actions|actions, expected"):
        load_agent(path, expect_n_actions=2)
    cart = tmp_path / "cart"
    save_checkpoint(cart, AgentDQN(CARTPOLE, (4,), 2, device="cpu"), CARTPOLE, (4,), 2)
    with pytest.raises(CheckpointError, match=r"observations \(4,\), expected \(4, 84, 84\)"):
        load_agent(cart, expect_obs_shape=(4, 84, 84))


# ~1 CPU-s each; the overlapped twin is slow (test_dqn_overlap keeps overlap in the fast loop).
@pytest.mark.parametrize("overlap", ["false", pytest.param("true", marks=pytest.mark.slow)])
def test_resume_continues_exactly_like_an_uninterrupted_run(tmp_path, overlap):
    """Stop after 6 episodes, resume to 14: same returns, weights, optimizer, ε and counters.

    With overlap the checkpoint also keeps the acting copy (one update behind), so the resumed
    run's first steps are chosen by the same weights as the uninterrupted run's.
    """
    budget = {"total_steps": "0", "overlap": overlap}
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    whole = new_session(CARTPOLE.with_overrides({**budget, "episodes": "14"}), tmp_path / "a")
    whole_returns = [e.total_reward for e in whole.events() if isinstance(e, EpisodeEvent)]

    first = new_session(CARTPOLE.with_overrides({**budget, "episodes": "6"}), tmp_path / "b")
    first_returns = [e.total_reward for e in first.events() if isinstance(e, EpisodeEvent)]
    first.env.close()
    resumed = resume_session(tmp_path / "b", CARTPOLE.with_overrides({**budget, "episodes": "14"}))
    assert resumed.agent.step == first.agent.step and resumed.finished_episodes == 6
    assert resumed.agent.epsilon == first.agent.epsilon
    assert not resumed.needs_fill  # the small buffer was saved beside `last`
    later_returns = [e.total_reward for e in resumed.events() if isinstance(e, EpisodeEvent)]

    assert first_returns + later_returns == whole_returns
    a, b = whole.agent, resumed.agent
    assert (a.step, a.episode, a.frames, a.epsilon) == (b.step, b.episode, b.frames, b.epsilon)
    assert a.step > CARTPOLE.learning_starts  # the runs did learn, so the comparison bites
    for name, tensor in a.q_online.state_dict().items():
        assert torch.equal(tensor, b.q_online.state_dict()[name]), name
    for mine, theirs in zip(_optimizer_tensors(a.optimizer), _optimizer_tensors(b.optimizer),
                            strict=True):
        assert torch.equal(mine, theirs)


def test_resume_after_a_mid_episode_stop_keeps_counters_and_optimizer(tmp_path):
    session = new_session(CARTPOLE, tmp_path)
    events = session.events()
    for event in events:  # stop somewhere inside an episode, past the first updates
        if getattr(event, "step", 0) >= 137:
            break
    saved = session.save_last()
    assert saved.step == 137
    resumed = resume_session(tmp_path)
    assert resumed.agent.step == 137
    assert resumed.finished_episodes == session.finished_episodes  # the half episode is dropped
    assert resumed.agent.episode == session.finished_episodes
    assert resumed.agent.epsilon == session.agent.epsilon
    assert resumed.agent.optimizer.state_dict()["state"][0]["step"] == \
        session.agent.optimizer.state_dict()["state"][0]["step"]


def test_atomic_write_leaves_the_old_file_whole_after_an_error(tmp_path):
    path = tmp_path / "last"
    write_atomic(path, {"format": "x", "value": torch.arange(5)})
    before = path.read_bytes()
    with pytest.raises((pickle.PicklingError, AttributeError, TypeError)):
        write_atomic(path, {"format": "x", "bad": lambda: None})  # cannot be pickled
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["last"]  # no temp file left behind
    assert oct(path.stat().st_mode & 0o777) == oct(0o666 & ~_umask())


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@pytest.fixture
def good_checkpoint(tmp_path):
    agent = AgentDQN(CARTPOLE, (4,), 2, device="cpu")
    return save_checkpoint(tmp_path / "good", agent, CARTPOLE, (4,), 2)


def test_random_bytes_are_refused(tmp_path):
    path = tmp_path / "noise.pt"
    path.write_bytes(b"\x00" + random.Random(0).randbytes(4096))
    with pytest.raises(CheckpointError, match="noise.pt: not a"):
        load_checkpoint(path)


def test_truncated_checkpoint_is_refused(tmp_path, good_checkpoint):
    data = good_checkpoint.read_bytes()
    cut = tmp_path / "cut"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match="truncated or damaged") as info:
        load_agent(cut)
    assert "\n" not in str(info.value)


def test_empty_file_and_folder_and_missing_file_are_refused(tmp_path):
    (tmp_path / "empty").write_bytes(b"")
    for path, words in ((tmp_path / "empty", "not a"), (tmp_path, "is a folder"),
                        (tmp_path / "nope", "no such checkpoint")):
        with pytest.raises(CheckpointError, match=words):
            load_checkpoint(path)


def test_a_foreign_torch_file_is_refused(tmp_path):
    path = tmp_path / "linear.pt"
    torch.save(torch.nn.Linear(3, 3).state_dict(), path)
    with pytest.raises(CheckpointError, match="not a DQN Palace checkpoint"):
        load_agent(path)


def test_weights_of_another_architecture_are_refused(tmp_path, good_checkpoint):
    payload = load_checkpoint(good_checkpoint)
    wider = AgentDQN(CARTPOLE.with_overrides({"mlp_hidden": "32,32"}), (4,), 2, device="cpu")
    payload["agent"] = wider.state_dict()  # the config still says 120,84
    bad = write_atomic(tmp_path / "swapped", payload)
    with pytest.raises(CheckpointError, match="weights do not fit"):
        load_agent(bad)
    payload = load_checkpoint(good_checkpoint)
    payload["architecture"]["parameters"] = {"conv.weight": [32, 4, 8, 8]}
    bad = write_atomic(tmp_path / "described", payload)
    with pytest.raises(CheckpointError, match="another architecture"):
        load_agent(bad)


class _RunsCode:
    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


@pytest.mark.parametrize(("writer", "words"), [
    ("torch", "would run code"), ("pickle-2", "would run code"),
    # Protocol 4's STACK_GLOBAL is not even parsed by torch's unpickler: refused as foreign.
    ("pickle-4", "not a checkpoint"),
])
def test_a_pickle_that_would_run_code_is_refused_and_not_run(tmp_path, writer, words):
    marker = tmp_path / "code-ran"
    evil = _RunsCode()
    evil.marker = marker
    path = tmp_path / "evil.pt"
    payload = {"format": "dqn-palace-checkpoint", "format_version": 1, "config": evil}
    if writer == "torch":
        torch.save(payload, path)
    else:
        path.write_bytes(pickle.dumps(payload, protocol=int(writer[-1])))
    with pytest.warns() if writer == "pickle-4" else _no_warning_check():
        with pytest.raises(CheckpointError, match=words):
            load_agent(path)
    assert not marker.exists()
    # The same file really would run code if loaded the article's way (weights_only=False).
    if writer != "pickle-4":
        with contextlib.suppress(RuntimeError):  # the code runs before torch sees the rest
            torch.load(path, weights_only=False)
        assert marker.exists()


@contextlib.contextmanager
def _no_warning_check():
    # Any warning inside becomes an error: the check can fail.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


def test_a_stop_during_the_fill_saves_last_with_the_partial_buffer(tmp_path):
    config = CARTPOLE.with_overrides({"fill_percent": "50"})  # 250 random transitions
    session = new_session(config, tmp_path)
    asked = iter(range(10_000))
    events = list(session.events(should_stop=lambda: next(asked) >= 100))
    kinds = [type(e).__name__ for e in events]
    assert kinds == ["FillEvent", "SaveEvent"]
    assert len(session.replay_buffer) == 101  # stopped right after the 101st transition
    resumed = resume_session(tmp_path)
    assert resumed.agent.step == 0 and len(resumed.replay_buffer) == 101
    assert not resumed.needs_fill
