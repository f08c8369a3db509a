"""A long run on disk: the frame buffer survives a stop, evaluations pick `best`, bad combinations
are refused, evaluation leaves the training streams alone, and an interrupted wait is safe."""

from __future__ import annotations

import random
import threading
import time

import pytest
import torch

from dqn.config import ConfigError, get_preset
from dqn.events import StepEvent
from dqn.overlap import BackgroundLearner
from dqn.replay_frames import FrameReplayBuffer
from dqn.training import EvalEvent, SaveEvent, evaluate, new_session, resume_session

# The `pong` pipeline and frame buffer, scaled down: real ALE Pong, a 3,000-frame buffer.
SMALL_PONG = get_preset("pong").with_overrides(
    {"buffer_size": "3000", "learning_starts": "400", "total_steps": "700",
     "eval_interval": "0", "batch_size": "8"})


def _play(session, should_stop=lambda: False):
    return list(session.events(should_stop))


@pytest.mark.slow  # real training and a resume, ~6 CPU-s (the run-clock resume test stays fast)
def test_a_stopped_frame_buffer_run_resumes_with_its_buffer_full(tmp_path, one_torch_thread):
    session = new_session(SMALL_PONG, tmp_path)
    _play(session)
    before = session.replay_buffer
    assert isinstance(before, FrameReplayBuffer) and len(before) >= 650
    assert session.saved_buffer and list(tmp_path.glob("replay-*.pt"))
    session.close()

    resumed = resume_session(tmp_path, SMALL_PONG.with_overrides({"total_steps": "760"}))
    after = resumed.replay_buffer
    assert not resumed.needs_fill
    assert len(after) == len(before) and after.written == before.written
    assert torch.equal(after.frames[: after.written], before.frames[: before.written])
    assert torch.equal(after.valid, before.valid) and after.pos == before.pos
    # Updates restart at once (step 704 is past learning_starts), on that full buffer.
    losses = [e.loss for e in resumed.events() if isinstance(e, StepEvent) and e.loss is not None]
    assert losses and resumed.agent.step == 760
    assert len(resumed.replay_buffer) > len(before)
    resumed.close()


@pytest.mark.slow  # real training and a resume: ~8 s in a full run
def test_a_resumed_run_without_its_buffer_refills_before_learning(tmp_path, one_torch_thread):
    # replay_save_mb=0: the buffer is never saved, as for a buffer over the limit.
    config = SMALL_PONG.with_overrides({"replay_save_mb": "0"})
    session = new_session(config, tmp_path)
    _play(session)
    assert not session.saved_buffer and not list(tmp_path.glob("replay-*.pt"))
    session.close()
    resumed = resume_session(tmp_path, config.with_overrides({"total_steps": "1300"}))
    assert len(resumed.replay_buffer) == 0
    start = resumed.agent.step
    first_update = None
    for event in resumed.events():
        if isinstance(event, StepEvent) and event.loss is not None and first_update is None:
            first_update = event.step
            filled = len(resumed.replay_buffer)
    assert first_update is not None
    # Not at the first training step after the resume: only once 400 transitions are back.
    assert first_update - start >= config.learning_starts
    assert filled >= config.learning_starts
    resumed.close()


@pytest.mark.slow  # real training with evaluations: ~13 s in a full run
def test_evaluations_during_training_choose_best(tmp_path, one_torch_thread):
    config = SMALL_PONG.with_overrides({"eval_interval": "300", "eval_episodes": "1",
                                        "total_steps": "600"})
    session = new_session(config, tmp_path)
    events = _play(session)
    evaluations = [e for e in events if isinstance(e, EvalEvent)]
    assert [e.step for e in evaluations] == [300, 600]
    assert all(e.epsilon == 0.05 and len(e.returns) == 1 for e in evaluations)
    bests = [e for e in events if isinstance(e, SaveEvent) and e.kind == "best"]
    assert bests and bests[0].step == 300  # the first evaluation is the best so far
    assert session.best_mean_return == max(e.mean for e in evaluations)
    session.close()


