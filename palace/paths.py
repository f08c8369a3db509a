"""Where DQN Palace keeps the learner's data, and the one way it writes a file the user named.

`data_dir()` decides the folder (one place); `write_file(target, write)` is every writer's
path to disk (`palace export`, `export-anki`, `eval --gif`, the Pong buffer): the bytes go to
an unpredictable temp name created with O_EXCL beside the target (never following a link
planted there), are fsynced, then renamed over the target. A target that exists and is not a
regular file (a link, a folder, a FIFO, a device) is refused, and an error leaves the old file
as it was and no temp file behind.
"""

from __future__ import annotations

import errno
import os
import stat
import tempfile
from collections.abc import Callable
from contextlib import suppress
from pathlib import Path
from typing import BinaryIO

from palace.errors import PalaceError

ENV_VAR = "PALACE_HOME"
_override: Path | None = None


def _expand(text: str | os.PathLike[str], where: str) -> Path:
    raw = os.fspath(text)
    if not str(raw).strip():
        raise PalaceError(f"{where}: an empty path; give a folder (or leave the option out)")
    expanded = os.path.expanduser(raw)  # (Path.expanduser raises on "~nouser/x")
    if str(expanded).startswith("~"):
        raise PalaceError(f"{where} {raw}: no such user's home folder")
    return Path(expanded)


def set_data_dir(path: str | os.PathLike[str] | None) -> None:
    """Set the data folder for this process (the CLI's `--data-dir`); None clears it.

    An empty value is an error (it must not silently mean the real data folder)."""
    global _override
    _override = _expand(path, "--data-dir") if path is not None else None


def data_dir(create: bool = True) -> Path:
    """The data folder: `--data-dir`, else `$PALACE_HOME`, else the platform's user data folder."""
    if _override is not None:
        path, where = _override, "--data-dir"
    elif os.environ.get(ENV_VAR):  # an empty variable counts as unset, as usual
        path, where = _expand(os.environ[ENV_VAR], f"${ENV_VAR}"), f"${ENV_VAR}"
    else:
        import platformdirs

        path, where = Path(platformdirs.user_data_dir("dqn-palace", appauthor=False)), "data folder"
    if create:
        if path.exists() and not path.is_dir():
            raise PalaceError(f"{where} {path}: is a file, not a folder")
        try:
            path.mkdir(parents=True, exist_ok=True)  # safe when several processes race here
        except OSError as exc:
            raise PalaceError(f"{where} {path}: cannot create the data folder "
                              f"({exc.strerror or exc})") from None
    return path


def check_target(target: str | os.PathLike[str], what: str = "file") -> Path:
    """The path a writer may replace: not empty, its folder exists, and it is absent or a
    regular file (never a link, folder, FIFO or device). PalaceError (one line) otherwise."""
    raw = os.fspath(target)
    if not str(raw).strip():
        raise PalaceError(f"{what}: an empty path; name the file to write")
    path = Path(raw)
    try:
        info = os.lstat(path)
    except FileNotFoundError:
        info = None
    except OSError as exc:
        raise PalaceError(f"{path}: cannot look at it ({exc.strerror or exc})") from None
    if info is not None and not stat.S_ISREG(info.st_mode):
        kind = ("a folder" if stat.S_ISDIR(info.st_mode) else "a symbolic link"
                if stat.S_ISLNK(info.st_mode) else "a FIFO" if stat.S_ISFIFO(info.st_mode)
                else "a device or socket")
        raise PalaceError(f"{path}: is {kind}, not a regular file; refusing to replace it")
    folder = path.parent
    if not folder.is_dir():
        raise PalaceError(f"{path}: folder {folder} does not exist")
    return path


def write_file(target: str | os.PathLike[str], write: Callable[[BinaryIO], None],
               what: str = "file") -> Path:
    """Write a file whole or not at all: `write(fh)` fills an O_EXCL temp file with an
    unpredictable name beside `target`, which is then fsynced and renamed over `target`."""
    path = check_target(target, what)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise PalaceError(f"{path}: cannot write in {path.parent} ({exc.strerror or exc})") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        check_target(path, what)  # still not something else (planted while we wrote)
        os.replace(tmp, path)  # replaces a name, never writes through a link
    except OSError as exc:
        with suppress(OSError):
            os.unlink(tmp)
        why = "the disk is full" if exc.errno in (errno.ENOSPC, errno.EDQUOT) else \
            (exc.strerror or str(exc))
        kept = "the old file is unchanged" if path.exists() else "nothing was written"
        raise PalaceError(f"{path}: cannot write it ({why}); {kept}") from None
    except BaseException:
        with suppress(OSError):
            os.unlink(tmp)
        raise
    return path


def clean_stale_temps(folder: Path, patterns: tuple[str, ...], older_than_s: float = 3600) -> int:
    """Remove temp files an interrupted save left (matching `patterns`, regular files, older than
    `older_than_s`, so a save under way in another process is left alone); returns the count."""
    import time

    removed = 0
    now = time.time()
    for pattern in patterns:
        for path in folder.glob(pattern):
            with suppress(OSError):
                info = os.lstat(path)
                if stat.S_ISREG(info.st_mode) and now - info.st_mtime > older_than_s:
                    path.unlink()
                    removed += 1
    return removed
