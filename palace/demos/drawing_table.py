"""Drawing Table demos: a real Pong frame through the article's preprocessing wrapper.

Every demo plays the real ALE emulator (PongNoFrameskip-v4) and calls the real
`dqn.preprocessing.PreprocessingWrapper` methods. The emulator is created once and shared
(`palace.demos.lab.pong_env`, behind a lock, since the TUI runs demos in worker threads);
torch and gymnasium are imported only when a demo first runs, so importing this module stays
cheap.
"""

from __future__ import annotations

from typing import Annotated

import numpy as np

from palace.demos.base import Choice, Range, demo
from palace.demos.blocks import Block, Image, Series, Table, Text
from palace.demos.lab import one_torch_thread, pong_env, wrapper

# Pong's playfield lies between the white top and bottom borders; the ball is the only white
# (236, 236, 236) thing inside it, 2 pixels wide and 4 tall.
PLAYFIELD_ROWS = (34, 194)
BALL_RGB = (236, 236, 236)
# The ball is served about 60 emulator frames after a reset; before that the court is empty.
FIRST_BALL_FRAME = 60


def ball_position(frame: np.ndarray) -> tuple[float, float] | None:
    """(row, column) of the ball's centre in a raw RGB frame, or None while it is not in play."""
    top, bottom = PLAYFIELD_ROWS
    rows, cols = np.nonzero((frame[top:bottom] == BALL_RGB).all(axis=2))
    if len(rows) == 0:
        return None
    return float(rows.mean() + top), float(cols.mean())


def _raw_frame_after(frames: int) -> np.ndarray:
    env = pong_env()
    frame, _ = env.reset()
    for _ in range(frames):
        frame, *_ = env.step(0)
    return frame


@demo("One Pong frame through every preprocessing step")
def preprocessing_steps(
    frame: Annotated[int, Range(0, 400)] = 70,
    interpolation: Annotated[str, Choice("nearest", "bilinear")] = "nearest",
) -> list[Block]:
    """A real frame, then gray, then 84×84: the shape and number of values after each step.

    `frame` is how many emulator frames to play (NOOP) after the reset; the ball is served
    around frame 60.
    """
    with one_torch_thread():
        raw = _raw_frame_after(frame)
        prep = wrapper(interpolation_mode=interpolation)
        gray = prep._grayscale_frame(raw)
        small = prep._resize_frame(gray)
    raw_values = raw.size
    gray_values = gray.numel()
    small_values = small.numel()
    reduction = (gray_values - small_values) / gray_values
    ball = ball_position(raw)
    ball_text = (f"The ball is at row {ball[0]:.1f}, column {ball[1]:.1f} of the raw frame."
                 if ball else "The ball is not in play on this frame (it is served around frame 60).")
    rows = [
        ["raw RGB frame", "×".join(map(str, raw.shape)), f"{raw_values:,}", str(raw.dtype), "—"],
        ["_grayscale_frame", "×".join(map(str, gray.shape)), f"{gray_values:,}", str(gray.dtype).replace("torch.", ""),
         f"−{1 - gray_values / raw_values:.0%}"],
        ["_resize_frame", "×".join(map(str, small.shape)), f"{small_values:,}", str(small.dtype).replace("torch.", ""),
         f"−{reduction:.0%}"],
    ]
    return [
        Image(raw, title=f"Raw frame {frame}", caption="210×160 RGB: scoreboard, left paddle (computer), "
                                                      "ball, right paddle (ours)"),
        Image(gray[0].numpy(), title="Grayscale", caption="mean of R, G and B"),
        Image(small[0].numpy(), title=f"84×84 ({interpolation})", caption="what one slice of the state looks like"),
        Table(["step", "shape", "values", "dtype", "vs previous"], rows, title="Pixel counts"),
        Text(f"{raw_values:,} → {gray_values:,} → {small_values:,} values: the resize alone removes "
             f"{reduction:.1%} of the gray frame ((33,600 − 7,056) / 33,600). {ball_text}"),
    ]


