"""The one exception type the CLI turns into a one-line message and a non-zero exit."""


class PalaceError(Exception):
    """A problem the user can fix (bad input, a broken file); str() is the one-line message."""