@pytest.mark.parametrize(("overrides", "words"), [
    ({"preset": "seed", "replay": "frames"}, "pipeline 'article' makes four new frames"),
    ({"preset": "cartpole", "replay": "frames"}, "pipeline 'vector' makes a vector"),
    ({"preset": "cartpole", "network": "cnn"}, "network cnn needs image observations"),
    ({"preset": "nature", "network": "mlp"}, "network mlp takes vector observations"),
])
def test_parts_that_do_not_fit_together_are_refused(tmp_path, overrides, words):
    from dqn.config import check_combination

    config = get_preset(overrides.pop("preset")).with_overrides(overrides)
    with pytest.raises(ConfigError, match=words):
        check_combination(config)
    with pytest.raises(ConfigError, match=words):  # before any env or agent is built
        new_session(config, tmp_path)


def test_palace_train_refuses_the_article_pipeline_with_the_frame_buffer(tmp_path, capsys):
    from palace.cli import main

    code = main(["train", "--preset", "seed", "--set", "replay=frames",
                 "--run-dir", str(tmp_path / "run")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code != 0 and len(err) == 1 and "replay 'frames' needs" in err[0]
    assert not (tmp_path / "run").exists()


def test_evaluation_draws_nothing_from_the_training_streams(one_torch_thread):
    from dqn.agent import AgentDQN
    from dqn.envs import make_env

    config = get_preset("cartpole")
    env = make_env(config)
    agent = AgentDQN.from_env(config, env, "cpu")
    before = agent.rng_state()
    result = evaluate(agent, env, episodes=2, epsilon=0.3, seed=5)
    assert len(result.returns) == 2
    assert agent.rng_state() == before
    env.close()


def test_an_interrupted_wait_keeps_the_update_in_flight():
    learner = BackgroundLearner()
    release = threading.Event()
    learner.submit(lambda: (release.wait(5), 1.5)[1])

    class Interrupt(BaseException):
        pass

    original = learner._in_flight.result

    def interrupted(*args, **kwargs):  # a Ctrl-C arriving while the main thread waits
        raise Interrupt

    learner._in_flight.result = interrupted
    with pytest.raises(Interrupt):
        learner.wait()
    assert learner.busy  # the update still runs: nobody may read the weights yet
    learner._in_flight.result = original
    release.set()
    assert learner.wait() and learner.take_loss() == 1.5
    assert not learner.busy
    learner.close()


def test_a_failed_update_is_over_and_its_error_goes_up():
    learner = BackgroundLearner()

    def broken() -> float:
        time.sleep(0.01)
        raise RuntimeError("update failed")

    learner.submit(broken)
    with pytest.raises(RuntimeError, match="update failed"):
        learner.wait()
    assert not learner.busy
    learner.close()


def test_random_module_is_untouched_by_a_seeded_evaluation(one_torch_thread):
    # The ε coin of an evaluation is its own generator: the global stream moves not at all.
    from dqn.agent import AgentDQN
    from dqn.envs import make_env

    config = get_preset("cartpole")
    env = make_env(config)
    agent = AgentDQN.from_env(config, env, "cpu")
    random.seed(3)
    expected = random.random()
    random.seed(3)
    evaluate(agent, env, episodes=1, epsilon=0.5, seed=1)
    assert random.random() == expected
    env.close()


def test_the_run_clock_goes_on_across_a_resume(tmp_path, one_torch_thread):
    config = get_preset("cartpole").with_overrides({"total_steps": "300", "learning_starts": "50"})
    session = new_session(config, tmp_path)
    _play(session)
    trained = session.wall_time()
    assert trained > 0
    session.close()
    resumed = resume_session(tmp_path, config.with_overrides({"total_steps": "400"}))
    # The clock starts where `last` was written, not at zero.
    assert resumed.wall_offset is not None and 0 < resumed.wall_offset <= trained
    assert resumed.wall_time() >= resumed.wall_offset
    resumed.close()


def test_closing_a_session_puts_torch_settings_back(tmp_path):
    before = torch.get_num_threads()
    torch.set_num_threads(2)  # not the run's 1, so the check bites whatever ran before
    threads = 2
    config = get_preset("cartpole").with_overrides({"total_steps": "120", "learning_starts": "40",
                                                    "torch_threads": "1", "overlap": "true"})
    session = new_session(config, tmp_path)
    _play(session)
    assert torch.get_num_threads() == 1  # the run's own setting, process-wide
    session.close()
    assert torch.get_num_threads() == threads
    assert not session.agent.learner.thread.started  # the learner thread is gone
    torch.set_num_threads(before)
