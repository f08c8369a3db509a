"""The one exception type the CLI turns into a one-line message and a non-zero exit."""


class PalaceError(Exception):
    """A problem the user can fix (bad input, a broken file); str() is the one-line message."""


def one_line(exc: BaseException, *, typed: bool = False, limit: int | None = None) -> str:
    """An exception as one line: its message with each run of whitespace one space (the type's
    name when it has none). `typed` puts the type first for what is not a PalaceError (a bug,
    not the learner's to fix: "ValueError: …"); `limit` cuts the line at that many characters."""
    text = " ".join(str(exc).split())
    if typed and not isinstance(exc, PalaceError):
        text = f"{type(exc).__name__}: {text or '(no message)'}"
    text = text or type(exc).__name__
    return text[:limit] if limit else text


class OneLineCrash:
    """Mixin for the palace's Textual apps: an unhandled error ends the app with exit status 1
    and one line on the terminal (what failed, and where the full traceback was written:
    `crash.log` in the data folder), instead of a screenful of traceback and locals."""

    _palace_crash: BaseException | None = None

    def _handle_exception(self, error: Exception) -> None:
        self._palace_crash = error
        super()._handle_exception(error)  # type: ignore[misc]  # status 1, pilot re-raises

    def _fatal_error(self) -> None:
        error = self._palace_crash
        if error is None:
            super()._fatal_error()  # type: ignore[misc]
            return
        from rich.segment import Segment, Segments

        where = _write_crash_log(error)
        summary = " ".join(f"{type(error).__name__}: {error}".split())[:200]
        self.bell()  # type: ignore[attr-defined]
        line = f"palace: error: {summary} ({where})"
        # One line however narrow the console thinks it is (80 columns when not a terminal):
        # widen it, so rich neither wraps nor crops the line (the terminal may fold it).
        console = self.error_console  # type: ignore[attr-defined]
        console.width = max(console.width, len(line) + 1)
        self._exit_renderables.append(Segments(  # type: ignore[attr-defined]
            [Segment(line), Segment.line()]))
        self._close_messages_no_wait()  # type: ignore[attr-defined]


def _write_crash_log(error: BaseException) -> str:
    import os
    import time
    import traceback

    try:
        from palace.paths import data_dir

        path = data_dir() / "crash.log"
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_APPEND | os.O_NOFOLLOW, 0o600)
        with os.fdopen(fd, "a", encoding="utf-8") as log:
            log.write(f"--- {time.strftime('%Y-%m-%d %H:%M:%S')}\n")
            log.write("".join(traceback.format_exception(error)))
        return f"traceback in {path}"
    except Exception:  # noqa: BLE001 — the one line still goes out
        return "no traceback kept: the data folder is not writable"
