"""This process's memory as the kernel counts it (Linux ``/proc/self/status``), in MB.

A fixture of the memory regression tests: Python's own accounting (tracemalloc) misses what C extensions
allocate, and a process's resident set is what runs a machine out of memory.
"""
from __future__ import annotations

import ctypes
import gc
from pathlib import Path

STATUS = Path("/proc/self/status")


def _field_mb(name: str) -> float:
    for line in STATUS.read_text().splitlines():
        if line.startswith(f"{name}:"):
            return int(line.split()[1]) / 1024
    raise OSError(f"{STATUS}: no {name} line (not Linux?)")


def resident_mb(settle: bool = True) -> float:
    """Resident set size now; ``settle`` first collects garbage and hands memory the C allocator
    keeps free back to the system (glibc ``malloc_trim``), so that two readings differ by what
    is really held, not by the allocator's free lists."""
    if settle:
        gc.collect()
        trim = getattr(ctypes.CDLL(None), "malloc_trim", None)
        if trim is not None:
            trim(0)
    return _field_mb("VmRSS")
