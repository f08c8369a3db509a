"""The demos' lab: predictions import only from it (or dqn), and its one Pong emulator stands in
for the seed preset's own env."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import torch

import palace.predictions
from palace.demos import lab

PREDICTIONS = Path(palace.predictions.__file__).parent


def _imported_modules(path: Path) -> set[str]:
    modules = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module:
            modules.add(node.module)
        elif isinstance(node, ast.Import):
            modules.update(alias.name for alias in node.names)
    return modules


def test_predictions_import_from_the_lab_never_from_a_rooms_demo_module():
    files = sorted(PREDICTIONS.glob("*.py"))
    assert len(files) >= 6  # __init__ and one module per room
    for path in files:
        demos = {m for m in _imported_modules(path) if m.startswith("palace.demos")}
        assert demos <= {"palace.demos.lab"}, f"{path.name} imports {sorted(demos)}"


def test_the_seed_pipeline_around_the_shared_emulator_plays_like_make_env():
    from dqn.envs import make_env

    own = make_env(lab.seed_config())
    try:
        with lab.one_torch_thread():
            shared = lab.seed_pong_env()
            assert shared.unwrapped is lab.pong_env().unwrapped
            for env in (shared, own):
                env.reset(seed=3)
            for action in (0, 2, 3, 2, 0):
                a, ra, *_ = shared.step(action)
                b, rb, *_ = own.step(action)
                assert torch.equal(a, b) and ra == rb
    finally:
        own.close()


def test_a_plain_reset_replays_the_same_game_whatever_seed_was_used_before():
    # What lets every room share one emulator: a demo's plain reset() does not depend on the
    # seed another room's demo reset it with.
    with lab.one_torch_thread():
        env = lab.pong_env()

        def game() -> np.ndarray:
            frames = [env.reset()[0]]
            frames += [env.step(i % 4)[0] for i in range(80)]
            return np.stack(frames)

        env.reset(seed=0)
        first = game()
        env.reset(seed=11)
        env.step(2)
        assert np.array_equal(game(), first)
