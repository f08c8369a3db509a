"""The DQN agent: ε-greedy acting, the Bellman update, and a training loop that yields events.

`train` reads like the paper's loop: select_action, store, and every `train_frequency` steps
sample + update, then sync the target twin every C episodes or steps. Who runs the update (at
once, or on a second thread while the next steps are played: `overlap`) is the agent's
`learner`, from `dqn.overlap`.

The agent draws nothing and writes no files. `train` is a generator of `StepEvent` and
`EpisodeEvent`; whoever iterates it (the CLI, the TUI, a test) decides what to show or save.
The underscored methods the cards and the Workshop teach (`_train_q_online`, `_sample_targets`,
`_gradient_step`, `_sync_target`, `_update_q_target`, `_reduce_epsilon`, `_load_input`) keep
the article's names and are public API (docs/ARCHITECTURE.md).
"""

from __future__ import annotations

import math
import random
import weakref
from collections.abc import Callable, Iterator
from typing import Any

import gymnasium as gym
import torch
from torch import Tensor, nn, optim

from dqn.actions import (
    env_action_count,
    identity_action,
    map_env2model,
    map_env_action,
    map_model_action,
)
from dqn.agent_state import AgentState
from dqn.config import Config
from dqn.events import EpisodeEvent, StepEvent
from dqn.network import build_network
from dqn.overlap import Learner, build_learner
from dqn.replay_base import Experience, ReplayMemory
from dqn.schedules import exponential_epsilon, linear_epsilon, linear_learning_rate


