"""Level-1 cases for sampling from the replay buffer (room 3, the Plumb Line).

Sampling is random, so these cases check what must hold for any right answer (distinct slots,
only written slots, every slot reachable, a LongTensor) rather than one exact draw.
"""

from __future__ import annotations

from typing import Any

import torch

from dqn.replay import ReplayBuffer
from palace.workshop.families import Case, family, patch_method


def _buffer(size: int, count: int, pos: int | None = None, seed: int = 0) -> ReplayBuffer:
    buffer = ReplayBuffer(size, (2,), 8, state_dtype=torch.float32, seed=seed)
    buffer.count = count
    buffer.pos = count % size if pos is None else pos
    return buffer


def _positions_check(size: int, count: int, batch: int, draws: int):
    def check(expected: Any, got: Any) -> str | None:
        if isinstance(got, str):
            return got
        seen: torch.Tensor = got
        if draws * batch >= 4 * count:
            old = (seen[:count] == 0).nonzero().flatten().tolist()
            if old:
                return (f"over {draws} batches of {batch} from {count} filled slots, slots "
                        f"{old[:5]}{'…' if len(old) > 5 else ''} were never drawn: every stored "
                        "transition must be reachable")
            share = seen.float() / seen.sum()
            if float(share.max()) > 3.0 / count:
                return (f"slot {int(share.argmax())} was drawn {float(share.max()):.1%} of the time; "
                        f"uniform sampling gives each about {1 / count:.1%}")
        return None
    return check


@family("dqn.replay:ReplayBuffer._sample_positions",
        plug=patch_method(ReplayBuffer, "_sample_positions"), extra_probes=("streaks",))
def sample_positions_cases() -> list[Case]:
    def draw(size: int, count: int, batch: int, draws: int, pos: int | None = None):
        def run(fn):
            buffer = _buffer(size, count, pos)
            seen = torch.zeros(size, dtype=torch.long)
            for _ in range(draws):
                positions = fn(buffer, batch)
                if not isinstance(positions, torch.Tensor):
                    return (f"returned {type(positions).__name__}, expected a torch tensor of "
                            "positions (torch.from_numpy(...) turns numpy's into one)")
                if positions.dtype != torch.int64 or positions.dim() != 1:
                    return f"returned dtype {positions.dtype}, shape {list(positions.shape)}; expected int64 [{batch}]"
                if len(positions) != batch:
                    return f"returned {len(positions)} positions, expected {batch}"
                if len(set(positions.tolist())) != batch:
                    return "a batch holds the same slot twice: sample without replacement"
                if int(positions.min()) < 0 or int(positions.max()) >= count:
                    return (f"slot {int(positions.max())} is drawn but only slots 0..{count - 1} "
                            "were written")
                seen += torch.bincount(positions, minlength=size)
            return seen
        return run

    def too_many(fn):
        try:
            fn(_buffer(50, 10), 20)
        except ValueError:
            return None
        except Exception as exc:  # noqa: BLE001 - the learner's code may raise anything
            return f"asking for 20 of 10 raised {type(exc).__name__}, expected ValueError"
        return "asking for 20 distinct transitions from 10 must raise ValueError"

    return [
        Case("30 of 100 slots written: draw only those", draw(100, 30, 8, 60), _positions_check(100, 30, 8, 60)),
        Case("a full buffer that wrapped (pos 37): every slot reachable, uniformly",
             draw(100, 100, 16, 150, pos=37), _positions_check(100, 100, 16, 150)),
        Case("batch = count: every written slot once", draw(50, 12, 12, 3), _positions_check(50, 12, 12, 3)),
        Case("one transition, batch of 1", draw(10, 1, 1, 3), _positions_check(10, 1, 1, 3)),
        Case("a batch larger than what is stored", lambda fn: too_many(fn),
             lambda expected, got: got),
    ]


# ---------------------------------------------------------------- the frame buffer's stacks
def _episodes_buffer(lengths: tuple[int, ...], size: int = 64, stack: int = 4):
    """A FrameReplayBuffer holding whole episodes of distinct 3x3 frames, stacked as at reset."""
    from dqn.replay import Experience
    from dqn.replay_frames import FrameReplayBuffer

    buffer = FrameReplayBuffer(size, (3, 3), stack, batch_size=4, seed=0)
    value = 0
    for length in lengths:
        frames = [torch.full((3, 3), value + i, dtype=torch.uint8) for i in range(length + 1)]
        value += length + 1
        window = [frames[0]] * stack  # the reset state: the first frame repeated
        for t in range(length):
            state = torch.stack(window)
            window = window[1:] + [frames[t + 1]]
            buffer.store(Experience(state, 0, 0.0, torch.stack(window), t == length - 1))
    return buffer


def _stacks_of(lengths: tuple[int, ...], size: int = 64, next_states: bool = False):
    def run(fn):
        buffer = _episodes_buffer(lengths, size)
        slots = torch.nonzero(buffer.valid).squeeze(1)
        if next_states:
            slots = (slots + 1) % buffer.size
        return fn(buffer, slots)
    return run


@family("dqn.replay_frames:FrameReplayBuffer._stacks")
def frame_stacks_cases() -> list[Case]:
    return [
        Case("one episode of 6 steps: every state's 4 frames", _stacks_of((6,))),
        Case("two episodes: the second one's first states are padded with its own first frame",
             _stacks_of((5, 4))),
        Case("the next states of two episodes", _stacks_of((5, 4), next_states=True)),
        Case("three short episodes (2 steps each)", _stacks_of((2, 2, 2))),
        Case("a buffer that wrapped around (size 12, 3 episodes)", _stacks_of((5, 6, 4), size=12)),
    ]
