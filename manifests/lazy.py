"""Package attributes imported on first use, so a package can name its public API in its
``__init__`` while importing it stays light (torch and PyBullet load only when a name needs them)."""
from __future__ import annotations

from collections.abc import Callable
from importlib import import_module
from typing import Any


def lazy_exports(package: str, exports: dict[str, str]) -> Callable[[str], Any]:
    """A module ``__getattr__`` for ``package`` that serves each name of ``exports`` from the module
    ``exports[name]`` defines it in (PEP 562)."""
    def __getattr__(name: str) -> Any:
        if name not in exports:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(import_module(exports[name]), name)
    return __getattr__