@demo("How far the ball moves between kept frames")
def skip_frames(
    skip: Annotated[int, Range(0, 12)] = 4,
    blocks: Annotated[int, Range(2, 8)] = 4,
) -> list[Block]:
    """Plays `blocks` skip blocks with `_skip_frames` and tracks the ball in each kept frame.

    A table compares several skips: frames per block, per agent step, and the ball's jump.
    """
    compared = sorted({0, 2, 4, 8, skip})
    rows = []
    kept_frames: list[np.ndarray] = []
    with one_torch_thread():
        for each in compared:
            prep = wrapper(skip=each)
            prep.reset()
            env = pong_env()
            for _ in range(FIRST_BALL_FRAME):  # wait for the serve, so there is a ball to follow
                env.step(0)
            start = env.unwrapped.ale.getEpisodeFrameNumber()
            positions = []
            frames_here = []
            for _ in range(blocks):
                frame, *_ = prep._skip_frames(0)
                positions.append(ball_position(frame))
                frames_here.append(frame)
            played = env.unwrapped.ale.getEpisodeFrameNumber() - start
            jumps = [float(np.hypot(b[0] - a[0], b[1] - a[1]))
                     for a, b in zip(positions, positions[1:], strict=False) if a is not None and b is not None]
            mean_jump = f"{np.mean(jumps):.1f}" if jumps else "ball out of play"
            rows.append([each, each + 1, played, (each + 1) * 4, mean_jump])
            if each == skip:
                kept_frames = frames_here
    images: list[Block] = [
        Image(np.ascontiguousarray(f[PLAYFIELD_ROWS[0]:PLAYFIELD_ROWS[1]]),
              title=f"kept frame {i + 1}", caption=f"after {(i + 1) * (skip + 1)} frames of this demo")
        for i, f in enumerate(kept_frames)
    ]
    return images + [
        Table(["skip", "frames per block", f"frames in {blocks} blocks", "frames per agent step (4 blocks)",
               "ball jump per kept frame (px)"], rows, title="Skips compared (NOOP, ball in play)"),
        Text(f"With skip {skip} the action is repeated {skip + 1} times and only the last frame is kept. "
             f"The article's step runs 4 blocks, so one agent step advances {4 * (skip + 1)} emulator "
             "frames; the Nature paper repeats each action 4 times and its stacks overlap."),
    ]


@demo("The four stacked frames, padding at reset, and the uint8 trap")
def frame_stack(
    steps: Annotated[int, Range(0, 40)] = 5,
) -> list[Block]:
    """The state after reset (four copies), after `steps` agent steps, and a padded short stack."""
    import torch

    with one_torch_thread():
        prep = wrapper()
        first, _ = prep.reset()
        state = first
        for _ in range(steps):
            state, *_ = prep.step(2)  # UP, so the paddle moves through the stack
        blank, blank_reward = prep._finish_concatenate_frames([first[0:1], state[3:4]], [0.0, 1.0])
    reset_copies = all(torch.equal(first[0], first[i]) for i in range(4))
    rows = []
    for i in range(state.shape[0]):
        changed = "—" if i == 0 else f"{int((state[i] != state[i - 1]).sum()):,}"
        rows.append([i, f"{float(state[i].float().mean()):.1f}", int(state[i].max()), changed])
    as_floats = state.float().div(255.0)
    trap = as_floats.to(torch.uint8)
    return [
        *[Image(state[i].numpy(), title=f"frame {i}", caption=f"slice {i} of the state") for i in range(4)],
        Table(["slice", "mean pixel", "max pixel", "pixels changed vs previous"], rows,
              title=f"State after {steps} steps: {tuple(state.shape)} {str(state.dtype).replace('torch.', '')}"),
        Text(f"**At reset** the stack is one frame and three clones: all four slices equal = {reset_copies}. "
             f"**At an episode end** a short stack is padded the same way: 2 real frames with rewards "
             f"[0, 1] give a state of shape {tuple(blank.shape)} and reward {blank_reward:g} (padding adds no "
             "reward; the article's padding repeated the last one and would have said 3)."),
        Table(["stored as", "non-zero pixels", "max"],
              [["uint8 0–255 (correct)", f"{int((state != 0).sum()):,}", int(state.max())],
               ["÷255 floats cast to uint8 (the bug)", f"{int((trap != 0).sum()):,}", int(trap.max())]],
              title="The uint8 trap: normalise before storing and the state turns black"),
    ]


