"""Run a registered converter by name (``converters.CONVERTERS``): its plan of the source, the
producer record and the shared sharded job; what ``amodal convert NAME SRC --out DIR`` does.

The manifest's ``producer``: ``tool`` = ``"amodal convert NAME"``, ``version``, ``seed`` None,
then the plan's fields, its ``config`` with ``limit`` added.
"""
from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from converters.job import make_job
from converters.registry import CONVERTERS
from manifests import jobs
from manifests.errors import InputError


def convert(name: str, src: str | Path, out: str | Path, options: Mapping[str, Any] | None = None, *,
            workers: int = 1, on_error: str = "fail", limit: int | None = None, shard_size: int | None = None,
            slice_: tuple[int, int] | None = None, version: str = "", show_progress: bool | None = None) -> Path:
    """Convert the source folder ``src`` with converter ``name`` into ``out`` (or resume it there);
    returns the manifest path.

    ``options``: the converter's own options by dest (the rest at their defaults); ``limit``: only
    the first N images in source order; ``shard_size``: images per shard (default: the converter's);
    ``slice_``: ``(I, N)``, only the I-th of N disjoint slices; ``on_error``: ``"fail"`` or
    ``"skip"`` (bad inputs listed under ``skipped``); ``version``: recorded in the producer.
    """
    entry = CONVERTERS.get(name)
    parsed = entry.options(options)
    root = Path(src).resolve()
    if not root.is_dir():
        raise InputError(f"{src}: no such source folder")
    job_name, convert_image, config, tasks, fields = entry.plan(str(root), parsed)
    if limit is not None:
        tasks = tasks[:max(0, limit)]
    recorded = {**fields, "config": {**fields.get("config", {}), "limit": limit}}
    producer = {"tool": f"amodal convert {name}", "version": version, "seed": None, **recorded}
    job = make_job(out, name=job_name, producer=producer, tasks=tasks, convert=convert_image, config=config,
                   on_error=on_error, shard_size=entry.shard_size if shard_size is None else shard_size)
    return jobs.run(job, workers=workers, slice_=slice_, show_progress=show_progress)
