"""Pong in the palace: a human (or an agent) plays real ALE Pong one emulator frame at a time.

No Textual here: the play screen drives a `PongSession` from a thread worker and draws what
each `tick` returns. The session also keeps what the agent would see (the article's
`PreprocessingWrapper` applied to the live frames), the network's Q-values for it, and, for a
human game, the transitions of that game in a `ReplayBuffer` ("your" experience).
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dqn.actions import MODEL_ACTION_NAMES, map_env2model

NOOP, UP, DOWN = 0, 2, 3  # Pong's env actions (UP is "RIGHT", DOWN is "LEFT" in ALE's names)
NATIVE_FPS = 60  # the Atari 2600 draws 60 frames a second
PLAYER_Y_RAM = 51  # RAM byte with the right (our) paddle's vertical position; smaller is higher
BUFFER_FILE = "my-pong-buffer.pth"
# The saved buffer of the learner's own games keeps the newest this many transitions: each game
# is appended, and past the capacity the oldest are overwritten (a circular buffer, as the
# Plumb Line's card says).
BUFFER_CAPACITY = 10_000


class ActionHold:
    """Turns key presses into a held action: terminals send presses and repeats, never releases.

    A single press is a tap: its action is played for `tap_frames` emulator frames, which moves
    the paddle a few pixels (ALE's paddle has inertia: 2 frames of UP move it about 9 px of the
    court's 165, 15 frames about 70). Presses of the same key less than `repeat_gap` seconds
    apart are the terminal's auto-repeat of a held key (about 30 a second once its delay has
    passed): each keeps the action on for `repeat_hold` seconds more, so a held key moves the
    paddle steadily. After the last key event the action falls back to NOOP; the opposite key
    switches at once.
    """

    def __init__(self, tap_frames: int = 2, repeat_hold: float = 0.08,
                 repeat_gap: float = 0.1) -> None:
        if not (1 <= tap_frames <= 30):
            raise ValueError(f"tap_frames {tap_frames} is outside 1..30")
        if not (0 < repeat_hold <= 1.0 and 0 < repeat_gap <= 1.0):
            raise ValueError("hold times must satisfy 0 < repeat_hold, repeat_gap <= 1 s")
        self.tap_frames = tap_frames
        self.repeat_hold = repeat_hold
        self.repeat_gap = repeat_gap
        self._action = NOOP
        self._frames_left = 0  # frames still owed to the last tap
        self._until = 0.0  # a held key's action lasts until then
        self._last_press = -1e9

    def press(self, action: int, now: float | None = None) -> None:
        now = time.monotonic() if now is None else now
        repeating = action == self._action and now - self._last_press < self.repeat_gap
        if action != self._action:
            self._until = 0.0  # the other key: switch at once
        self._action = action
        self._frames_left = max(self._frames_left if repeating else 0, self.tap_frames)
        if repeating:
            self._until = max(self._until, now + self.repeat_hold)
        self._last_press = now

    def current(self, now: float | None = None) -> int:
        """The action for the next emulator frame (a tap's frames are used up one by one)."""
        now = time.monotonic() if now is None else now
        if self._frames_left > 0:
            self._frames_left -= 1
            return self._action
        return self._action if now < self._until else NOOP

    def release(self) -> None:
        self._action, self._until, self._frames_left = NOOP, 0.0, 0


@dataclass
class Tick:
    """What one tick produced, for the screen (and the benchmark)."""

    frame: np.ndarray  # (210, 160, 3) uint8, the last emulated frame
    state: np.ndarray  # (4, 84, 84) uint8, the agent's view
    q_values: np.ndarray | None  # one per model action, when a network is loaded
    greedy: str | None  # the greedy action's name
    action: int  # the env action sent on the last emulated frame
    score: tuple[int, int]  # (computer, you)
    frame_number: int
    game_over: bool
    timings: dict[str, float] = field(default_factory=dict)  # seconds per stage this tick


class AgentView:
    """The article's preprocessing on live frames: every (skip+1)-th frame, gray, 84×84, stack 4."""

    def __init__(self, wrapper: Any) -> None:
        self._wrapper = wrapper  # a PreprocessingWrapper: its own methods do the work
        self.period = wrapper._skip + 1
        self.depth = wrapper._concatenate
        self.frames: list[Any] = []

    def reset(self, frame: np.ndarray) -> np.ndarray:
        first = self._kept(frame)
        self.frames = [first] * self.depth  # reset padding, as PreprocessingWrapper.reset does
        return self.state()

    def push(self, frame: np.ndarray) -> np.ndarray:
        self.frames = self.frames[1:] + [self._kept(frame)]
        return self.state()

    def state(self) -> np.ndarray:
        import torch

        return torch.cat(self.frames, dim=0).numpy()

    def _kept(self, frame: np.ndarray) -> Any:
        return self._wrapper._resize_frame(self._wrapper._grayscale_frame(frame))


class PongSession:
    """One game of real ALE Pong, advanced a drawn frame at a time.

    mode "play": the learner's held key is the action; "watch": the agent acts (ε-greedy,
    a new decision every `skip+1` × 4 frames, the span of one article step) or, with no agent,
    a random policy.
    """

    def __init__(self, *, mode: str = "play", agent: Any = None, epsilon: float = 0.05,
                 seed: int | None = None, speed: float = 1.0, draw_fps: int = 30,
                 max_frames: int | None = None, record: bool = True,
                 hold: ActionHold | None = None) -> None:
        import gymnasium as gym

        from dqn.envs import register_ale
        from dqn.preprocessing import PreprocessingWrapper

        if mode not in ("play", "watch"):
            raise ValueError(f"mode must be play or watch, not {mode!r}")
        if not 0.1 <= speed <= 4.0:
            raise ValueError(f"speed {speed} is outside 0.1..4 (1 = the Atari's own 60 frames/s)")
        if not 0.0 <= epsilon <= 1.0:
            raise ValueError(f"epsilon {epsilon} is outside 0..1")
        register_ale()
        import torch

        # One 84×84 stack and one forward pass per kept frame are tiny: a second intra-op
        # thread only adds hand-over cost, and competes with the UI thread for the cores.
        torch.set_num_threads(1)
        self.mode = mode
        self.agent = agent
        self.epsilon = epsilon
        self.seed = seed
        self.speed = speed
        self.draw_fps = draw_fps
        self.hold = hold or ActionHold()
        kwargs = {"max_episode_steps": max_frames} if max_frames else {}
        self.env = gym.make("PongNoFrameskip-v4", **kwargs)
        self.view = AgentView(PreprocessingWrapper(self.env))
        self._network = agent.q_online if agent is not None else _untrained_network()
        self._rng = np.random.default_rng(seed)
        self.record = record and mode == "play"
        self.replay_buffer = None
        self._stored = self._saved = 0  # transitions remembered / already appended to the file
        self.saved_total = 0  # transitions in the saved file after the last save
        self.games = 0  # games started, restarts included
        self.reset()

    # ---- game flow ----
    def reset(self) -> None:
        frame, _ = self.env.reset(seed=self.seed)
        self.games += 1
        self.frame = frame
        self.state = self.view.reset(frame)
        self.score = [0, 0]
        self.frame_number = 0
        self.game_over = False
        self.agent_action = NOOP
        self.last_action = NOOP
        self._credit = 0.0  # emulator frames owed at this speed (fractional)
        self._window_actions: Counter[int] = Counter()
        self.actions_sent: Counter[int] = Counter()  # env action -> frames it was played
        self._window_reward = 0.0
        self.q_values = self._q_values(self.state)

    @property
    def frames_per_tick(self) -> float:
        return NATIVE_FPS * self.speed / self.draw_fps

    def tick(self, now: float | None = None) -> Tick:
        """Emulate the frames due for one drawn frame, keeping the agent's view up to date."""
        timings = {"emulation": 0.0, "preprocessing": 0.0, "q_values": 0.0}
        self._credit += self.frames_per_tick
        while self._credit >= 1.0 and not self.game_over:
            self._credit -= 1.0
            action = self._choose(now)
            start = time.perf_counter()
            frame, reward, terminated, truncated, _ = self.env.step(action)
            timings["emulation"] += time.perf_counter() - start
            self.frame, self.last_action = frame, action
            self.frame_number += 1
            if reward > 0:
                self.score[1] += 1
            elif reward < 0:
                self.score[0] += 1
            self._window_actions[action] += 1
            self.actions_sent[action] += 1
            self._window_reward += float(reward)
            if self.frame_number % self.view.period == 0 or terminated or truncated:
                start = time.perf_counter()
                previous = self.state
                self.state = self.view.push(frame)
                timings["preprocessing"] += time.perf_counter() - start
                self._remember(previous, self.state, terminated)
                start = time.perf_counter()
                self.q_values = self._q_values(self.state)
                timings["q_values"] += time.perf_counter() - start
            self.game_over = terminated or truncated
        return Tick(self.frame, self.state, self.q_values, self.greedy_name(), self.last_action,
                    (self.score[0], self.score[1]), self.frame_number, self.game_over, timings)

    def greedy_name(self) -> str | None:
        if self.q_values is None:
            return None
        return MODEL_ACTION_NAMES[int(np.argmax(self.q_values))]

    def _choose(self, now: float | None) -> int:
        if self.mode == "play":
            return self.hold.current(now)
        decision_period = self.view.period * self.view.depth
        if self.frame_number % decision_period == 0:
            if self.agent is None or self._rng.random() < self.epsilon:
                self.agent_action = int(self._rng.choice([NOOP, DOWN, UP]))
            else:
                from dqn.actions import map_model_action

                self.agent_action = map_model_action(int(np.argmax(self.q_values)))
        return self.agent_action

    def _q_values(self, state: np.ndarray) -> np.ndarray:
        import torch

        with torch.inference_mode():
            x = torch.from_numpy(state).float().div_(255.0).unsqueeze_(0)
            return self._network(x)[0].numpy().copy()

    # ---- the learner's own experience ----
    def _remember(self, state: np.ndarray, next_state: np.ndarray, terminated: bool) -> None:
        if not self.record:
            return
        if self.replay_buffer is None:
            from dqn.replay import ReplayBuffer

            self.replay_buffer = ReplayBuffer(BUFFER_CAPACITY, (4, 84, 84), 32,
                                              map_env2model=map_env2model)
        from dqn.replay import Experience

        # The action of a transition: the one held for most of its frames.
        action = self._window_actions.most_common(1)[0][0] if self._window_actions else NOOP
        self.replay_buffer.store(Experience(state, action, self._window_reward, next_state, terminated))
        self._stored += 1
        self._window_actions.clear()
        self._window_reward = 0.0

    def save_buffer(self, folder: Path) -> Path | None:
        """Append this session's new transitions to the saved buffer of the learner's own play
        (up to BUFFER_CAPACITY, the oldest overwritten past it); `saved_total` is its length.

        A saved file that cannot be read is left as it is (ReplayFileError), never replaced."""
        new = self._stored - self._saved
        if self.replay_buffer is None or new <= 0:
            return None
        from dqn.replay import Experience, ReplayBuffer

        path = Path(folder) / BUFFER_FILE
        mine = self.replay_buffer
        if path.exists():
            saved = ReplayBuffer.from_file(path, map_env2model=map_env2model)
            if saved.size != BUFFER_CAPACITY or saved.state_shape != mine.state_shape:
                older = saved  # another capacity: keep its newest transitions, in order
                saved = ReplayBuffer(BUFFER_CAPACITY, mine.state_shape, 32,
                                     map_env2model=map_env2model)
                _append(saved, older, len(older), Experience)
        else:
            saved = ReplayBuffer(BUFFER_CAPACITY, mine.state_shape, 32, map_env2model=map_env2model)
        _append(saved, mine, min(new, len(mine)), Experience)
        saved.save(path)
        self._saved = self._stored
        self.saved_total = len(saved)
        return path

    def player_paddle_y(self) -> int:
        """Our paddle's height from the console's RAM (smaller = higher on screen)."""
        return int(self.env.unwrapped.ale.getRAM()[PLAYER_Y_RAM])

    def close(self) -> None:
        self.env.close()


def _append(target: Any, source: Any, newest: int, experience: Any) -> None:
    """Store the `newest` transitions of a circular ReplayBuffer into `target`, oldest first."""
    for back in range(newest, 0, -1):
        slot = (source.pos - back) % source.size
        target.store(experience(source.states[slot], int(source.actions[slot]),
                                float(source.rewards[slot]), source.next_states[slot],
                                bool(source.done[slot])))


def _untrained_network() -> Any:
    import torch

    from dqn.network import Network

    generator_state = torch.random.get_rng_state()
    torch.manual_seed(0)  # the same untrained network every time, so its Q-values are comparable
    network = Network(input_size=4, actions=3).eval()
    torch.random.set_rng_state(generator_state)
    return network


def load_pong_agent(path: str | Path) -> Any:
    """An agent from a checkpoint that can play Pong from 4×84×84 states with 3 actions."""
    from dqn.checkpoint import load_agent

    agent = load_agent(path, "cpu", expect_obs_shape=(4, 84, 84), expect_n_actions=3)
    agent.q_online.eval()
    return agent
