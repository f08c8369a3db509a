"""Every hyperparameter, named once, with a one-line help; and the three presets.

`Config` is a frozen dataclass (CleanRL style): each field carries its help text and its
bounds in the field metadata, so the CLI can list them and `with_overrides` can check them.

Presets:
- `seed`: the article's numbers and pipeline (PreprocessingWrapper, RMSprop, MSE, ε decayed per
  episode, target synced every 65 episodes, joined done).
- `nature`: the Nature paper's pipeline (Gymnasium AtariPreprocessing + FrameStackObservation,
  Huber, linear ε per step, target synced in steps), scaled down to fit a laptop.
- `cartpole`: a small MLP on CartPole-v1 that learns in minutes on a CPU.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from dataclasses import dataclass, field
from typing import Any


class ConfigError(ValueError):
    """A configuration value, key or preset name that is not acceptable (message names it)."""


def _field(default: Any, help: str, *, low: float | None = None, high: float | None = None,
           choices: tuple[str, ...] | None = None, low_open: bool = False) -> Any:
    meta = {"help": help, "low": low, "high": high, "choices": choices, "low_open": low_open}
    if isinstance(default, tuple):
        return field(default_factory=lambda: default, metadata=meta)
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class Config:
    # --- identity and environment ---
    preset: str = _field("seed", "name of the preset these values started from")
    env_id: str = _field("PongNoFrameskip-v4", "Gymnasium environment id")
    pipeline: str = _field("article", "observation pipeline: the article's wrapper, Gymnasium's "
                           "Atari preprocessing, or raw vector observations",
                           choices=("article", "atari", "vector"))
    seed: int = _field(42, "seed for python, numpy, torch, the replay sampler and the env", low=0)
    device: str = _field("auto", "torch device: auto (cuda if available), cpu, cuda, cuda:N, mps")
    torch_threads: int = _field(0, "CPU threads for torch (0 = torch's default); 1 is fastest "
                                "for small networks on a busy CPU", low=0, high=256)
    flush_denormal: bool = _field(True, "on the CPU, flush denormal floats (below ~1e-38) to "
                                  "zero: without it Nature-CNN updates grew 1.5x slower within "
                                  "5,000 steps of learning (measured)")
    # --- the article's PreprocessingWrapper ---
    skip: int = _field(4, "article wrapper: frames skipped between kept frames (action repeats skip+1 times)", low=0)
    resize: int = _field(84, "side of the square frame after resizing, in pixels", low=8, high=512)
    concatenate: int = _field(4, "frames stacked into one state", low=1, high=16)
    interpolation_mode: str = _field("nearest", "resize interpolation (torch interpolate mode)",
                                     choices=("nearest", "bilinear", "area", "nearest-exact"))
    # --- Gymnasium AtariPreprocessing (nature pipeline) ---
    frame_skip: int = _field(4, "atari pipeline: env frames per agent action (max over the last two)", low=1, high=30)
    noop_max: int = _field(30, "atari pipeline: up to this many random NOOPs after a reset", low=0, high=1000)
    # --- actions and network ---
    reduce_actions: bool = _field(True, "reduce Pong's 6 actions to NOOP/DOWN/UP (3)")
    network: str = _field("cnn", "Q-network: the Nature CNN or a small MLP", choices=("cnn", "mlp"))
    mlp_hidden: tuple[int, ...] = _field((120, 84), "MLP hidden layer widths, e.g. 120,84")
    # --- replay buffer ---
    replay: str = _field("uniform", "replay buffer: uniform, binary (win/other halves) or frames "
                         "(one stored frame per transition)", choices=("uniform", "binary", "frames"))
    buffer_size: int = _field(50_000, "replay buffer capacity, in transitions", low=1)
    batch_size: int = _field(128, "transitions per gradient step", low=1)
    fill_percent: float = _field(20.0, "fill this percent of the buffer with random play before training", low=0, high=100)
    learning_starts: int = _field(0, "agent steps before the first gradient step", low=0)
    train_frequency: int = _field(1, "agent steps between gradient steps", low=1)
    overlap: bool = _field(False, "run each gradient step on a second thread while the next "
                           "train_frequency steps are played; the acting policy is then one "
                           "update behind (the updates stay DQN's exactly)")
    # --- learning ---
    gamma: float = _field(0.99, "discount factor γ", low=0, high=1)
    optimizer: str = _field("rmsprop", "optimizer of q_online", choices=("rmsprop", "adam"))
    learning_rate: float = _field(0.00025, "optimizer learning rate", low=0, high=1, low_open=True)
    learning_rate_end: float = _field(0.0, "linear learning-rate decay: the rate reached after "
                                      "learning_rate_decay_steps agent steps, then held",
                                      low=0, high=1)
    learning_rate_decay_steps: int = _field(0, "agent steps from learning_rate to "
                                            "learning_rate_end (0 = a constant learning_rate)",
                                            low=0)
    loss: str = _field("mse", "loss between y and ŷ: mse (article) or huber (paper)", choices=("mse", "huber"))
    max_grad_norm: float = _field(0.0, "clip the gradient norm to this (0 = no clipping)", low=0)
    target_update_interval: int = _field(65, "sync q_target every this many episodes or steps", low=1)
    target_update_unit: str = _field("episodes", "unit of target_update_interval", choices=("episodes", "steps"))
    tau: float = _field(1.0, "target sync: q_target ← τ·q_online + (1−τ)·q_target (1 = copy)", low=0, high=1, low_open=True)
    joined_done: bool = _field(True, "treat a time-limit truncation as terminal (the article's "
                               "done = term or trunc); False masks on terminated only")
    # --- exploration ---
    epsilon_schedule: str = _field("exponential", "ε schedule: exponential per episode or linear per step",
                                   choices=("exponential", "linear"))
    epsilon_start: float = _field(0.995, "ε at the start of training", low=0, high=1)
    epsilon_min: float = _field(0.1, "floor of ε", low=0, high=1)
    epsilon_decay: float = _field(0.9995, "exponential schedule: ε ← max(ε_min, ε·decay) each episode", low=0, high=1)
    epsilon_decay_steps: int = _field(100_000, "linear schedule: steps from epsilon_start to epsilon_min", low=1)
    # --- budget and logging (used by the trainer) ---
    episodes: int = _field(5_000, "training budget in episodes (0 = use total_steps)", low=0)
    total_steps: int = _field(0, "training budget in agent steps (0 = use episodes)", low=0)
    checkpoint_min_episodes: int = _field(500, "no 'best' checkpoint before this many episodes", low=0)
    log_interval: int = _field(500, "episodes between log lines", low=1)
    # --- evaluation during training (the paper's protocol) ---
    eval_interval: int = _field(0, "agent steps between evaluations on a separate env "
                                "(0 = none; then `best` follows the training return)", low=0)
    eval_episodes: int = _field(10, "episodes per evaluation", low=1, high=1000)
    eval_epsilon: float = _field(0.05, "ε while evaluating (the paper's 0.05; 0 makes every "
                                 "greedy game of a deterministic pipeline the same game)",
                                 low=0, high=1)
    # --- what a run keeps on disk ---
    replay_save_mb: int = _field(4096, "save the replay buffer beside `last` when it takes at "
                                 "most this many MiB (0 = never; a resumed run then plays "
                                 "until it holds learning_starts transitions again)", low=0)

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            _check_value(f, getattr(self, f.name))
        if self.epsilon_min > self.epsilon_start:
            raise ConfigError(f"epsilon_min ({self.epsilon_min}) must not exceed "
                              f"epsilon_start ({self.epsilon_start})")
        if self.episodes == 0 and self.total_steps == 0:
            raise ConfigError("episodes and total_steps are both 0: give one training budget")
        if self.learning_rate_decay_steps > 0 and self.learning_rate_end <= 0:
            raise ConfigError("learning_rate_end must be > 0 when learning_rate_decay_steps is "
                              "set: a rate of 0 would stop learning")
        if self.replay == "binary" and self.batch_size < 2:
            raise ConfigError("batch_size: the binary replay buffer needs at least 2 (half from each side)")

    # ---- construction helpers ----
    def with_overrides(self, overrides: dict[str, Any]) -> Config:
        """A copy with some fields replaced; values may be text ("0.95", "true", "64,64")."""
        return dataclasses.replace(self, **_parse_known(overrides, list_known=True))

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready values (tuples become lists)."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(self).items()}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Config:
        """Rebuild from `to_dict` output; unknown keys or wrong types raise ConfigError."""
        if not isinstance(data, dict):
            raise ConfigError(f"config must be a mapping, got {type(data).__name__}")
        return cls(**_parse_known(data, list_known=False))

    @classmethod
    def help_lines(cls) -> list[tuple[str, str]]:
        """(key, help) pairs in declaration order, for `--help` texts and the UI."""
        return [(f.name, f.metadata["help"]) for f in dataclasses.fields(cls)]


def check_combination(config: Config) -> None:
    """Refuse pipeline / network / replay combinations that would build a wrong agent.

    The one place that knows which parts fit together; ConfigError names the pair. Called
    where a config becomes an env plus an agent (training, `palace train`); a demo that
    builds a tiny agent by hand (an MLP on made-up vectors) is not an env's agent.
    """
    if config.pipeline == "vector" and config.network == "cnn":
        raise ConfigError("network cnn needs image observations; pipeline 'vector' gives a "
                          "vector: use --set network=mlp")
    if config.pipeline != "vector" and config.network == "mlp":
        raise ConfigError(f"network mlp takes vector observations; pipeline {config.pipeline!r} "
                          "gives 84x84 image stacks: use --set network=cnn")
    if config.replay == "frames" and config.pipeline != "atari":
        # The frame buffer stores one new frame per step and rebuilds a state from the last
        # `concatenate` slots: right only when consecutive states share all but one frame.
        raise ConfigError(f"replay 'frames' needs consecutive states that share all but one "
                          f"frame (pipeline 'atari'); pipeline {config.pipeline!r} makes "
                          f"{'a vector' if config.pipeline == 'vector' else 'four new frames'} "
                          "per step: use replay=uniform or binary")


_HINTS: dict[str, Any] = {}


def _type_of(f: dataclasses.Field) -> Any:
    if not _HINTS:
        _HINTS.update(typing.get_type_hints(Config))
    return _HINTS[f.name]


def parse_scalar(kind: type, raw: Any) -> Any:
    """Text (or a JSON value) read as a bool, int, float or str; ValueError when it is none.

    "1e-4", "0.99", "50_000", "true"/"no" are all read; an int must be whole ("3.0" is 3, "3.5"
    is refused); non-finite numbers are refused. Demo parameters are read the same way.
    """
    if kind is bool:
        if isinstance(raw, bool):
            return raw
        text = str(raw).strip().lower()
        if text in ("1", "true", "yes", "on"):
            return True
        if text in ("0", "false", "no", "off"):
            return False
        raise ValueError(f"{raw!r} is not a yes/no value")
    if kind in (int, float):
        if isinstance(raw, bool):
            raise ValueError(f"{raw!r} is not a number")
        if kind is int and isinstance(raw, int):
            return raw
        what = "a whole number" if kind is int else "a number"
        try:
            value = float(str(raw).strip().replace("_", "")) if not isinstance(raw, int | float) else float(raw)
        except ValueError:
            raise ValueError(f"{raw!r} is not {what}") from None
        if not math.isfinite(value):
            raise ValueError(f"{raw!r} is not a finite number")
        if kind is int:
            if value != int(value):
                raise ValueError(f"{raw!r} is not a whole number")
            return int(value)
        return value
    if kind is str:
        if not isinstance(raw, str):
            raise ValueError(f"{raw!r} is not text")
        return raw.strip()
    raise TypeError(f"parse_scalar: {kind!r} is not bool, int, float or str")


def _parse_known(data: dict[str, Any], list_known: bool) -> dict[str, Any]:
    """Each value read as its field's type; an unknown key raises ConfigError naming it."""
    known = {f.name: f for f in dataclasses.fields(Config)}
    values: dict[str, Any] = {}
    for key, raw in data.items():
        if key not in known:
            more = f"; known keys: {', '.join(known)}" if list_known else ""
            raise ConfigError(f"unknown config key {key!r}{more}")
        values[key] = _parse(known[key], raw)
    return values


