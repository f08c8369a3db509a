"""Where DQN Palace keeps the learner's data: one place decides it."""

from __future__ import annotations

import os
from pathlib import Path

ENV_VAR = "PALACE_HOME"
_override: Path | None = None


def set_data_dir(path: str | os.PathLike[str] | None) -> None:
    """Set the data folder for this process (the CLI's `--data-dir`); None clears it."""
    global _override
    _override = Path(path).expanduser() if path is not None else None


def data_dir(create: bool = True) -> Path:
    """The data folder: `--data-dir`, else `$PALACE_HOME`, else the platform's user data folder."""
    if _override is not None:
        path = _override
    elif os.environ.get(ENV_VAR):
        path = Path(os.environ[ENV_VAR]).expanduser()
    else:
        import platformdirs

        path = Path(platformdirs.user_data_dir("dqn-palace", appauthor=False))
    if create:
        path.mkdir(parents=True, exist_ok=True)
    return path
