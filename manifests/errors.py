"""The one error type for bad input, so the CLI can turn it into a one-line message and exit 2."""


class InputError(ValueError):
    """Bad input from a user: a missing or corrupt file, a wrong shape, an unknown split.

    The message names the path (or object) and the problem in one line.
    """
