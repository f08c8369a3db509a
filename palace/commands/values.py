"""Reading numbers given on the command line, with one-line errors naming the flag."""

from __future__ import annotations

from palace.errors import PalaceError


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
