"""What every ``amodal`` process shares: its logging and quiet-PyBullet set-up, the package's
version, and running a function in a fresh process set up the same way (the demo's stages), to
the end or beside the caller with a share of the cores."""
from __future__ import annotations

import functools
import logging
import sys
from collections.abc import Callable
from importlib.metadata import PackageNotFoundError, version
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from manifests.worker_pool import ChildCall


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


def in_background_process(fn: Callable[..., Any], *args: Any) -> ChildCall:
    """``fn(*args)`` started in a fresh process set up as this one, left to run while this one goes
    on (``ChildCall.result`` waits for it); its progress is logged as lines, not drawn as a bar
    that would fight this process's bar on a terminal."""
    from manifests.worker_pool import ChildCall
    return ChildCall(fn, *args, initializer=functools.partial(_log_progress_lines, same_set_up()))


def _log_progress_lines(set_up: Callable[[], None]) -> None:
    """A background process's set-up: ``set_up``, then progress as log lines (``manifests.progress``)."""
    import os

    from manifests.progress import LINES_ENV
    set_up()
    os.environ[LINES_ENV] = "1"


def with_threads(threads: int, fn: Callable[..., Any], *args: Any) -> Any:
    """``fn(*args)`` with torch limited to ``threads`` threads: for a process that shares the cores
    with another (two one-thread trainers on two cores beat one after the other at two threads)."""
    import torch
    torch.set_num_threads(threads)
    return fn(*args)


def shared_threads(jobs: int) -> int:
    """The torch threads of each of ``jobs`` processes that share this machine's cores."""
    import os
    return max(1, (os.cpu_count() or 1) // jobs)
