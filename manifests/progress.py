"""The one progress-bar helper every long loop uses (tqdm on stderr, quiet when not a terminal)."""
from __future__ import annotations

import sys
from typing import Iterable, TypeVar

from tqdm import tqdm

T = TypeVar("T")


def progress(items: Iterable[T], *, total: int | None = None, desc: str = "", unit: str = "it",
             enabled: bool | None = None) -> tqdm:
    """Wrap ``items`` in a progress bar showing rate (``unit``/s) and ETA; iterate the result.

    ``enabled=None`` shows the bar only when stderr is a terminal, so logs and tests stay clean.
    """
    if enabled is None:
        enabled = sys.stderr.isatty()
    return tqdm(items, total=total, desc=desc, unit=unit, disable=not enabled,
                dynamic_ncols=True, smoothing=0.1)