def choose_device(name: str = "auto") -> torch.device:
    """`auto` picks CUDA when it is there, else the CPU; chosen once, when the agent is built."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(name)


def build_loss(name: str) -> nn.Module:
    """The loss between ŷ and y: MSE (the article) or Huber with δ = 1 (the paper)."""
    return {"mse": nn.MSELoss, "huber": nn.HuberLoss}[name]()


class AgentDQN(AgentState):
    """Online and target Q-networks, an optimizer, ε and the step/episode counters.

    `n_actions` is the number of model outputs; `env_actions` the size of the env's action
    space that random actions are drawn from (by default Pong's 6 when `reduce_actions`, else
    `n_actions`), so acting needs no env. Env seeding, the frame clock and the resume state
    (`state_dict`, `rng_state`) come from `dqn.agent_state.AgentState`.
    """

    def __init__(self, config: Config, obs_shape: tuple[int, ...], n_actions: int,
                 device: torch.device | str | None = None, env_actions: int | None = None) -> None:
        self.config = config
        # Process-wide torch settings this agent changes, put back by `close()`.
        self._torch_threads_before = torch.get_num_threads()
        if config.torch_threads > 0:
            # Process-wide; the thread pool for a small MLP costs more than it gains.
            torch.set_num_threads(config.torch_threads)
        self.device = choose_device(config.device) if device is None else torch.device(device)
        self._flush_denormal = flush = self.device.type == "cpu" and config.flush_denormal
        if flush:
            # Denormals are 100x slower in the CPU's float units; as Adam's running averages
            # shrink they appear all over an update. A per-thread CPU flag (MXCSR on x86).
            torch.set_flush_denormal(True)
        self.obs_shape = tuple(int(d) for d in obs_shape)
        self.n_actions = int(n_actions)
        # ε-greedy's random actions: drawn from the agent's own copy of the env's action space,
        # seeded at the first reset of each env (as the env's own space was before).
        self.action_space = gym.spaces.Discrete(
            env_action_count(config.reduce_actions, self.n_actions) if env_actions is None
            else int(env_actions))
        if config.reduce_actions:
            self.map_env_action: Callable[[int], int] = map_env_action
            self.map_model_action: Callable[[int], int] = map_model_action
            self.map_env2model: Callable[[int], int] = map_env2model
        else:
            self.map_env_action = self.map_model_action = self.map_env2model = identity_action

        self.q_online = self._new_network()
        self.q_target = self._new_network()
        self.q_target.load_state_dict(self.q_online.state_dict())
        self.q_online.train()
        self._freeze(self.q_target)
        # Who runs the updates: at once on this thread, or (overlap) on a second thread while
        # a copy one update behind (q_actor) plays. Built here: its copy's initialisation
        # draws from torch's generator, between the twins and the optimizer.
        self.learner: Learner = build_learner(self, config.overlap, flush)
        parameters = self.q_online.parameters()
        if config.optimizer == "rmsprop":
            self.optimizer: optim.Optimizer = optim.RMSprop(parameters, lr=config.learning_rate,
                                                            foreach=True)
        else:
            # The fused kernel updates all parameters in one pass: ~4× faster than the default
            # per-tensor loop on a CPU for the Nature CNN's 1.7M parameters (measured).
            self.optimizer = optim.Adam(parameters, lr=config.learning_rate,
                                        fused=self.device.type in ("cpu", "cuda"))
        self.loss_func = build_loss(config.loss)

        self.step = 0  # agent steps taken in training (env.step calls)
        self.episode = 0  # training episodes started
        self.frames = 0  # raw emulator frames seen in training
        self.epsilon = config.epsilon_start
        # ε-greedy's coin flips come from the agent's own generator, so a seed reproduces them.
        self._rng = random.Random(config.seed)
        self._seeded_envs: weakref.WeakSet[gym.Env] = weakref.WeakSet()
        self._last_frame_number: int | None = None
        # One reusable input tensor for acting: no allocation per step.
        self._act_input = torch.zeros((1, *self.obs_shape), dtype=torch.float32, device=self.device)
        self._pixels = len(self.obs_shape) == 3

    @classmethod
    def from_env(cls, config: Config, env: gym.Env, device: torch.device | str | None = None) -> AgentDQN:
        """An agent sized for `env`'s observations and (possibly reduced) actions."""
        from dqn.envs import n_actions

        return cls(config, tuple(env.observation_space.shape), n_actions(config, env), device,
                   env_actions=int(env.action_space.n))

    def _new_network(self) -> nn.Module:
        """A freshly initialised Q-network on the agent's device."""
        network = build_network(self.config, self.obs_shape, self.n_actions).to(self.device)
        if self.device.type == "cpu" and len(self.obs_shape) == 3:
            # oneDNN's CPU convolutions run faster on channels-last (NHWC) weights: one batch-32
            # Nature CNN update took 28 ms instead of 35 (measured). Only the memory layout
            # changes: same values, same state_dict, inputs may stay [B, C, H, W].
            network.to(memory_format=torch.channels_last)
        return network

    @staticmethod
    def _freeze(model: nn.Module) -> None:
        # The target twin is never trained: no dropout/batch-norm statistics, no gradients.
        model.eval()
        for parameter in model.parameters():
            parameter.requires_grad_(False)

    # ---- acting ----
    def _load_input(self, state: Any) -> Tensor:
        """Copy one state (torch or numpy, uint8 or float) into the reusable [1, ...] input."""
        x = self._act_input
        x[0].copy_(torch.as_tensor(state))
        if self._pixels:
            x.mul_(1.0 / 255.0)
        return x

    @property
    def q_actor(self) -> nn.Module:
        """The network that chooses actions: q_online itself, or with `overlap` a copy that lags
        one update behind (q_online is being trained on the learner thread meanwhile)."""
        return self.learner.q_actor

    def q_values(self, state: Any) -> Tensor:
        """Q-values of one state, one per model action (a CPU float tensor), for display."""
        with torch.inference_mode():
            return self.q_online(self._load_input(state))[0].cpu()

    def select_action(self, epsilon: float, state: Any, network: nn.Module | None = None,
                      coin: random.Random | None = None,
                      action_space: gym.spaces.Space[Any] | None = None) -> int:
        """ε-greedy: with probability ε a random env action (reduced), else the argmax of Q.

        Returns the env action to play (for Pong with reduced actions: 0, 3 or 2). The greedy
        choice asks `network`, by default the acting network (q_actor, see `overlap`). The coin
        is the agent's own generator unless `coin` is given, and the random action comes from
        the agent's `action_space` unless another is given (evaluation brings both its own).
        """
        coin = self._rng if coin is None else coin
        if coin.random() < epsilon:
            action_space = self.action_space if action_space is None else action_space
            return self.map_env_action(int(action_space.sample()))
        network = self.q_actor if network is None else network
        with torch.inference_mode():
            model_action = int(network(self._load_input(state)).argmax(dim=1))
        return self.map_model_action(model_action)

    # ---- learning ----
    def _train_q_online(self, replay_buffer: ReplayMemory) -> float | None:
        """One gradient step on a sampled batch; returns the loss, or None if the buffer is short.

        y = r + γ · max_a′ Q_target(s′, a′) · (1 − done),  ŷ = Q_online(s, a).
        """
        if not replay_buffer.enough():
            return None
        self.wait_for_learner()
        return self._gradient_step(*self._sample_targets(replay_buffer))

    def _sample_targets(self, replay_buffer: ReplayMemory) -> tuple[Tensor, Tensor, Tensor]:
        """A sampled batch's states, actions and Bellman targets y (from q_target, no grad)."""
        states, actions, rewards, next_states, done = replay_buffer.sample_batch()
        with torch.no_grad():
            next_q = self.q_target(next_states).max(dim=1).values
            y = rewards + self.config.gamma * next_q * (1.0 - done.float())
        return states, actions, y

    def _gradient_step(self, states: Tensor, actions: Tensor, y: Tensor) -> float:
        """One optimizer step of q_online towards y on ŷ = Q_online(s, a); returns the loss."""
        yhat = self.q_online(states).gather(dim=1, index=actions.unsqueeze(1)).squeeze(1)
        loss = self.loss_func(yhat, y)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if self.config.max_grad_norm > 0:
            nn.utils.clip_grad_norm_(self.q_online.parameters(), self.config.max_grad_norm)
        self.optimizer.step()
        return float(loss.detach())

    def wait_for_learner(self) -> None:
        """Finish the update in flight (overlap), and a target sync that waited for it.

        Called before the weights are read or saved; a no-op in the one-thread loop.
        """
        self.learner.wait()

    def _update_q_target(self, counter: int) -> bool:
        """Sync q_target from q_online when `counter` (episodes or steps) is a multiple of C.

        With overlap, a sync that falls while q_online is mid-update waits for that update.
        """
        if counter <= 0 or counter % self.config.target_update_interval != 0:
            return False
        self.learner.sync_target()
        return True

    def _sync_target(self) -> None:
        tau = self.config.tau
        if tau >= 1.0:
            self.q_target.load_state_dict(self.q_online.state_dict())
        else:
            with torch.no_grad():
                for target, online in zip(self.q_target.parameters(), self.q_online.parameters(), strict=True):
                    target.lerp_(online, tau)

    def _reduce_epsilon(self, epsilon: float) -> float:
        """The next ε: exponential per episode (seed preset) or linear in steps (others)."""
        c = self.config
        if c.epsilon_schedule == "exponential":
            return exponential_epsilon(epsilon, c.epsilon_min, c.epsilon_decay)
        return linear_epsilon(self.step, c.epsilon_start, c.epsilon_min, c.epsilon_decay_steps)

    def schedule_learning_rate(self) -> None:
        """Set the optimizer's rate for the next update from the step counter (linear decay when
        learning_rate_decay_steps is set; otherwise nothing changes). The learners call it while
        no update is in flight, so the overlapped loop stays exactly the one-thread loop."""
        c = self.config
        if c.learning_rate_decay_steps <= 0:
            return
        rate = linear_learning_rate(self.step, c.learning_rate, c.learning_rate_end,
                                    c.learning_rate_decay_steps)
        for group in self.optimizer.param_groups:
            group["lr"] = rate

    # ---- episodes ----
    def _done_flag(self, terminated: bool, truncated: bool) -> bool:
        # Only a real terminal state stops bootstrapping; a time limit does not, unless the
        # config keeps the article's joined done.
        return bool(terminated or truncated) if self.config.joined_done else bool(terminated)

    def fill(self, env: gym.Env, replay_buffer: ReplayMemory, percent: float = 100.0,
             progress: Callable[[int, int], None] | None = None) -> int:
        """Store random transitions until `percent` of the buffer's capacity is filled.

        `progress(done, target)` is called after each stored transition if given. Returns the
        number of transitions stored. Does not change step, episode or ε.
        """
        if not 0 <= percent <= 100:
            raise ValueError(f"fill: percent must be in [0, 100], got {percent}")
        target = int(replay_buffer.size * percent / 100)
        stored = 0
        while stored < target:
            state, _ = self._reset(env)
            while stored < target:
                action = self.map_env_action(int(self.action_space.sample()))
                next_state, reward, terminated, truncated, _ = env.step(action)
                replay_buffer.store(Experience(state, action, reward, next_state,
                                               self._done_flag(terminated, truncated)))
                stored += 1
                if progress is not None:
                    progress(stored, target)
                state = next_state
                if terminated or truncated:
                    break
        return stored

    def train(self, env: gym.Env, replay_buffer: ReplayMemory, steps: int | None = None,
              episodes: int | None = None) -> Iterator[StepEvent | EpisodeEvent]:
        """Train for `steps` more agent steps or `episodes` more episodes, yielding events.

        With neither given, the config's budget is used (total_steps if set, else episodes),
        counted from the agent's current counters. A step budget may stop mid-episode.
        """
        c = self.config
        if steps is None and episodes is None:
            if c.total_steps > 0:
                steps = max(c.total_steps - self.step, 0)
            else:
                episodes = max(c.episodes - self.episode, 0)
        if (steps is not None and steps < 0) or (episodes is not None and episodes < 0):
            raise ValueError("train: steps and episodes must be >= 0")
        last_step = self.step + steps if steps is not None else math.inf
        last_episode = self.episode + episodes if episodes is not None else math.inf
        # Updates start once the step counter has passed learning_starts *and* the buffer holds
        # that many transitions: a resumed run whose buffer could not be saved plays (at its
        # current ε, learning nothing) until the buffer is refilled, instead of learning from
        # the handful of transitions of its first episode.
        warm = min(c.learning_starts, replay_buffer.size // 2)
        per_step_epsilon = c.epsilon_schedule == "linear"
        sync_in_steps = c.target_update_unit == "steps"
        if self._flush_denormal:  # again: this thread may not be the one that built the agent
            torch.set_flush_denormal(True)

        with self.learner.training():
            try:
                while self.step < last_step and self.episode < last_episode:
                    state, _ = self._reset(env)
                    self.episode += 1
                    total_reward = 0.0
                    loss_sum, loss_count, length = 0.0, 0, 0
                    while True:
                        epsilon = self.epsilon
                        action = self.select_action(epsilon, state)
                        next_state, reward, terminated, truncated, info = env.step(action)
                        replay_buffer.store(Experience(state, action, reward, next_state,
                                                       self._done_flag(terminated, truncated)))
                        self.step += 1
                        length += 1
                        self.frames += self._count_frames(info)
                        total_reward += float(reward)
                        loss = None
                        if (self.step > c.learning_starts and self.step % c.train_frequency == 0
                                and len(replay_buffer) >= warm):
                            # sample + gradient step (with overlap: the previous update's loss)
                            loss = self.learner.update(replay_buffer)
                            if loss is not None:
                                loss_sum += loss
                                loss_count += 1
                        if sync_in_steps:
                            self._update_q_target(self.step)
                        if per_step_epsilon:
                            self.epsilon = self._reduce_epsilon(self.epsilon)
                        yield StepEvent(self.step, self.episode, float(reward), loss, epsilon,
                                        self.frames, action)
                        state = next_state
                        if terminated or truncated:
                            break
                        if self.step >= last_step:
                            return  # budget spent mid-episode: no episode end to report
                    if not sync_in_steps:
                        self._update_q_target(self.episode)
                    if not per_step_epsilon:
                        self.epsilon = self._reduce_epsilon(self.epsilon)
                    yield EpisodeEvent(self.episode, self.step, total_reward,
                                       loss_sum / loss_count if loss_count else None,
                                       self.epsilon, self.frames, length)
            finally:
                # The last update may still be in flight (overlap): finish it before anyone
                # reads the weights, however the loop ended (budget, episode count, or the
                # caller stopping).
                self.wait_for_learner()

    def run(self, env: gym.Env, episodes: int = 10, epsilon: float = 0.0,
            seed: int | None = None, coin: random.Random | None = None,
            watch_first: Callable[[gym.Env], None] | None = None) -> list[float]:
        """Play `episodes` episodes with ε-greedy actions (no learning); returns their returns.

        `coin` draws the ε coin flips (default: the agent's own generator, as in training), and
        the random actions come from `env`'s own action space (seeded with `seed`), so playing
        never draws from the training's random actions; `watch_first(env)` is called after the reset and after every step of the first
        episode (to record its frames).
        """
        self.wait_for_learner()
        latest = self.q_online  # evaluation plays the newest weights, not the lagging copy
        returns: list[float] = []
        for index in range(episodes):
            if index == 0 and seed is not None:
                state, _ = env.reset(seed=seed)
                env.action_space.seed(seed)
            else:
                state, _ = env.reset()
            watch = watch_first if index == 0 else None
            if watch:
                watch(env)
            total = 0.0
            while True:
                action = self.select_action(epsilon, state, latest, coin, env.action_space)
                state, reward, terminated, truncated, _ = env.step(action)
                total += float(reward)
                if watch:
                    watch(env)
                if terminated or truncated:
                    break
            returns.append(total)
        return returns

    def close(self) -> None:
        """Finish the update in flight, let the learner thread go, and put back the process's
        torch settings (intra-op threads; the denormal flag of this thread, off by default)."""
        self.learner.close()
        torch.set_num_threads(self._torch_threads_before)
        if self._flush_denormal:
            torch.set_flush_denormal(False)

