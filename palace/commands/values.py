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
