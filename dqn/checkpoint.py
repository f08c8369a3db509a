"""Checkpoints: the agent's tensors plus plain metadata, safe to load from anywhere.

The article saves a whole pickled dict and loads it with `weights_only=False`, which means that
opening a checkpoint can run any code hidden in it. Here a checkpoint holds only tensors and
plain values (dicts, lists, numbers, strings), and it is always read back with
`torch.load(weights_only=True)`: a file that tries to run code is refused, not executed.

Writes are atomic: the file is written to a temporary name in the same folder, fsynced and then
renamed over the old one (`os.replace`), so a crash or Ctrl-C mid-write leaves either the old
checkpoint or the new one, never half of one.

Layout of the saved dict (format version 1):
    format, format_version   "dqn-palace-checkpoint", 1
    config                   Config.to_dict(): every hyperparameter, so the agent can be rebuilt
    step, episode, epsilon   the counters, also inside `agent` (kept on top for quick reading)
    versions                 {"torch": ..., "dqn": ...}
    architecture             {"network", "obs_shape", "n_actions", "parameters": {name: shape}}
    agent                    AgentDQN.state_dict(): networks, optimizer, counters, ε
    extra                    the caller's plain values (budget, best return, RNG states, ...)
"""

from __future__ import annotations

import errno
import os
import re
import secrets
import stat
from collections.abc import Mapping
from contextlib import suppress
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import torch

    from dqn.agent import AgentDQN
    from dqn.config import Config

FORMAT = "dqn-palace-checkpoint"
FORMAT_VERSION = 1
_REQUIRED = ("config", "step", "episode", "epsilon", "versions", "architecture", "agent")


class CheckpointError(ValueError):
    """A file that is not a usable checkpoint; str() is one line naming the file and why."""


def dqn_version() -> str:
    """The installed dqn-palace version (the `dqn` package ships in that distribution)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("dqn-palace")
    except PackageNotFoundError:  # a bare checkout on sys.path, never installed
        return "unknown"


def describe_architecture(
    network: torch.nn.Module, obs_shape: tuple[int, ...], n_actions: int
) -> dict[str, Any]:
    """A plain description of a network: its class, input, output and every parameter's shape."""
    return {
        "network": type(network).__name__,
        "obs_shape": [int(d) for d in obs_shape],
        "n_actions": int(n_actions),
        "parameters": {name: list(t.shape) for name, t in network.state_dict().items()},
    }


