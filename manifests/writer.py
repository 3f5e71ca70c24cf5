"""Writing datasets: shards one at a time (atomic, resumable), then the manifest.

Tree written under ``out_dir``::

    manifest.json                 written last, atomically (see manifests.manifest)
    shards/shard-00000.h5         samples (see manifests.shard)
    shards/shard-00000.json       its ShardRecord, written after the shard: a shard counts as
                                  finished only when both exist and the sizes agree

Parallel and resumable producers call :func:`write_shard` per shard (any process, any order) and
:func:`finish` once; the sequential :class:`Writer` does the same for one process.
"""
from __future__ import annotations

import json
import os
from collections.abc import Iterable
from pathlib import Path

import h5py

from manifests import atomic
from manifests.errors import InputError
from manifests.manifest import ShardRecord, add_stats, build_manifest, sample_stats, write_manifest
from manifests.sample import Sample
from manifests.shard import SHARD_FORMAT, SHARD_VERSION, sha256_file, write_sample

SHARD_DIR = "shards"


def shard_name(index: int) -> str:
    """Relative path of shard ``index``."""
    return f"{SHARD_DIR}/shard-{index:05d}.h5"


def default_key(shard_index: int, position: int) -> str:
    """The key of a sample given none: its shard and position, deterministic for any worker count."""
    return f"{shard_index:05d}_{position:05d}"


class ShardBuilder:
    """Appends samples to one shard under a temporary name; :meth:`close` renames it into place."""

    def __init__(self, out_dir: str | os.PathLike, index: int):
        self.out_dir = Path(out_dir)
        self.index = index
        self.path = self.out_dir / shard_name(index)
        atomic.discard_stale(self.path)
        self._tmp = atomic.temp_name(self.path)
        self._file = h5py.File(self._tmp, "w", track_order=True)
        self._file.attrs.update(format=SHARD_FORMAT, format_version=SHARD_VERSION)
        self._images = self._file.create_group("images", track_order=True)
        self.keys: list[str] = []
        self.splits: list[str | None] = []
        self.num_instances = 0
        self.stats: dict = {}

    def add(self, sample: Sample, split: str | None = None) -> str:
        """Append ``sample`` (to ``split``) under its key, or a default one; returns the key.
        The caller's sample is left as it was."""
        key = default_key(self.index, len(self.keys)) if sample.key is None else sample.key
        if key in self._images:
            raise InputError(f"{self.path}: duplicate image key {key!r}")
        write_sample(self._images, sample, key)
        self.keys.append(key)
        self.splits.append(split)
        self.num_instances += len(sample)
        self.stats = add_stats(self.stats, sample_stats(sample))
        return key

    def close(self, *, skipped: list[dict] | None = None, extra_stats: dict | None = None) -> ShardRecord:
        """Finish the shard: rename it into place, then write its record beside it."""
        self._file.attrs["num_images"] = len(self.keys)
        self._file.attrs["keys"] = self.keys
        self._file.close()
        atomic.commit(self._tmp, self.path)
        record = ShardRecord(index=self.index, path=shard_name(self.index), sha256=sha256_file(self.path),
                             bytes=self.path.stat().st_size, keys=self.keys, splits=self.splits,
                             num_instances=self.num_instances,
                             stats=add_stats(self.stats, extra_stats or {}), skipped=skipped or [])
        atomic.write_json(record_path(self.out_dir, self.index), record.to_json())
        return record

    def abort(self) -> None:
        """Drop the unfinished shard (its temporary file is removed)."""
        self._file.close()
        atomic.discard(self._tmp)


def record_path(out_dir: Path, index: int) -> Path:
    """Where the record of shard ``index`` lives."""
    return Path(out_dir) / shard_name(index).replace(".h5", ".json")


def write_shard(out_dir: str | os.PathLike, index: int, items: Iterable[tuple[Sample, str | None]], *,
                skipped: list[dict] | None = None, extra_stats: dict | None = None) -> ShardRecord:
    """Write shard ``index`` from ``(sample, split)`` pairs, atomically; returns its record."""
    builder = ShardBuilder(out_dir, index)
    try:
        for sample, split in items:
            builder.add(sample, split)
    except BaseException:
        builder.abort()
        raise
    return builder.close(skipped=skipped, extra_stats=extra_stats)


def finished_record(out_dir: str | os.PathLike, index: int) -> ShardRecord | None:
    """The record of shard ``index`` if that shard is finished on disk, else None (for resume)."""
    path = record_path(Path(out_dir), index)
    try:
        record = ShardRecord.from_json(json.loads(path.read_text()))
    except (FileNotFoundError, json.JSONDecodeError, TypeError):
        return None
    shard = Path(out_dir) / record.path
    if not shard.exists() or shard.stat().st_size != record.bytes:
        return None
    return record


def finish(out_dir: str | os.PathLike, *, name: str, producer: dict, records: list[ShardRecord],
           slice_: tuple[int, int] | None = None) -> Path:
    """Write ``manifest.json`` for ``records``; returns its path."""
    manifest = build_manifest(name=name, producer=producer, records=records, slice_=slice_)
    return write_manifest(Path(out_dir) / "manifest.json", manifest)


class Writer:
    """Sequential writer: ``with Writer(out, name=..., producer=...) as w: w.add(sample, split)``.

    Samples go into shards of ``shard_size`` images; ``manifest.json`` is written on a clean close
    only, so a crashed run never leaves a manifest that looks complete.
    """

    def __init__(self, out_dir: str | os.PathLike, *, name: str, producer: dict | None = None,
                 shard_size: int = 256):
        if shard_size < 1:
            raise InputError(f"Writer: shard_size must be >= 1, got {shard_size}")
        self.out_dir = Path(out_dir)
        self.name = name
        self.producer = dict(producer or {})
        self.shard_size = shard_size
        self.records: list[ShardRecord] = []
        self._builder: ShardBuilder | None = None
        self._keys: set[str] = set()

    def add(self, sample: Sample, split: str | None = None) -> str:
        """Add one sample; returns its key."""
        if sample.key is not None and sample.key in self._keys:
            raise InputError(f"{self.out_dir}: duplicate image key {sample.key!r}")
        if self._builder is None:
            self._builder = ShardBuilder(self.out_dir, len(self.records))
        key = self._builder.add(sample, split)
        self._keys.add(key)
        if len(self._builder.keys) >= self.shard_size:
            self.records.append(self._builder.close())
            self._builder = None
        return key

    def close(self) -> Path:
        """Finish the open shard and write the manifest; returns the manifest's path."""
        if self._builder is not None:
            self.records.append(self._builder.close())
            self._builder = None
        return finish(self.out_dir, name=self.name, producer=self.producer, records=self.records)

    def __enter__(self) -> Writer:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        elif self._builder is not None:
            self._builder.abort()
