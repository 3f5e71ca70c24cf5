"""Argument types shared by several subcommands."""
from __future__ import annotations

import argparse


def job_slice(text: str) -> tuple[int, int]:
    """``--shard I/N``: the I-th of N disjoint slices of a job (0-based)."""
    try:
        i, n = (int(v) for v in text.split("/"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected I/N (e.g. 0/4), got {text!r}") from None
    return i, n