def _parse(f: dataclasses.Field, raw: Any) -> Any:
    """Convert text (or JSON values) to the field's type; ConfigError names the key."""
    kind = _type_of(f)
    name = f.name
    try:
        if kind in (bool, int, float, str):
            return parse_scalar(kind, raw)
        if typing.get_origin(kind) is tuple:
            items = raw.split(",") if isinstance(raw, str) else list(raw)
            return tuple(int(str(x).strip()) for x in items if str(x).strip())
    except (TypeError, ValueError):
        pass
    type_name = kind.__name__ if isinstance(kind, type) else "comma-separated integers"
    raise ConfigError(f"{name}: cannot read {raw!r} as {type_name}")


def _check_value(f: dataclasses.Field, value: Any) -> None:
    meta = f.metadata
    name = f.name
    kind = _type_of(f)
    if kind is bool and not isinstance(value, bool):
        raise ConfigError(f"{name}: expected true/false, got {value!r}")
    if kind in (int, float) and (isinstance(value, bool) or not isinstance(value, int | float)):
        raise ConfigError(f"{name}: expected a number, got {value!r}")
    if kind is int and not isinstance(value, int):
        raise ConfigError(f"{name}: expected an integer, got {value!r}")
    if meta.get("choices") and value not in meta["choices"]:
        raise ConfigError(f"{name}: {value!r} is not one of {', '.join(meta['choices'])}")
    low, high = meta.get("low"), meta.get("high")
    if low is not None and (value < low or (meta.get("low_open") and value == low)):
        bound = f"> {low}" if meta.get("low_open") else f">= {low}"
        raise ConfigError(f"{name}: {value!r} is out of range (must be {bound})")
    if high is not None and value > high:
        raise ConfigError(f"{name}: {value!r} is out of range (must be <= {high})")
    if isinstance(kind, types.GenericAlias) or typing.get_origin(kind) is tuple:
        if not isinstance(value, tuple) or not value or not all(
                isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in value):
            raise ConfigError(f"{name}: expected positive integers like 120,84, got {value!r}")
    if name == "device" and not (value in ("auto", "cpu", "cuda", "mps") or value.startswith("cuda:")):
        raise ConfigError(f"device: {value!r} is not auto, cpu, cuda, cuda:N or mps")


