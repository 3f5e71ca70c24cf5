"""The one error type for bad input, so the CLI can turn it into a one-line message and exit 2."""
from __future__ import annotations

from pathlib import Path


class InputError(ValueError):
    """Bad input from a user: a missing or corrupt file, a wrong shape, an unknown split.

    The message names the path (or object) and the problem in one line.
    """


class ConfigError(InputError):
    """A config field whose value nothing can be made with, in the library's words
    (``scenes=0: need >= 1``); ``field`` lets a command line name its own option too."""

    def __init__(self, field: str, value: object, need: str) -> None:
        self.field, self.value, self.need = field, value, need
        super().__init__(f"{field}={value!r}: {need}")

    def __reduce__(self):
        """Pickled by its three fields, so an error raised in a worker process reaches the parent."""
        return type(self), (self.field, self.value, self.need)


def check_format(obj: object, path: str | Path, *, name: str, version: int, what: str) -> None:
    """Raise InputError unless ``obj`` is a dict whose ``format`` is ``name`` and ``format_version`` is ``version``."""
    if not isinstance(obj, dict) or obj.get("format") != name:
        raise InputError(f"{path}: not {what} (format is not {name!r})")
    if obj.get("format_version") != version:
        raise InputError(f"{path}: format_version {obj.get('format_version')} is not supported "
                         f"(this version reads {version})")
