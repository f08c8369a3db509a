"""Level 1 (behaviour): every reference passes, every starting file fails, and the grader is fair
to other right ways of writing a function and to no wrong one."""

from __future__ import annotations

import dataclasses

import pytest

from palace.workshop.model import find_exercise, load_exercises
from palace.workshop.source import STANDARD_IMPORTS, reference_code, start_code
from palace.workshop.validate import run_trusted

EXERCISES = load_exercises()


@pytest.fixture(autouse=True)
def _threads(one_torch_thread):
    yield


@pytest.mark.slow  # 24 exercises, two runs each: palace check runs the same in one go
@pytest.mark.parametrize("exercise", EXERCISES, ids=lambda e: e.id)
def test_the_reference_passes_and_the_starting_file_fails_level_1(exercise):
    reference = run_trusted(exercise, reference_code(exercise), 1)
    assert reference and all(r.ok for r in reference), [r for r in reference if not r.ok]
    start = run_trusted(exercise, start_code(exercise), 1)
    failed = [r for r in start if not r.ok]
    assert failed, "the starting file must fail level 1"
    for result in failed:
        assert result.message and "\n" not in result.message  # one clear line each
    if exercise.kind == "build":
        assert all("NotImplementedError" in r.message for r in failed)
    else:
        assert not any("NotImplementedError" in r.message for r in failed)  # fails on its bug


def own(exercise_id: str, body: str):
    """An exercise text with another body, as a learner might write it."""
    exercise = find_exercise(exercise_id)
    return exercise, "\n".join(STANDARD_IMPORTS) + "\n" + "\n".join(exercise.imports) + "\n\n" + body


RIGHT = {
    "dt-grayscale": '''
def _grayscale_frame(self, frame):
    rgb = torch.as_tensor(frame).to(torch.float64)
    gray = (rgb[..., 0] + rgb[..., 1] + rgb[..., 2]) / 3
    return gray.floor().to(torch.uint8)[None]
''',
    "st-bellman": '''
def _sample_targets(self, replay_buffer):
    s, a, r, s2, done = replay_buffer.sample_batch()
    with torch.no_grad():
        best = self.q_target(s2).max(1)[0]
    y = torch.where(done, r, r + self.config.gamma * best)
    return s, a, y
''',
    "pl-epsilon-greedy": '''
def select_action(self, epsilon, state, network=None, coin=None, action_space=None):
    if random.random() < epsilon:  # another fair coin than the agent's
        return self.map_env_action(int(np.random.randint(self.action_space.n)))
    net = network or self.q_actor
    with torch.no_grad():
        q = net(torch.as_tensor(state, dtype=torch.float32).unsqueeze(0))
    return self.map_model_action(int(torch.argmax(q[0])))
''',
    "pl-sample": '''
def _sample_positions(self, batch_size):
    if batch_size > self.count:
        raise ValueError("not enough")
    return torch.randperm(self.count)[:batch_size]
''',
    "st-sync": '''
def _sync_target(self):
    with torch.no_grad():
        for t, o in zip(self.q_target.parameters(), self.q_online.parameters()):
            t.mul_(1 - self.config.tau).add_(self.config.tau * o)
''',
    "dc-forward": '''
def forward(self, x):
    x = functional.relu(self.conv1(x))
    x = functional.relu(self.conv2(x))
    x = functional.relu(self.conv3(x))
    x = functional.relu(self.linear1(x.flatten(1)))
    return self.linear2(x)
''',
    "ss-floor": '''
def episodes_to_floor(epsilon0, epsilon_min, epsilon_decay):
    if epsilon0 <= epsilon_min:
        return 0
    if not 0 < epsilon_decay < 1 or epsilon_min <= 0:
        raise ValueError("never reaches the floor")
    n = 0
    while epsilon0 > epsilon_min:
        epsilon0 = exponential_epsilon(epsilon0, epsilon_min, epsilon_decay)
        n += 1
    return n
''',
}

WRONG = {
    "dt-grayscale": ('''
def _grayscale_frame(self, frame):
    rgb = torch.as_tensor(frame).float()
    return rgb.mean(dim=2).round().to(torch.uint8)[None]  # rounds: the article truncates
''', "means that are not whole"),
    "st-bellman": ('''
def _sample_targets(self, replay_buffer):
    s, a, r, s2, done = replay_buffer.sample_batch()
    with torch.no_grad():
        best = self.q_target(s2).max(1)[0]
    return s, a, r + self.config.gamma * best * done.float()  # the mask turned around
''', "y["),
    "pl-epsilon-greedy": ('''
def select_action(self, epsilon, state, network=None, coin=None, action_space=None):
    with torch.no_grad():  # never explores
        q = self.q_actor(torch.as_tensor(state, dtype=torch.float32).unsqueeze(0))
    return self.map_model_action(int(q.argmax()))
''', "greedy action was chosen"),
    "pl-sample": ('''
def _sample_positions(self, batch_size):
    return torch.from_numpy(self.rng.choice(self.count, size=batch_size))  # with replacement
''', "same slot twice"),
    "st-sync": ('''
def _sync_target(self):
    self.q_online.load_state_dict(self.q_target.state_dict())  # the wrong way round
''', "after the sync"),
    "ss-floor": ('''
def episodes_to_floor(epsilon0, epsilon_min, epsilon_decay):
    return math.ceil(math.log(epsilon_min / epsilon0) / math.log(epsilon_decay))
''', "ValueError"),
}

# pl-epsilon-greedy's level-1 checks cost ~1.7 CPU-s a run (the other exercises' 0.1-0.4): its
# two answers are slow (CI runs them); the other exercises' right and wrong answers stay fast.
SLOW_ANSWERS = {"pl-epsilon-greedy"}


def answer_ids(answers: dict) -> list:
    return [pytest.param(i, marks=pytest.mark.slow) if i in SLOW_ANSWERS else i for i in sorted(answers)]


@pytest.mark.parametrize("exercise_id", answer_ids(RIGHT))
def test_another_right_answer_passes(exercise_id):
    exercise, text = own(exercise_id, RIGHT[exercise_id])
    results = run_trusted(exercise, text, 1)
    assert all(r.ok for r in results), [(r.name, r.message) for r in results if not r.ok]


@pytest.mark.parametrize("exercise_id", answer_ids(WRONG))
def test_a_wrong_answer_fails_with_a_line_that_says_where(exercise_id):
    body, words = WRONG[exercise_id]
    exercise, text = own(exercise_id, body)
    failed = [r for r in run_trusted(exercise, text, 1) if not r.ok]
    assert failed
    assert any(words in (r.name + " " + r.message) for r in failed), [(r.name, r.message) for r in failed]


def test_an_exception_in_the_learners_code_is_one_line_naming_it():
    exercise, text = own("ss-exponential", "def exponential_epsilon(e, m, d):\n    return e / 0\n")
    failed = [r for r in run_trusted(dataclasses.replace(exercise), text, 1) if not r.ok]
    assert failed and all(r.message.startswith("result: raised ZeroDivisionError") for r in failed)