SEED = Config()

# The paper's pipeline at laptop scale. Departures from Mnih et al. 2015 (also on the cards):
# target sync every 1,000 steps (paper 10,000), Adam 1e-4 (paper RMSprop 2.5e-4; SB3/CleanRL
# practice), ε reaches its floor after 100k agent steps (paper 1M frames), buffer 100k
# transitions (paper 1M). The frame-level buffer stores each 84×84 frame once (~7.1 KB a
# transition instead of 56.4 KB), so these 100k take ~0.7 GB and the paper's 1M would fit in ~7 GB.
# One torch thread per role, two roles (overlap): the gradient step runs on a second thread
# while the next 4 steps are played, so learning and the emulator use both cores without the
# intra-op thread pool, which spun and made updates 4-5x slower on the busy 2-core CPU
# (measured; see docs/PERFORMANCE.md). `--set overlap=false` restores the one-thread loop.
NATURE = Config(
    preset="nature", pipeline="atari", reduce_actions=False, replay="frames", torch_threads=1, overlap=True,
    buffer_size=100_000, batch_size=32, fill_percent=0.0, learning_starts=2_000,
    train_frequency=4, gamma=0.99, optimizer="adam", learning_rate=1e-4, loss="huber",
    max_grad_norm=10.0, target_update_interval=1_000, target_update_unit="steps",
    joined_done=False, epsilon_schedule="linear", epsilon_start=1.0, epsilon_min=0.01,
    epsilon_decay_steps=100_000, episodes=0, total_steps=10_000_000,
    checkpoint_min_episodes=20, log_interval=10, eval_interval=100_000,
)

