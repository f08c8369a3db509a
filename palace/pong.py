"""Pong in the palace: a human (or an agent) plays real ALE Pong one emulator frame at a time.

No Textual here: the play screen drives a `PongSession` from a thread worker and draws what
each `tick` returns. The session also keeps what the agent would see (its own training
pipeline applied to the live frames: see `palace.pong_views`), the network's Q-values for it,
and, for a human game, the transitions of that game in a `ReplayBuffer` ("your" experience).

The palace ships a trained agent (`SHIPPED_AGENT`, trained by `palace train --preset pong`; its
run is in `palace/agents/`): `palace watch` plays it, `palace play` shows its Q-values.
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
    q_names: tuple[str, ...] = MODEL_ACTION_NAMES  # the action of each Q-value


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
        from palace.pong_views import view_for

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
        config = agent.config if agent is not None else None
        self.view = view_for(self.env, config)  # the agent's own pipeline, frame by frame
        self._noop_max = config.noop_max if config is not None and config.pipeline == "atari" else 0
        self._network = None if agent is not None else _untrained_network()
        self.q_names = action_names(agent)
        self._rng = np.random.default_rng(seed)
        self.record = record and mode == "play"
        # "Your" experience is kept in the article's format (3 actions), whatever the agent's.
        self._record_view = None
        if self.record:
            self._record_view = self.view if agent is None else view_for(self.env, None)
        self.replay_buffer = None
        self._stored = self._saved = 0  # transitions remembered / already appended to the file
        self.saved_total = 0  # transitions in the saved file after the last save
        self.games = 0  # games started, restarts included
        self.reset()

    # ---- game flow ----
    def reset(self) -> None:
        # A plain reset, never a seeded one: a seeded reset reloads the ROM (~0.3 CPU-s, at
        # every start and restart), and PongNoFrameskip-v4 has no sticky actions and a fixed
        # frame skip, so the emulator draws no random numbers: a seeded reset plays exactly the
        # frames a plain one does, whatever the seed (tests/test_pong_session.py pins it). The
        # seed drives the random policy and the no-op starts (`self._rng`).
        frame, _ = self.env.reset()
        if self.mode == "watch" and self._noop_max:
            # The no-op start of AtariPreprocessing, which the agent was trained and evaluated with.
            for _ in range(int(self._rng.integers(1, self._noop_max + 1))):
                frame, *_ = self.env.step(NOOP)
        self.games += 1
        self.frame = frame
        self.state = self.view.reset(frame)
        self._recorded = self._record_view.reset(frame) if self._record_view is not None else None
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
            ended = terminated or truncated
            start = time.perf_counter()
            state = self.view.after_frame(frame, self.frame_number, ended)
            if self._record_view is not None:
                self._record(state, frame, ended, terminated)
            timings["preprocessing"] += time.perf_counter() - start
            if state is not None:
                self.state = state
                start = time.perf_counter()
                self.q_values = self._q_values(self.state)
                timings["q_values"] += time.perf_counter() - start
            self.game_over = ended
        return Tick(self.frame, self.state, self.q_values, self.greedy_name(), self.last_action,
                    (self.score[0], self.score[1]), self.frame_number, self.game_over, timings,
                    self.q_names)

    def greedy_name(self) -> str | None:
        if self.q_values is None:
            return None
        return self.q_names[int(np.argmax(self.q_values))]

    def _choose(self, now: float | None) -> int:
        if self.mode == "play":
            return self.hold.current(now)
        if self.frame_number % self.view.decision_period == 0:
            if self.agent is None:
                self.agent_action = int(self._rng.choice([NOOP, DOWN, UP]))
            elif self._rng.random() < self.epsilon:
                # A random action among the agent's own (what evaluation draws from).
                self.agent_action = self.agent.map_model_action(
                    int(self._rng.integers(len(self.q_names))))
            else:
                self.agent_action = self.agent.map_model_action(int(np.argmax(self.q_values)))
        return self.agent_action

    def _q_values(self, state: np.ndarray) -> np.ndarray:
        import torch

        if self.agent is not None:
            return self.agent.q_values(state).numpy().copy()
        with torch.inference_mode():
            x = torch.from_numpy(state).float().div_(255.0).unsqueeze_(0)
            return self._network(x)[0].numpy().copy()

    # ---- the learner's own experience ----
    def _record(self, state: np.ndarray | None, frame: np.ndarray, ended: bool,
                terminated: bool) -> None:
        """Remember a transition of "your" game when the article's view makes a new state."""
        if self._record_view is not self.view:
            state = self._record_view.after_frame(frame, self.frame_number, ended)
        if state is not None:
            self._remember(self._recorded, state, terminated)
            self._recorded = state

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


# Pong's env actions by the way they move our (right) paddle: ALE's RIGHT is up, LEFT is down.
PADDLE_NAMES: tuple[str, ...] = ("NOOP", "FIRE", "UP", "DOWN", "UP+FIRE", "DOWN+FIRE")


def action_names(agent: Any) -> tuple[str, ...]:
    """The name of each of an agent's Q-values: 3 reduced model actions or Pong's 6."""
    if agent is None or agent.n_actions == len(MODEL_ACTION_NAMES):
        return MODEL_ACTION_NAMES
    return PADDLE_NAMES


SHIPPED_AGENT = Path(__file__).parent / "agents" / "pong.pt"


def shipped_agent() -> Path:
    """The trained agent that ships in the package, or a PalaceError saying it is missing."""
    from palace.errors import PalaceError

    if not SHIPPED_AGENT.is_file():
        raise PalaceError(f"{SHIPPED_AGENT}: no trained agent in this install; give a checkpoint "
                          "(palace train --preset pong makes one)")
    return SHIPPED_AGENT


def load_pong_agent(path: str | Path) -> Any:
    """An agent from a checkpoint that plays Pong from 4×84×84 states: the article's 3 actions
    or Pong's 6, trained on the article's pipeline or on Gymnasium's Atari one."""
    from dqn.checkpoint import CheckpointError, load_agent

    agent = load_agent(path, "cpu", expect_obs_shape=(4, 84, 84))
    config = agent.config
    if "Pong" not in config.env_id or config.pipeline not in ("article", "atari"):
        raise CheckpointError(f"{path}: an agent for {config.env_id} on the {config.pipeline!r} "
                              "pipeline, not a Pong player")
    if agent.n_actions not in (len(MODEL_ACTION_NAMES), len(PADDLE_NAMES)):
        raise CheckpointError(f"{path}: network with {agent.n_actions} actions; a Pong player "
                              f"has {len(MODEL_ACTION_NAMES)} or {len(PADDLE_NAMES)}")
    agent.q_online.eval()
    return agent
