"""Sharded, parallel, resumable dataset jobs shared by the converters and the generator.

A job is a list of JSON-able *tasks* (an image to convert, a scene to generate). Tasks are cut
into shards of ``shard_size`` consecutive tasks; shard j holds the samples of tasks
``[j * shard_size, (j + 1) * shard_size)`` in task order, so the output is the same for any
number of workers. Finished shards are kept on restart (see ``manifests.writer``), and
``job.json`` in the output folder guards against resuming a different job into the same folder.

With ``workers > 1`` the shards are written in spawned worker processes, each replaced by a fresh
one after ``Job.worker_shards`` shards (:mod:`manifests.worker_pool`), so what a long job leaks
cannot pile up. With one worker the shards are written in the calling process: there, and in
each worker between replacements, memory stays flat only because ``produce`` leaks nothing (the
generator's regression test, ``tests/test_datagen_memory.py``, checks that it does not).
"""
from __future__ import annotations

import json
import logging
import math
import os
import threading
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from manifests import atomic
from manifests.errors import ConfigError, InputError
from manifests.manifest import ShardRecord
from manifests.progress import progress
from manifests.sample import Sample
from manifests.worker_pool import run_unordered
from manifests.writer import finish, finished_record, write_shard

log = logging.getLogger(__name__)

Produce = Callable[[Any], Iterable[tuple[Sample, "str | None"]]]
PAUSE_ENV = "AMODAL_JOB_PAUSE_AT"
WORKER_SHARDS = 16  # shards a worker process writes before it is replaced (128 scenes of generate)


@dataclass
class Job:
    """A sharded job: ``produce(task)`` yields ``(sample, split)`` pairs for one task.

    ``produce`` must be picklable (a module-level function or a ``functools.partial`` of one) for
    ``workers > 1``. With ``on_error="skip"``, a task whose ``produce`` raises InputError is left
    out and recorded under ``skipped`` with ``describe(task)`` and the reason. ``worker_setup``
    (picklable too) runs first in each worker process, before ``produce`` is even imported there.
    A worker process is replaced by a fresh one after writing ``worker_shards`` shards.
    """

    out_dir: Path
    name: str
    producer: dict
    tasks: list
    produce: Produce
    shard_size: int = 64
    on_error: str = "fail"
    describe: Callable[[Any], str] = str
    unit: str = "task"
    worker_setup: Callable[[], None] | None = None
    worker_shards: int = WORKER_SHARDS

    @property
    def num_shards(self) -> int:
        """Number of shards of the whole job."""
        return max(1, math.ceil(len(self.tasks) / self.shard_size))

    def shard_tasks(self, index: int) -> list:
        """The tasks of shard ``index``."""
        return self.tasks[index * self.shard_size:(index + 1) * self.shard_size]


def _pause_before(position: int) -> None:
    """Stop for good, after saying so, before the job's task number ``position`` when
    ``AMODAL_JOB_PAUSE_AT`` names it: the point where the kill-and-resume tests kill a job."""
    if os.environ.get(PAUSE_ENV) == str(position):
        log.warning("paused before task %d (%s); waiting to be killed", position, PAUSE_ENV)
        threading.Event().wait()


def _run_shard(job: Job, index: int, tasks: list) -> ShardRecord:
    """Write shard ``index`` from its ``tasks`` (passed apart so workers get only their own)."""
    skipped: list[dict] = []

    def items() -> Iterable[tuple[Sample, str | None]]:
        for offset, task in enumerate(tasks):
            _pause_before(index * job.shard_size + offset)
            try:
                pairs = list(job.produce(task))
            except InputError as exc:
                if job.on_error != "skip":
                    raise
                skipped.append({"source": job.describe(task), "reason": str(exc)})
                continue
            yield from pairs

    return write_shard(job.out_dir, index, items(), skipped=skipped)


def _identity(job: Job, slice_: tuple[int, int] | None) -> dict:
    return {"name": job.name, "producer": job.producer, "num_tasks": len(job.tasks),
            "shard_size": job.shard_size, "slice": list(slice_) if slice_ else None}


