"""Level 3: CartPole trained with the function in place must learn. One repair here (the missing
done mask); bench/workshop.py --level 3 runs every level-3 exercise. Slow: two real runs."""

from __future__ import annotations

import pytest

from palace.workshop.cartpole import MAX_STEPS, TARGET
from palace.workshop.model import find_exercise
from palace.workshop.source import reference_code, start_code
from palace.workshop.validate import run_trusted

pytestmark = pytest.mark.slow


@pytest.fixture(autouse=True)
def _threads(one_torch_thread):
    yield


@pytest.mark.timeout(1500)  # two CartPole runs: ~3 min quiet, far longer on a loaded machine
def test_cartpole_learns_with_the_reference_and_not_with_the_missing_done_mask():
    exercise = find_exercise("st-done-missing")
    assert 3 in exercise.levels
    healthy = run_trusted(exercise, reference_code(exercise), 3)
    assert len(healthy) == 1 and healthy[0].ok, healthy[0].message
    assert "reached at step" in healthy[0].name
    broken = run_trusted(exercise, start_code(exercise), 3)
    assert len(broken) == 1 and not broken[0].ok
    assert f"after {MAX_STEPS:,} steps" in broken[0].message and "did not learn" in broken[0].message
    best = float(broken[0].message.split("was ")[1].split(" ")[0])
    assert best < TARGET
