"""The one progress helper every long loop uses: a tqdm bar on a terminal, log lines in a log.

When stderr is not a terminal (a batch job's log file), progress is logged (logger
``manifests.progress``, INFO) as one line at the start, at most one every
``AMODAL_PROGRESS_SECONDS`` seconds (default 30) and one at the end::

    generate: 12/40 (30%), 0.52 scene/s, ETA 00:54

``AMODAL_PROGRESS_LINES=1`` logs the lines on a terminal too (a process running beside another
that draws its bar there).
"""
from __future__ import annotations

import logging
import os
import sys
from collections.abc import Iterable
from typing import TypeVar

from tqdm import tqdm

from manifests.errors import ConfigError

T = TypeVar("T")
INTERVAL_ENV = "AMODAL_PROGRESS_SECONDS"
LINES_ENV = "AMODAL_PROGRESS_LINES"
DEFAULT_INTERVAL = 30.0

log = logging.getLogger(__name__)


def log_interval() -> float:
    """Seconds between two progress lines of a log, from ``AMODAL_PROGRESS_SECONDS``."""
    text = os.environ.get(INTERVAL_ENV, "").strip()
    if not text:
        return DEFAULT_INTERVAL
    try:
        seconds = float(text)
    except ValueError:
        seconds = float("nan")
    if not seconds >= 0:
        raise ConfigError(INTERVAL_ENV, text, "need a number of seconds >= 0")
    return seconds


def progress_line(state: dict) -> str:
    """``desc: done/total (pct), rate unit/s, ETA`` (and tqdm's postfix) from tqdm's ``format_dict``."""
    n, total, unit, elapsed = state["n"], state["total"], state["unit"], state["elapsed"]
    rate = state["rate"]
    if rate is None and elapsed > 0:
        rate = (n - state["initial"]) / elapsed
    parts = [f"{n}/{total} ({100 * n / total:.0f}%)" if total else f"{n}"]
    if rate:
        parts.append(f"{rate:.0f} {unit}/s" if rate >= 100 else f"{rate:.3g} {unit}/s")
        if total and n < total:
            parts.append(f"ETA {tqdm.format_interval((total - n) / rate)}")
    if state["postfix"]:
        parts.append(state["postfix"])
    return f"{state['prefix'] or 'progress'}: {', '.join(parts)}"


class _Discard:
    """A stream that drops what tqdm writes itself (the log lines replace its bar)."""

    def write(self, text: str) -> int:
        return len(text)

    def flush(self) -> None:
        pass


class LogProgress(tqdm):
    """tqdm whose display is one :func:`progress_line` logged at INFO: the first, then at most one
    per ``mininterval`` (also when a postfix changes), and the last when closed if it is new."""

    monitor_interval = 0
    _logged: tuple[float, int] | None = None

    def display(self, msg: str | None = None, pos: int | None = None) -> bool:
        now, last, closing = self._time(), self._logged, self.disable
        if last is None or (closing and self.n != last[1]) or (not closing and now - last[0] >= self.mininterval):
            log.info("%s", progress_line(self.format_dict))
            self._logged = (now, self.n)
        return True


def progress(items: Iterable[T] | None, *, total: int | None = None, desc: str = "", unit: str = "it",
             initial: int = 0, enabled: bool | None = None) -> tqdm:
    """Wrap ``items`` in a progress display with rate (``unit``/s) and ETA; iterate the result or
    call ``update``. ``initial`` counts work done before (a resumed job), not in the rate.

    ``enabled=None``: a bar when stderr is a terminal (unless ``AMODAL_PROGRESS_LINES=1``), else
    log lines (see the module docstring); ``True``: a bar; ``False``: nothing.
    """
    if enabled is None and (not sys.stderr.isatty() or os.environ.get(LINES_ENV) == "1"):
        return LogProgress(items, total=total, desc=desc, unit=unit, initial=initial, file=_Discard(),
                           mininterval=log_interval(), miniters=1, smoothing=0)
    return tqdm(items, total=total, desc=desc, unit=unit, initial=initial, disable=enabled is False,
                dynamic_ncols=True, smoothing=0.1)
