"""Level-1 cases for the ε schedules (room 5, the Stone Shaper)."""

from __future__ import annotations

from palace.workshop.families import Case, family, patch_function


def _call(*args):
    return lambda fn: fn(*args)


@family("dqn.schedules:exponential_epsilon",
        plug=patch_function("exponential_epsilon", "dqn.schedules", "dqn.agent"))
def exponential_cases() -> list[Case]:
    return [
        Case("one episode from 0.995 (decay 0.9995)", _call(0.995, 0.1, 0.9995)),
        Case("from 1.0, decay 0.99", _call(1.0, 0.01, 0.99)),
        Case("just above the floor: stops at ε_min", _call(0.1001, 0.1, 0.9)),
        Case("at the floor", _call(0.1, 0.1, 0.9995)),
        Case("decay 1: ε stays", _call(0.5, 0.1, 1.0)),
    ]


@family("dqn.schedules:linear_epsilon",
        plug=patch_function("linear_epsilon", "dqn.schedules", "dqn.agent"))
def linear_cases() -> list[Case]:
    return [
        Case("step 0: the start", _call(0, 1.0, 0.02, 10_000)),
        Case("a quarter of the way", _call(2_500, 1.0, 0.02, 10_000)),
        Case("half way from 1.0 to 0.1", _call(50_000, 1.0, 0.1, 100_000)),
        Case("past the end: held at the end value", _call(250_000, 1.0, 0.1, 100_000)),
        Case("a negative step counts as 0", _call(-5, 1.0, 0.1, 100)),
        Case("duration 0: the end value at once", _call(10, 1.0, 0.05, 0)),
    ]


@family("dqn.schedules:episodes_to_floor")
def episodes_to_floor_cases() -> list[Case]:
    return [
        Case("the seed preset: 0.995 → 0.1 at ×0.9995", _call(0.995, 0.1, 0.9995)),
        Case("1.0 → 0.5 at ×0.5: one episode", _call(1.0, 0.5, 0.5)),
        Case("1.0 → 0.01 at ×0.99", _call(1.0, 0.01, 0.99)),
        Case("already at the floor: 0", _call(0.1, 0.1, 0.9)),
        Case("below the floor: 0", _call(0.05, 0.1, 0.9)),
        Case("decay 1 never reaches the floor: ValueError", _call(1.0, 0.1, 1.0)),
        Case("ε_min 0 is never reached: ValueError", _call(1.0, 0.0, 0.9)),
    ]
