"""A converter as a shared job (``manifests.jobs``): its tasks, the one-task-one-sample function and
what it records, so that writing, workers, resume and ``--on-error`` are those of the shared runner.

A task is a JSON-able dict with ``split`` and ``source`` (the colour image path relative to the
source root); a source file that cannot be read at listing time (a truncated JSON) becomes a
*fault task* ``{"source", "fault"}`` so that ``on_error="skip"`` records it under ``skipped`` like
any other bad input, while ``"fail"`` stops before any work.
"""
from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

from manifests import jobs
from manifests.errors import ConfigError, InputError
from manifests.sample import Sample

Convert = Callable[[Any, dict], Sample]
SHARD_SIZE = 32  # images per output shard: small enough that a few hundred images keep 2+ workers busy to the end


class Plan(NamedTuple):
    """What a converter makes of a source: the job's ``name``, ``convert(config, task) -> Sample``
    (picklable, for workers), its ``config``, the ``tasks`` in source order and the ``producer``
    fields recorded in the manifest (a ``"config"`` dict among them)."""

    name: str
    convert: Convert
    config: Any
    tasks: list[dict]
    producer: dict


def fault_task(source: str, reason: str) -> dict:
    """A task standing for an input that could not even be listed (``reason`` is one line)."""
    return {"source": source, "fault": reason}


def describe(task: dict) -> str:
    """What a task reads, for the ``skipped`` list: the source-relative path of its input."""
    return task["source"]


def produce(convert: Convert, config: Any, task: dict) -> list[tuple[Sample, str]]:
    """The job's ``produce``: one task -> ``[(sample, split)]``; a fault task raises its fault."""
    if "fault" in task:
        raise InputError(task["fault"])
    return [(convert(config, task), task["split"])]


def make_job(out_dir: str | Path, *, name: str, producer: dict, tasks: list[dict], convert: Convert,
             config: Any, shard_size: int = SHARD_SIZE, on_error: str = "fail") -> jobs.Job:
    """The shared job for ``tasks``; with ``on_error="fail"`` a fault task raises here, before any work."""
    if on_error == "fail":
        for task in tasks:
            if "fault" in task:
                raise InputError(task["fault"])
    if shard_size < 1:
        raise ConfigError("shard_size", shard_size, "need >= 1")
    return jobs.Job(out_dir=Path(out_dir), name=name, producer=producer, tasks=tasks,
                    produce=functools.partial(produce, convert, config), shard_size=shard_size,
                    on_error=on_error, describe=describe, unit="image")
