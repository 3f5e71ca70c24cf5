"""Worker processes that are replaced after a bounded number of calls.

A worker gives its memory back only when it exits, so whatever a library keeps for good (a
reference a C extension never releases, a cache without bound) would pile up in it over a job of
any length. :func:`run_unordered` runs each worker behind its own one-process executor and
replaces that executor with a fresh process after ``calls_per_worker`` calls, so a worker's
memory is bounded by what that many calls can leave behind. ``ProcessPoolExecutor``'s own
``max_tasks_per_child`` is not used: on Python 3.11 to 3.13 it can stop replacing workers that
reached their limit while work is queued, and the job then hangs. A worker whose parent is gone
(killed without a chance to clean up) exits within ``ORPHAN_CHECK_SECONDS`` instead of lingering.
"""
from __future__ import annotations

import functools
import multiprocessing
import os
import pickle
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any

ORPHAN_CHECK_SECONDS = 1.0
EXIT_GRACE_SECONDS = 60.0  # how long a ChildCall whose call returned may take to exit before it is ended


def _exit_when_orphaned(parent: int) -> None:
    """Poll the parent process id; leave at once when the parent is gone."""
    while os.getppid() == parent:
        time.sleep(ORPHAN_CHECK_SECONDS)
    os._exit(1)


def _start_worker(parent: int, initializer: Callable[[], None] | None) -> None:
    """A worker's first step: watch for the parent's death, then the caller's initializer."""
    threading.Thread(target=_exit_when_orphaned, args=(parent,), daemon=True).start()
    if initializer is not None:
        initializer()


def run_unordered(fn: Callable[..., Any], calls: list[tuple], *, workers: int, calls_per_worker: int,
                  initializer: Callable[[], None] | None = None) -> Iterator[tuple[int, Any]]:
    """Yield ``(i, fn(*calls[i]))`` as the calls finish, run in ``workers`` spawned processes in
    the order of ``calls``; ``initializer`` runs first in every process. A call's exception is
    raised here, after the calls not yet started are cancelled."""
    if calls_per_worker < 1:
        raise ValueError(f"calls_per_worker must be >= 1, got {calls_per_worker}")
    ctx = multiprocessing.get_context("spawn")

    setup = functools.partial(_start_worker, os.getpid(), initializer)

    def fresh() -> ProcessPoolExecutor:
        return ProcessPoolExecutor(max_workers=1, mp_context=ctx, initializer=setup)

    queue = deque(enumerate(calls))
    executors = [fresh() for _ in range(min(workers, len(calls)))]
    served = [0] * len(executors)
    running: dict[Future, tuple[int, int]] = {}

    def submit(slot: int) -> None:
        if queue:
            i, args = queue.popleft()
            running[executors[slot].submit(fn, *args)] = (i, slot)

    try:
        for slot in range(len(executors)):
            submit(slot)
        while running:
            done, _ = wait(running, return_when=FIRST_COMPLETED)
            for future in done:
                i, slot = running.pop(future)
                result = future.result()
                served[slot] += 1
                if served[slot] >= calls_per_worker and queue:
                    executors[slot].shutdown()
                    executors[slot], served[slot] = fresh(), 0
                submit(slot)
                yield i, result
    except BaseException:
        queue.clear()
        for executor in executors:
            executor.shutdown(wait=False, cancel_futures=True)
        raise
    finally:
        for executor in executors:
            executor.shutdown()


def call_in_child(fn: Callable[..., Any], *args: Any, initializer: Callable[[], None] | None = None) -> Any:
    """``fn(*args)`` run in a fresh spawned process (``initializer`` first), its exception raised
    here: what the call allocates is given back when it returns, whatever it leaves behind."""
    with ChildCall(fn, *args, initializer=initializer) as call:
        return call.result()


class ChildCall:
    """``fn(*args)`` started in a fresh spawned process (``initializer`` first) and left to run
    while the caller goes on: :meth:`result` waits for its value (its exception raised here, a
    child that died without one as a RuntimeError); :meth:`stop` ends it at once. Used as a
    context manager, leaving the block stops a call still running."""

    def __init__(self, fn: Callable[..., Any], *args: Any, initializer: Callable[[], None] | None = None) -> None:
        ctx = multiprocessing.get_context("spawn")
        self._receive, send = ctx.Pipe(duplex=False)
        # not a daemon: the call may start processes of its own (a trainer's data loader)
        # the call is unpickled in the child after ``initializer`` (which may set up imports it needs)
        call = pickle.dumps((fn, args))
        self._process = ctx.Process(target=_call_and_send, args=(send, os.getpid(), initializer, call))
        self._process.start()
        send.close()  # the child holds the only sending end: its death ends the pipe

    def result(self) -> Any:
        """The call's value once it returns."""
        try:
            ok, value, child_traceback = self._receive.recv()
        except EOFError:
            self._process.join()
            raise RuntimeError(f"a child process died before its call returned (exit code "
                               f"{self._process.exitcode})") from None
        finally:
            self._process.join(EXIT_GRACE_SECONDS)  # let it exit on its own (its loaders' clean-up)
            self.stop()
        if not ok:
            value.add_note("in the child process:\n" + child_traceback)
            raise value
        return value

    def stop(self) -> None:
        """End the child (at once if it is still running) and release the pipe."""
        if self._process.is_alive():
            self._process.terminate()
        self._process.join()
        self._receive.close()

    def __enter__(self) -> ChildCall:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def _call_and_send(send: Any, parent: int, initializer: Callable[[], None] | None, call: bytes) -> None:
    """A :class:`ChildCall`'s process: set up as a worker, unpickle the call ``(fn, args)`` and
    make it, send ``(ok, value or exception, traceback text)`` (the parent adds the text to the
    exception as a note: pickling drops notes)."""
    import traceback
    _start_worker(parent, initializer)
    try:
        fn, args = pickle.loads(call)
        message = (True, fn(*args), "")
    except BaseException as error:  # any failure goes back to the parent, which raises it
        message = (False, error, traceback.format_exc())
    send.send(message)
    send.close()
