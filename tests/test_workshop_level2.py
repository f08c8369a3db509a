"""Level 2 (probe environments): the real agent with the reference plugged in reaches the known
Q-values; with every starting file that declares level 2, it does not.

The reference of a function is the same code for each of its exercises, so it is run once per
function. Slow: a few hundred real training steps per probe.
"""

from __future__ import annotations

import numpy as np
import pytest

from dqn.agent import AgentDQN
from palace.workshop.families import get_family
from palace.workshop.model import load_exercises
from palace.workshop.probes import EXTRA_PROBES, GAMMA, PROBES, ProbeEnv, probes_for, run_probe
from palace.workshop.source import reference_code, start_code
from palace.workshop.validate import run_trusted

pytestmark = pytest.mark.slow
LEVEL2 = [e for e in load_exercises() if 2 in e.levels]
ONE_PER_FUNCTION = list({e.function: e for e in LEVEL2}.values())


@pytest.fixture(autouse=True)
def _threads(one_torch_thread):
    yield


def test_the_probes_say_what_the_right_values_are():
    env = ProbeEnv(3)
    obs, _ = env.reset(seed=0)
    rewards = []
    done = False
    while not done:
        obs, reward, done, _, _ = env.step(0)
        rewards.append(reward)
    assert rewards == [0.0, 0.0, 1.0]
    assert PROBES[3].expect[0][2] == pytest.approx(GAMMA ** 2)


@pytest.mark.parametrize("exercise", ONE_PER_FUNCTION, ids=lambda e: e.function.split(":")[1])
def test_the_reference_reaches_every_known_q_value(exercise):
    results = run_trusted(exercise, reference_code(exercise), 2)
    assert len(results) == len(probes_for(get_family(exercise.function).extra_probes))
    assert all(r.ok for r in results), [(r.name, r.message) for r in results if not r.ok]


@pytest.mark.parametrize("exercise", LEVEL2, ids=lambda e: e.id)
def test_the_starting_file_fails_a_probe(exercise):
    results = run_trusted(exercise, start_code(exercise), 2)
    failed = [r for r in results if not r.ok]
    assert failed
    if exercise.kind == "repair":
        assert not any("NotImplementedError" in r.message for r in failed)
        # a wrong Q-value, named, or right values that the agent's own games do not use
        assert any("known" in r.message or "games earned" in r.message for r in failed)
    if exercise.id in SEEN_BY_EXTRA:
        # the bug the five probes cannot see fails the probe made for it, and only that one
        assert [r.name.rsplit(" (", 1)[0] for r in failed] == [EXTRA_PROBES[SEEN_BY_EXTRA[exercise.id]].name]


# the repairs whose bug only a family's extra probe shows, and that probe
SEEN_BY_EXTRA = {"pl-sample-newest": "streaks", "st-target-grad": "split", "ss-epsilon-stuck": "long-game"}


def test_a_plug_is_undone_after_the_trusted_run():
    real = AgentDQN.__dict__["_sample_targets"]
    exercise = next(e for e in LEVEL2 if e.id == "st-done-missing")
    run_trusted(exercise, start_code(exercise), 2)
    assert AgentDQN.__dict__["_sample_targets"] is real


def test_the_missing_done_mask_shows_as_a_return_of_one_over_one_minus_gamma():
    from palace.workshop.validate import load_code, plugged

    exercise = next(e for e in LEVEL2 if e.id == "st-done-missing")
    with plugged(exercise, load_code(exercise, start_code(exercise))):
        ok, line = run_probe(PROBES[0], steps=600)
    assert not ok
    value = float(line.split("= ")[1].split(",")[0])
    assert value > 2.0 and value < 1 / (1 - GAMMA) + 0.5
    assert np.isfinite(value)


def test_the_agent_must_play_what_it_learned():
    """The action probe also averages the agent's own training games: at ε = 0.2 a right
    ε-greedy earns about 0.8 a game; the coin turned around (random 80 % of the time) 0.2."""
    from palace.workshop.model import find_exercise
    from palace.workshop.validate import load_code, plugged

    probe = next(p for p in PROBES if p.plays)
    ok, line = run_probe(probe)
    earned = float(line.split("earned ")[1].split(" ")[0])
    assert ok and 0.65 < earned < 0.95, line
    exercise = find_exercise("pl-greedy-inverted")
    with plugged(exercise, load_code(exercise, start_code(exercise))):
        ok, line = run_probe(probe)
    assert not ok and "the Q-values are right" in line, line
    earned = float(line.split("earned ")[1].split(" ")[0])
    assert 0.0 < earned < 0.4


def test_probes_forked_over_two_workers_give_the_same_verdicts_in_order():
    """The check's child runs the probes in two forked workers: the plugged function travels
    with the fork, and each probe, seeded as alone, says exactly what it says in one process."""
    from palace.workshop.model import find_exercise
    from palace.workshop.probes import run_level2
    from palace.workshop.validate import load_code, plugged

    exercise = find_exercise("ss-epsilon-stuck")
    family = get_family(exercise.function)
    with plugged(exercise, load_code(exercise, start_code(exercise))):
        alone = list(run_level2(family.probe_overrides, family.extra_probes))
        forked = list(run_level2(family.probe_overrides, family.extra_probes, workers=2))

    def said(results):
        return [(r.name.rsplit(" (", 1)[0], r.ok, r.message) for r in results]
    assert said(forked) == said(alone)
    assert [ok for _, ok, _ in said(alone)] == [True] * len(PROBES) + [False]  # the long game
