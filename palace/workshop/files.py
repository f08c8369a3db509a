"""The learner's exercise files, in the data folder (`PALACE_HOME/exercises/ID.py`).

Never in the checkout or the installed package. Files are written only as regular files:
a link or a folder where a file should be is refused with a one-line error; new files and
replacements go through a temp file with an unpredictable name (O_EXCL), then a rename.
"""

from __future__ import annotations

import difflib
import os
import stat
import tempfile
from pathlib import Path

from palace.errors import PalaceError
from palace.workshop.model import Exercise


def exercises_dir(create: bool = True) -> Path:
    from palace import paths

    folder = paths.data_dir(create) / "exercises"
    if create:
        if folder.is_symlink() or (folder.exists() and not folder.is_dir()):
            raise PalaceError(f"{folder}: expected a folder for the exercises, found something else")
        folder.mkdir(exist_ok=True)
    return folder


def exercise_path(exercise: Exercise) -> Path:
    return exercises_dir() / f"{exercise.id}.py"


def _regular_or_missing(path: Path) -> bool:
    """True when `path` is a regular file, False when absent; a link or anything else raises."""
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return False
    if not stat.S_ISREG(mode):
        raise PalaceError(f"{path}: not a regular file (a link or a folder?); move it away first")
    return True


def write_file(path: Path, text: str) -> None:
    """Write `text` to `path` atomically; refuses to replace anything but a regular file."""
    _regular_or_missing(path)
    fd, temp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temp, path)
    except BaseException:
        Path(temp).unlink(missing_ok=True)
        raise


def read_file(path: Path) -> str:
    if not _regular_or_missing(path):
        raise PalaceError(f"{path}: no such exercise file (run `palace workshop show` to create it)")
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise PalaceError(f"{path}: cannot read it ({exc})") from None


def ensure_file(exercise: Exercise) -> Path:
    """The learner's file, written from the starting code the first time."""
    from palace.workshop.source import start_code

    path = exercise_path(exercise)
    if not _regular_or_missing(path):
        write_file(path, start_code(exercise))
    return path


def reset_file(exercise: Exercise) -> tuple[Path, Path | None]:
    """Back to the starting code; the learner's version is kept as ID.py.bak. Returns both paths."""
    from palace.workshop.source import start_code

    path = exercise_path(exercise)
    backup = None
    start = start_code(exercise)
    if _regular_or_missing(path):
        current = read_file(path)
        if current != start:
            backup = path.with_name(path.name + ".bak")
            write_file(backup, current)
    write_file(path, start)
    return path, backup


def diff_against_start(exercise: Exercise) -> str:
    """A unified diff of the learner's file against the starting file ('' when unchanged)."""
    from palace.workshop.source import start_code

    path = ensure_file(exercise)
    lines = difflib.unified_diff(start_code(exercise).splitlines(keepends=True),
                                 read_file(path).splitlines(keepends=True),
                                 fromfile=f"start/{path.name}", tofile=f"yours/{path.name}")
    return "".join(lines)
