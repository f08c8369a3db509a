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

import os
import secrets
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
    import torch

    payload = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "config": config.to_dict(),
        "step": int(agent.step),
        "episode": int(agent.episode),
        "epsilon": float(agent.epsilon),
        # str(): torch.__version__ is a TorchVersion object, which weights_only loading refuses.
        "versions": {"torch": str(torch.__version__), "dqn": dqn_version()},
        "architecture": describe_architecture(agent.q_online, obs_shape, n_actions),
        "agent": agent.state_dict(),
        "extra": dict(extra or {}),
    }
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
    return payload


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
    try:
        obs_shape = tuple(int(d) for d in arch["obs_shape"])
        n_actions = int(arch["n_actions"])
    except (KeyError, TypeError, ValueError):
        raise CheckpointError(f"{path}: its architecture description is damaged") from None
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
