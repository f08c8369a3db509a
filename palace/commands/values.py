"""Reading numbers given on the command line, with one-line errors naming the flag."""

from __future__ import annotations

from collections.abc import Callable

from palace.errors import PalaceError


def key_values(items: list[str], bad: Callable[[str], str], dashes: bool = False) -> dict[str, str]:
    """KEY=VALUE items as a dict, keys and values stripped (with `dashes`, a - in a key reads as
    _); an item that is not KEY=VALUE raises PalaceError(bad(item)). `palace demo`'s parameters
    and `palace train --set` both read theirs here."""
    values: dict[str, str] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise PalaceError(bad(item))
        key = key.strip()
        values[key.replace("-", "_") if dashes else key] = value.strip()
    return values


def whole_number(flag: str, text: object, minimum: int) -> int:
    """`text` as an int ≥ `minimum` ("50_000" is read too); PalaceError names `flag` otherwise."""
    try:
        value = int(str(text).replace("_", ""))
    except ValueError:
        raise PalaceError(f"{flag}: expected a whole number, got {text!r}") from None
    if value < minimum:
        bound = "at least 1" if minimum == 1 else f"{minimum} or more"
        raise PalaceError(f"{flag}: must be {bound}, got {value}")
    return value


def device_name(flag: str, text: str) -> str:
    """A torch device this palace can run a network on: auto, cpu, cuda, cuda:N or mps."""
    import re

    name = str(text).strip().lower()
    if name == "meta":
        raise PalaceError(f"{flag} meta: a meta device holds shapes, not values, so nothing "
                          "can be played or trained on it; use cpu, cuda or auto")
    if not re.fullmatch(r"auto|cpu|cuda(:\d{1,3})?|mps", name):
        raise PalaceError(f"{flag} {text!r}: not a device this palace runs on "
                          "(auto, cpu, cuda, cuda:N or mps)")
    return name
