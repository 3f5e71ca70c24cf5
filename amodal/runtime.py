"""What every ``amodal`` process shares: its logging and quiet-PyBullet set-up, the package's
version, and running a function in a fresh process set up the same way (the demo's stages)."""
from __future__ import annotations

import functools
import logging
import sys
from collections.abc import Callable
from importlib.metadata import PackageNotFoundError, version
from typing import Any


def package_version() -> str:
    """The installed distribution's version (``0+unknown`` when run from a bare checkout)."""
    try:
        return version("amodal-grasp")
    except PackageNotFoundError:
        return "0+unknown"


def set_up_process(level: int) -> None:
    """Log to stderr at ``level`` and import pybullet without its banner: what every ``amodal``
    process does first, the demo's stage processes included."""
    logging.basicConfig(level=level, format="%(message)s", stream=sys.stderr)
    from datagen.quiet_pybullet import import_pybullet_quietly
    import_pybullet_quietly()


def same_set_up() -> Callable[[], None]:
    """:func:`set_up_process` at this process's logging level, for a child process to run first."""
    return functools.partial(set_up_process, logging.getLogger().getEffectiveLevel())


def in_stage_process(fn: Callable[..., Any], *args: Any) -> Any:
    """``fn(*args)`` in a fresh process set up as this one: what a stage holds (the generator's
    PyBullet worlds, the trainer's model and batches) is given back when it ends, so the next
    stage starts from a small process."""
    from manifests.worker_pool import call_in_child
    return call_in_child(fn, *args, initializer=same_set_up())