@demo("Pong's 6 actions reduced to 3")
def action_space(
    draws: Annotated[int, Range(10, 10_000)] = 1_000,
    check_frames: Annotated[int, Range(0, 600)] = 150,
    seed: Annotated[int, Range(0, 10_000)] = 0,
) -> list[Block]:
    """The mapping table, `draws` random env actions folded to 3, and proof that FIRE does nothing."""
    from dqn.actions import ENV_ACTION_NAMES, MODEL_ACTION_NAMES, map_env2model, map_env_action

    mapping = []
    for env_action, name in enumerate(ENV_ACTION_NAMES):
        reduced = map_env_action(env_action)
        model = map_env2model(reduced)
        mapping.append([env_action, name, reduced, ENV_ACTION_NAMES[reduced], model, MODEL_ACTION_NAMES[model]])
    with one_torch_thread():
        env = pong_env()
        env.action_space.seed(seed)
        sampled = [int(env.action_space.sample()) for _ in range(draws)]
        ale = env.unwrapped.ale
        console_action = ale.getMinimalActionSet()  # env action index -> the console's action code
        env.reset()
        start = ale.cloneState()  # rewinding to it is ~400× cheaper than a reset
        same = {}
        for plain, fired in ((0, 1), (2, 4), (3, 5)):
            runs = []
            for action in (plain, fired):
                ale.restoreState(start)
                screens, memories = [], []
                for _ in range(check_frames):
                    ale.act(console_action[action])
                    screens.append(ale.getScreen())  # palette indices: same picture iff equal
                    memories.append(ale.getRAM())
                runs.append((screens, memories))
            (screens_a, ram_a), (screens_b, ram_b) = runs
            pictures = all(np.array_equal(x, y) for x, y in zip(screens_a, screens_b, strict=True))
            # Which of the console's 128 bytes of RAM ever differ between the two runs.
            ram_bytes = sorted({int(i) for x, y in zip(ram_a, ram_b, strict=True) for i in np.flatnonzero(x != y)})
            same[(plain, fired)] = (pictures, ram_bytes)
    counts = {index: 0 for index in range(len(MODEL_ACTION_NAMES))}
    for action in sampled:
        counts[map_env2model(map_env_action(action))] += 1
    return [
        Table(["env action", "name", "map_env_action", "as", "model index", "model name"], mapping,
              title="Six env actions, three model actions"),
        Table(["model action", "draws", "share"],
              [[MODEL_ACTION_NAMES[i], n, f"{n / draws:.1%}"] for i, n in counts.items()],
              title=f"{draws:,} random env actions, reduced"),
        Table(["plain", "with FIRE", f"same picture on all {check_frames} frames", "RAM bytes that differ"],
              [[ENV_ACTION_NAMES[p], ENV_ACTION_NAMES[f], "yes" if pictures else "no",
                ", ".join(map(str, ram)) or "none"] for (p, f), (pictures, ram) in same.items()],
              title="Does FIRE change anything in Pong?"),
        Text("Each pair of actions draws exactly the same game, frame after frame; the only trace of the "
             "button is one byte of the console's memory, which the game never turns into anything visible. "
             "So the model only "
             "needs NOOP, DOWN (env LEFT, 3) and UP (env RIGHT, 2). A random env action still lands on "
             "each of the three about a third of the time."),
    ]


@demo("The reward signal of a random agent")
def reward_signal(
    steps: Annotated[int, Range(5, 40)] = 25,
    seed: Annotated[int, Range(0, 10_000)] = 0,
) -> list[Block]:
    """A random agent plays `steps` agent steps through the real wrapper; every reward it gets."""
    import random

    from dqn.actions import MODEL_ACTIONS

    picker = random.Random(seed)
    rewards: list[float] = []
    with one_torch_thread():
        prep = wrapper()
        _, info = prep.reset()
        start = info.get("episode_frame_number", 0)
        for _ in range(steps):
            _, reward, terminated, truncated, info = prep.step(picker.choice(MODEL_ACTIONS))
            rewards.append(reward)
            if terminated or truncated:
                break
        frames = info.get("episode_frame_number", 0) - start
    total = [sum(rewards[: i + 1]) for i in range(len(rewards))]
    won = sum(r > 0 for r in rewards)
    lost = sum(r < 0 for r in rewards)
    marks = [(float(i + 1), "+1" if r > 0 else "−1") for i, r in enumerate(rewards) if r != 0]
    return [
        Series([float(i + 1) for i in range(len(rewards))], {"reward": rewards, "running total": total},
               title="Reward per agent step", x_label="agent step", y_label="reward", marks=marks),
        Table(["agent steps", "emulator frames", "points won (+1)", "points lost (−1)", "silent steps (0)"],
              [[len(rewards), frames, won, lost, len(rewards) - won - lost]], title="What the environment said"),
        Text("The environment only speaks when a point is scored: +1 for us, −1 for the opponent, and 0 on "
             "every other step. Nobody says which of the many earlier moves lost the point; learning to "
             "connect a late reward to the actions that caused it is the agent's job."),
    ]