def write_atomic(path: str | os.PathLike[str], payload: Mapping[str, Any]) -> Path:
    """torch.save `payload` to `path` through a temp file in the same folder + fsync + rename."""
    import torch

    path = Path(path)
    try:
        info = os.lstat(path)
    except FileNotFoundError:
        info = None
    if info is not None and not stat.S_ISREG(info.st_mode):
        # A link, folder, FIFO or device at the target is never replaced (nor written through).
        # (An OSError, like any other failed write: the CLI turns it into one line.)
        raise FileExistsError(errno.EEXIST, "exists and is not a regular file; refusing to "
                              "replace it", str(path))
    # Not tempfile.mkstemp: it creates the file 0600; a checkpoint gets the usual umask mode.
    tmp_name = str(path.parent / f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    fd = os.open(tmp_name, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, "wb") as f:
            torch.save(dict(payload), f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp_name, path)
    except BaseException:
        with suppress(FileNotFoundError):
            os.unlink(tmp_name)
        raise
    _fsync_dir(path.parent)
    return path


def _fsync_dir(folder: Path) -> None:
    # The rename itself lives in the folder's entry table; fsync it so the new name survives
    # a power cut. Not possible on every platform (Windows), where it is simply skipped.
    with suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def save_checkpoint(
    path: str | os.PathLike[str],
    agent: AgentDQN,
    config: Config,
    obs_shape: tuple[int, ...],
    n_actions: int,
    extra: Mapping[str, Any] | None = None,
) -> Path:
    """Save `agent` (networks, optimizer, counters, ε) and `config` atomically to `path`."""
    payload = _payload(agent, config, obs_shape, n_actions, agent.state_dict(), extra)
    return write_atomic(path, payload)


def _payload(agent: AgentDQN, config: Config, obs_shape: tuple[int, ...], n_actions: int,
             agent_state: Mapping[str, Any], extra: Mapping[str, Any] | None) -> dict[str, Any]:
    """The checkpoint dict around one agent state (the layout in this module's docstring)."""
    import torch

    return {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "config": config.to_dict(),
        "step": int(agent.step),
        "episode": int(agent.episode),
        "epsilon": float(agent.epsilon),
        # str(): torch.__version__ is a TorchVersion object, which weights_only loading refuses.
        "versions": {"torch": str(torch.__version__), "dqn": dqn_version()},
        "architecture": describe_architecture(agent.q_online, obs_shape, n_actions),
        "agent": dict(agent_state),
        "extra": dict(extra or {}),
    }


def save_weights(
    path: str | os.PathLike[str],
    agent: AgentDQN,
    config: Config,
    obs_shape: tuple[int, ...],
    n_actions: int,
    half: bool = True,
    extra: Mapping[str, Any] | None = None,
) -> Path:
    """Save only what acting needs: q_online's weights (float16 when `half`), config, counters.

    No target twin, optimizer state or acting copy: a trained Nature CNN takes 3.4 MB in half
    precision instead of ~34 MB. `load_agent` reads it like any checkpoint (the target twin
    becomes a copy of q_online, the optimizer starts fresh); it cannot resume training.
    """
    import torch

    agent.wait_for_learner()
    weights = {name: (t.detach().to("cpu", torch.float16) if half and t.is_floating_point()
                      else t.detach().to("cpu")).contiguous().clone()
               for name, t in agent.q_online.state_dict().items()}
    state = {"q_online": weights, "step": int(agent.step), "episode": int(agent.episode),
             "frames": int(agent.frames), "epsilon": float(agent.epsilon)}
    payload = {**_payload(agent, config, obs_shape, n_actions, state, extra), "contents": "weights"}
    return write_atomic(path, payload)


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    first = text[0] if text else type(exc).__name__
    return first if len(first) <= 120 else first[:117] + "..."


def load_checkpoint(path: str | os.PathLike[str], map_location: Any = "cpu") -> dict[str, Any]:
    """Read and check a checkpoint's dict; anything else raises `CheckpointError` (one line).

    Only tensors and plain values can come out (`weights_only=True`); a pickle that would
    import or call anything is refused by torch before it runs.
    """
    import pickle

    import torch

    path = Path(path)
    if not path.exists():
        raise CheckpointError(f"{path}: no such checkpoint file")
    if path.is_dir():
        raise CheckpointError(f"{path}: is a folder, not a checkpoint file")
    try:
        payload = torch.load(path, map_location=map_location, weights_only=True)
    except pickle.UnpicklingError as exc:
        # The weights-only unpickler names a function or class it refused to import as an
        # unsupported GLOBAL; other complaints (unknown opcodes) just mean foreign bytes.
        if "global" in str(exc).lower():
            raise CheckpointError(
                f"{path}: refused, it holds objects that would run code when loaded "
                f"(only tensors and plain values are allowed)"
            ) from None
        raise CheckpointError(f"{path}: not a checkpoint (bytes that are no torch file)") from None
    except Exception as exc:  # noqa: BLE001
        # Foreign bytes reach torch's unpickler, which fails in many ways (RuntimeError for a
        # truncated zip, EOFError, even IndexError); all of them mean "not a checkpoint".
        raise CheckpointError(f"{path}: not a readable checkpoint, truncated or damaged "
                              f"({_one_line(exc)})") from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise CheckpointError(f"{path}: a torch file, but not a DQN Palace checkpoint")
    if payload.get("format_version") != FORMAT_VERSION:
        raise CheckpointError(
            f"{path}: checkpoint format version {payload.get('format_version')!r}, "
            f"this dqn reads version {FORMAT_VERSION}"
        )
    missing = [key for key in _REQUIRED if key not in payload]
    if missing:
        raise CheckpointError(f"{path}: checkpoint lacks {', '.join(missing)}")
    check_extra(payload.get("extra"), path)
    return payload


_REPLAY_NAME = re.compile(r"replay-\d{1,15}\.pt\Z")
MAX_ACTIONS = 256  # actions are stored as uint8 in the replay buffers
MAX_RECENT = 10_000


def check_extra(extra: Any, path: str | os.PathLike[str]) -> None:
    """The caller's values a resume reads back (counters, returns, RNG states, the replay
    file's name) have the types and ranges a save writes; a crafted one is a CheckpointError."""
    import math

    if extra is None:
        return

    def bad(what: str) -> CheckpointError:
        return CheckpointError(f"{path}: damaged checkpoint extra: {what}")

    def number(value: Any) -> bool:
        return isinstance(value, int | float) and not isinstance(value, bool)

    if not isinstance(extra, dict):
        raise bad("not a table of values")
    episodes = extra.get("finished_episodes", 0)
    if not isinstance(episodes, int) or isinstance(episodes, bool) or not 0 <= episodes < 2**53:
        raise bad(f"finished_episodes {episodes!r:.40}")
    best = extra.get("best_mean_return", -math.inf)
    if not number(best) or math.isnan(best) or best == math.inf:
        raise bad(f"best_mean_return {best!r:.40}")
    recent = extra.get("recent_returns", [])
    if not isinstance(recent, list) or len(recent) > MAX_RECENT or not all(
            number(r) and math.isfinite(r) for r in recent):
        raise bad("recent_returns is not a list of finite numbers")
    replay_file = extra.get("replay_file")
    if replay_file is not None and (not isinstance(replay_file, str)
                                    or not _REPLAY_NAME.match(replay_file)):
        # A name beside `last`, never a path: "../../x" or "/etc/x" would read elsewhere.
        raise bad(f"replay_file {replay_file!r:.60} is not a replay-<step>.pt name")
    rng = extra.get("rng")
    if rng:
        ok = isinstance(rng, dict) and isinstance(rng.get("agent"), list) \
            and len(rng["agent"]) == 3 and isinstance(rng["agent"][1], list) \
            and len(rng["agent"][1]) == 625 \
            and all(isinstance(v, int) and 0 <= v < 2**32 for v in rng["agent"][1]) \
            and isinstance(rng.get("env"), dict) and isinstance(rng.get("action_space"), dict)
        if ok:
            ok = _bit_generator_state_ok(rng["env"]) and _bit_generator_state_ok(rng["action_space"])
        if not ok:
            raise bad("rng holds no random generator states")


def _bit_generator_state_ok(state: dict[str, Any]) -> bool:
    """numpy accepts this bit generator state (tried on a fresh generator, not the env's)."""
    import numpy as np

    name = state.get("bit_generator")
    if name not in ("PCG64", "PCG64DXSM", "MT19937", "Philox", "SFC64"):
        return False
    try:
        getattr(np.random, name)().state = state
    except (ValueError, TypeError, KeyError, OverflowError):
        return False
    return True


def _check_sizes(payload: Mapping[str, Any], config: Config, path: Any) -> None:
    """Refuse a network the saved tensors do not hold, before building anything real.

    The config and architecture can name any size (n_actions 1e20, mlp_hidden 100000); the
    network is first built on torch's `meta` device (shapes only, no memory) and its shapes
    compared with the tensors actually in the file."""
    import torch

    from dqn.network import build_network

    arch = payload["architecture"]
    try:
        obs_shape = tuple(int(d) for d in arch["obs_shape"])
        n_actions = int(arch["n_actions"])
    except (KeyError, TypeError, ValueError, OverflowError):
        raise CheckpointError(f"{path}: its architecture description is damaged") from None
    if not 1 <= len(obs_shape) <= 3 or not all(1 <= d <= 4096 for d in obs_shape):
        raise CheckpointError(f"{path}: observation shape {obs_shape} is not one this dqn builds")
    if not 1 <= n_actions <= MAX_ACTIONS:
        raise CheckpointError(f"{path}: {n_actions} actions (this dqn stores 1..{MAX_ACTIONS})")
    agent_state = payload.get("agent")
    saved = agent_state.get("q_online") if isinstance(agent_state, Mapping) else None
    if not isinstance(saved, Mapping) or not all(isinstance(t, torch.Tensor)
                                                 for t in saved.values()):
        raise CheckpointError(f"{path}: holds no q_online weights")
    try:
        with torch.device("meta"):
            shapes = {name: list(t.shape) for name, t in
                      build_network(config, obs_shape, n_actions).state_dict().items()}
    except (ValueError, TypeError, RuntimeError, OverflowError) as exc:
        raise CheckpointError(f"{path}: its config builds no network ({_one_line(exc)})") from None
    held = {name: list(t.shape) for name, t in saved.items()}
    if shapes != held:
        wrong = next((n for n in shapes if shapes[n] != held.get(n)), None) or \
            next(iter(set(held) - set(shapes)), "?")
        raise CheckpointError(f"{path}: weights do not fit the network its config asks for "
                              f"({wrong}: {shapes.get(wrong)} built, {held.get(wrong)} saved); "
                              "nothing was built")


def load_agent(
    path: str | os.PathLike[str],
    device: str | torch.device = "cpu",
    expect_obs_shape: tuple[int, ...] | None = None,
    expect_n_actions: int | None = None,
) -> AgentDQN:
    """An `AgentDQN` rebuilt from a checkpoint, with its trained weights, ready to act.

    Give `expect_obs_shape` / `expect_n_actions` (e.g. (4, 84, 84), 3 for the Pong screens) to
    refuse a checkpoint of another architecture (a CartPole MLP) with a clear message.
    """
    payload = load_checkpoint(path, map_location=device)
    agent, _config = agent_from_payload(payload, path, device)
    arch = payload["architecture"]
    if expect_obs_shape is not None and tuple(arch["obs_shape"]) != tuple(expect_obs_shape):
        raise CheckpointError(
            f"{path}: network for observations {tuple(arch['obs_shape'])}, "
            f"expected {tuple(expect_obs_shape)}"
        )
    if expect_n_actions is not None and arch["n_actions"] != expect_n_actions:
        raise CheckpointError(
            f"{path}: network with {arch['n_actions']} actions, expected {expect_n_actions}"
        )
    return agent


def agent_from_payload(
    payload: Mapping[str, Any], path: str | os.PathLike[str], device: str | torch.device = "cpu"
) -> tuple[AgentDQN, Config]:
    """Build the config and the agent a loaded checkpoint describes, and load its state."""
    from dqn.agent import AgentDQN
    from dqn.config import Config, ConfigError

    try:
        config = Config.from_dict(payload["config"])
    except (ConfigError, TypeError, ValueError, KeyError) as exc:
        raise CheckpointError(f"{path}: its config does not fit this dqn ({_one_line(exc)})") from None
    arch = payload["architecture"]
    _check_sizes(payload, config, path)  # before anything real is built
    obs_shape = tuple(int(d) for d in arch["obs_shape"])
    n_actions = int(arch["n_actions"])
    agent = AgentDQN(config, obs_shape=obs_shape, n_actions=n_actions, device=device)
    expected = describe_architecture(agent.q_online, obs_shape, n_actions)
    if expected["network"] != arch.get("network") or expected["parameters"] != arch.get(
        "parameters"
    ):
        raise CheckpointError(
            f"{path}: another architecture ({arch.get('network')} with "
            f"{len(arch.get('parameters') or {})} tensors) than its config builds "
            f"({expected['network']} with {len(expected['parameters'])} tensors)"
        )
    try:
        agent.load_state_dict(payload["agent"])
    except (RuntimeError, KeyError, TypeError, ValueError) as exc:
        raise CheckpointError(f"{path}: weights do not fit the network ({_one_line(exc)})") from None
    return agent, config