# The run shipped with the palace (docs/RESULTS.md): `nature`, with updates starting after
# 10k random-ish steps (Lapan's and Dopamine's practice; 2k started learning from a buffer of
# a few games) and an evaluation every 50k steps, so the curve says when it passes 0 and +18.
PONG = dataclasses.replace(NATURE, preset="pong", learning_starts=10_000, eval_interval=50_000,
                           total_steps=1_000_000)

# CartPole, starting from CleanRL's dqn.py values with a faster ε and an earlier start so it
# solves the task well within 100k steps (CleanRL: ε over 250k steps, learning_starts 10k).
CARTPOLE = Config(
    preset="cartpole", env_id="CartPole-v1", pipeline="vector", reduce_actions=False,
    # Tuned with bench/learn_cartpole.py to pass 475 within 100k steps: a buffer that keeps the
    # whole run (with 10k the greedy return climbed to ~250, then collapsed), an update every 4
    # steps with the target synced every 1,000 (250 updates), Adam 1e-3 and Huber.
    network="mlp", mlp_hidden=(120, 84), replay="uniform", buffer_size=100_000, batch_size=128,
    torch_threads=1, fill_percent=0.0, learning_starts=1_000, train_frequency=4, gamma=0.99, optimizer="adam",
    learning_rate=1e-3, loss="huber", max_grad_norm=10.0, target_update_interval=1_000,
    target_update_unit="steps", tau=1.0, joined_done=False, epsilon_schedule="linear",
    epsilon_start=1.0, epsilon_min=0.02, epsilon_decay_steps=10_000, episodes=0,
    total_steps=100_000, checkpoint_min_episodes=20, log_interval=20,
)

PRESETS: dict[str, Config] = {"seed": SEED, "nature": NATURE, "pong": PONG, "cartpole": CARTPOLE}


def get_preset(name: str) -> Config:
    """The preset called `name`; an unknown name raises ConfigError listing the presets."""
    try:
        return PRESETS[name]
    except (KeyError, TypeError):
        raise ConfigError(f"unknown preset {name!r}; presets: {', '.join(PRESETS)}") from None