def slice_shards(num_shards: int, slice_: tuple[int, int] | None) -> range:
    """Shard indices of slice ``(I, N)``: the I-th of N contiguous, disjoint blocks."""
    if slice_ is None:
        return range(num_shards)
    i, n = slice_
    if not (n >= 1 and 0 <= i < n):
        raise ConfigError("shard", f"{i}/{n}", "need slice I/N with 0 <= I < N")
    return range(i * num_shards // n, (i + 1) * num_shards // n)


def run(job: Job, *, workers: int = 1, slice_: tuple[int, int] | None = None,
        show_progress: bool | None = None) -> Path:
    """Run (or resume) ``job``; returns the path of the manifest written at the end."""
    job.out_dir = Path(job.out_dir)
    ident_path = job.out_dir / "job.json"
    ident = _identity(job, slice_)
    if ident_path.exists():
        if json.loads(ident_path.read_text()) != json.loads(json_text(ident)):
            raise InputError(f"{job.out_dir}: holds the output of a different job; "
                             f"use another output folder or delete that one")
    elif (job.out_dir / "manifest.json").exists():
        raise InputError(f"{job.out_dir}: already holds a dataset; use another output folder")
    atomic.write_bytes(ident_path, json_text(ident).encode())
    indices = list(slice_shards(job.num_shards, slice_))
    records = {i: r for i in indices if (r := finished_record(job.out_dir, i)) is not None}
    todo = [i for i in indices if i not in records]
    if records:
        log.info("resuming: %d of %d shards already finished", len(records), len(indices))
    bar = progress(None, total=sum(len(job.shard_tasks(i)) for i in indices), desc=job.name, unit=job.unit,
                   initial=sum(len(job.shard_tasks(i)) for i in records), enabled=show_progress)
    if workers <= 1:
        for i in todo:
            records[i] = _run_shard(job, i, job.shard_tasks(i))
            bar.update(len(job.shard_tasks(i)))
    else:
        light = replace(job, tasks=[])
        calls = [(light, i, job.shard_tasks(i)) for i in todo]
        for k, record in run_unordered(_run_shard, calls, workers=workers, calls_per_worker=job.worker_shards,
                                       initializer=job.worker_setup):
            records[todo[k]] = record
            bar.update(len(job.shard_tasks(todo[k])))
    bar.close()
    skipped = [s for r in records.values() for s in r.skipped]
    if skipped:
        log.warning("skipped %d inputs (listed under 'skipped' in the manifest):", len(skipped))
        for s in skipped:
            log.warning("  %s: %s", s["source"], s["reason"])
    return finish(job.out_dir, name=job.name, producer=job.producer,
                  records=[records[i] for i in indices], slice_=slice_)


def json_text(obj: Any) -> str:
    """Canonical JSON text (sorted keys) used to compare job identities."""
    return json.dumps(obj, sort_keys=True, indent=1)


def map_tasks(fn: Callable[[Any], Any], tasks: list, *, workers: int = 1, desc: str = "",
              unit: str = "task", weights: list[int] | None = None,
              show_progress: bool | None = None) -> list:
    """``[fn(task) for task in tasks]``, run in ``workers`` spawned processes when > 1 (each
    replaced after ``WORKER_SHARDS`` tasks, as a job's), behind one progress display advanced by
    ``weights[i]`` (default 1) as task i finishes: parallel work whose output is not a dataset
    (e.g. the pictures of a site). ``fn`` must be picklable, as ``produce``."""
    weights = [1] * len(tasks) if weights is None else weights
    results: list = [None] * len(tasks)
    bar = progress(None, total=sum(weights), desc=desc, unit=unit, enabled=show_progress)
    if workers <= 1 or len(tasks) <= 1:
        for i, task in enumerate(tasks):
            results[i] = fn(task)
            bar.update(weights[i])
    else:
        for i, result in run_unordered(fn, [(task,) for task in tasks], workers=workers,
                                       calls_per_worker=WORKER_SHARDS):
            results[i] = result
            bar.update(weights[i])
    bar.close()
    return results
