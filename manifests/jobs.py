"""Sharded, parallel, resumable dataset jobs shared by the converters and the generator.

A job is a list of JSON-able *tasks* (an image to convert, a scene to generate). Tasks are cut
into shards of ``shard_size`` consecutive tasks; shard j holds the samples of tasks
``[j * shard_size, (j + 1) * shard_size)`` in task order, so the output is the same for any
number of workers. Finished shards are kept on restart (see ``manifests.writer``), and
``job.json`` in the output folder guards against resuming a different job into the same folder.
"""
from __future__ import annotations

import json
import logging
import math
import multiprocessing
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Callable, Iterable

from manifests import atomic
from manifests.errors import InputError
from manifests.manifest import ShardRecord
from manifests.progress import progress
from manifests.sample import Sample
from manifests.writer import finish, finished_record, write_shard

log = logging.getLogger(__name__)

Produce = Callable[[Any], Iterable[tuple[Sample, "str | None"]]]


@dataclass
class Job:
    """A sharded job: ``produce(task)`` yields ``(sample, split)`` pairs for one task.

    ``produce`` must be picklable (a module-level function or a ``functools.partial`` of one) for
    ``workers > 1``. With ``on_error="skip"``, a task whose ``produce`` raises InputError is left
    out and recorded under ``skipped`` with ``describe(task)`` and the reason.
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

    @property
    def num_shards(self) -> int:
        """Number of shards of the whole job."""
        return max(1, math.ceil(len(self.tasks) / self.shard_size))

    def shard_tasks(self, index: int) -> list:
        """The tasks of shard ``index``."""
        return self.tasks[index * self.shard_size:(index + 1) * self.shard_size]


def _run_shard(job: Job, index: int, tasks: list) -> ShardRecord:
    """Write shard ``index`` from its ``tasks`` (passed apart so workers get only their own)."""
    skipped: list[dict] = []

    def items() -> Iterable[tuple[Sample, str | None]]:
        for task in tasks:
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
        raise InputError(f"--shard {i}/{n}: need 0 <= I < N")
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
                             f"use another --out or delete that folder")
    elif (job.out_dir / "manifest.json").exists():
        raise InputError(f"{job.out_dir}: already holds a dataset; use another --out")
    atomic.write_bytes(ident_path, json_text(ident).encode())
    indices = list(slice_shards(job.num_shards, slice_))
    records = {i: r for i in indices if (r := finished_record(job.out_dir, i)) is not None}
    todo = [i for i in indices if i not in records]
    if records:
        log.info("resuming: %d of %d shards already finished", len(records), len(indices))
    bar = progress(total=sum(len(job.shard_tasks(i)) for i in indices), items=None,
                   desc=job.name, unit=job.unit, enabled=show_progress)
    bar.update(sum(len(job.shard_tasks(i)) for i in records))
    if workers <= 1:
        for i in todo:
            records[i] = _run_shard(job, i, job.shard_tasks(i))
            bar.update(len(job.shard_tasks(i)))
    else:
        ctx = multiprocessing.get_context("spawn")
        light = replace(job, tasks=[])
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
            futures = {pool.submit(_run_shard, light, i, job.shard_tasks(i)): i for i in todo}
            try:
                for future in as_completed(futures):
                    i = futures[future]
                    records[i] = future.result()
                    bar.update(len(job.shard_tasks(i)))
            except BaseException:
                pool.shutdown(wait=False, cancel_futures=True)
                raise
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
