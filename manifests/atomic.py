"""Atomic file writes: write to a temporary name beside the target, fsync, then rename.

A crash or SIGKILL therefore never leaves a half-written file under the final name.
"""
from __future__ import annotations

import contextlib
import json
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from manifests.errors import InputError


def temp_name(path: str | os.PathLike) -> Path:
    """The temporary name used while ``path`` is being written (same folder, so rename is atomic)."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise InputError(f"{path}: cannot write there, {path.parent} or a folder above it is not a folder "
                         f"(a file, or a link to nothing)") from None
    return path.with_name(f".{path.name}.tmp-{os.getpid()}")


def discard_stale(path: str | os.PathLike) -> None:
    """Remove temporaries of ``path`` left by killed writers (any process id)."""
    path = Path(path)
    for tmp in path.parent.glob(f".{path.name}.tmp-*"):
        tmp.unlink()


def commit(tmp: Path, path: str | os.PathLike) -> None:
    """Flush ``tmp`` to disk and rename it to ``path`` in one atomic step."""
    with open(tmp, "rb+") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def discard(tmp: Path) -> None:
    """Remove a temporary file left by an unfinished write."""
    if tmp.exists():
        tmp.unlink()


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path to write; on success it is renamed to ``path``, on error removed."""
    tmp = temp_name(path)
    try:
        yield tmp
        commit(tmp, path)
    finally:
        discard(tmp)


def write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def write_json(path: str | os.PathLike, obj: Any) -> None:
    """Write ``obj`` as indented, key-sorted JSON to ``path`` atomically."""
    write_bytes(path, (json.dumps(obj, indent=1, sort_keys=True) + "\n").encode())
