"""Named extension points: one :class:`Registry` per kind of plug-in (converters, renderers,
baselines, visible sources, predictors), filled by the package that owns the kind and extended by
anyone with :meth:`Registry.register`; the command line builds its subcommands and choices from them.
"""
from __future__ import annotations

from collections.abc import Iterator
from typing import Generic, TypeVar

from manifests.errors import InputError

T = TypeVar("T")


class Registry(Generic[T]):
    """An ordered ``name -> entry`` table of one extension point; ``kind`` names the point in
    messages (``"converter"``, ``"renderer"``)."""

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self._entries: dict[str, T] = {}

    def register(self, name: str, entry: T, *, replace: bool = False) -> T:
        """Add ``entry`` as ``name`` and return it; a name already taken is refused unless ``replace``."""
        if not name or not isinstance(name, str):
            raise ValueError(f"a {self.kind} needs a non-empty name, got {name!r}")
        if name in self._entries and not replace:
            raise ValueError(f"{self.kind} {name!r} is already registered")
        self._entries[name] = entry
        return entry

    def unregister(self, name: str) -> None:
        """Remove ``name`` (a plug-in's test cleans up after itself)."""
        self._entries.pop(name, None)

    def get(self, name: str) -> T:
        """The entry called ``name``; InputError listing the known names otherwise."""
        if name not in self._entries:
            raise InputError(f"unknown {self.kind} {name!r}: expected one of {', '.join(self._entries)}")
        return self._entries[name]

    def names(self) -> list[str]:
        """The registered names, in registration order."""
        return list(self._entries)

    def items(self) -> list[tuple[str, T]]:
        return list(self._entries.items())

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __getitem__(self, name: str) -> T:
        return self.get(name)

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)
