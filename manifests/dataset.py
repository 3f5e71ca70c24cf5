"""Random access to the samples of a manifest, optionally one split of it."""
from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from manifests.errors import InputError
from manifests.manifest import manifest_path, read_manifest
from manifests.sample import Sample
from manifests.shard import ShardFile


class Dataset:
    """``ds[i]`` decodes image i (and nothing else); shards are opened lazily, once per process,
    so a Dataset can be handed to ``torch.utils.data.DataLoader`` workers."""

    def __init__(self, path: str | Path, split: str | None = None):
        self.path = manifest_path(path)
        self.root = self.path.parent
        self.manifest = read_manifest(self.path)
        self.split = split
        self._shards = [ShardFile(self.root / s["path"]) for s in self.manifest["shards"]]
        where = {key: i for i, s in enumerate(self.manifest["shards"]) for key in s["keys"]}
        if split is None:
            self.keys = list(where)
        elif split in self.manifest["splits"]:
            self.keys = list(self.manifest["splits"][split])
        else:
            raise InputError(f"{self.path}: no split {split!r} (splits: "
                             f"{', '.join(sorted(self.manifest['splits'])) or 'none'})")
        missing = [k for k in self.keys if k not in where]
        if missing:
            raise InputError(f"{self.path}: split {split!r} names image {missing[0]!r} that no shard holds")
        self._where = where

    def __len__(self) -> int:
        return len(self.keys)

    def __getitem__(self, index: int) -> Sample:
        if not -len(self.keys) <= index < len(self.keys):
            raise IndexError(f"index {index} out of range for {len(self.keys)} images")
        return self.get(self.keys[index])

    def get(self, key: str) -> Sample:
        """Decode the image with key ``key``."""
        if key not in self._where:
            raise InputError(f"{self.path}: no image {key!r}")
        return self._shards[self._where[key]].read(key)

    def instances(self, index: int) -> np.ndarray:
        """Image ``index``'s (N,) instance table (``manifests.shard.INSTANCE_DTYPE``: ids, boxes,
        areas, occluded rates, flags), read without decoding any pixel: for indexing a split."""
        key = self.keys[index]
        return self._shards[self._where[key]].instances(key)

    def shard_of(self, key: str) -> Path:
        """The shard file holding ``key``."""
        return self._shards[self._where[key]].path

    def close(self) -> None:
        """Close every open shard."""
        for shard in self._shards:
            shard.close()


def load(path: str | Path, split: str | None = None) -> Dataset:
    """Open the dataset described by ``manifest.json`` at ``path`` (or in folder ``path``)."""
    return Dataset(path, split)


@contextmanager
def opened(source: Dataset | str | Path, split: str | None = None) -> Iterator[Dataset]:
    """``source`` as a Dataset: an open one as it is (``split`` must then be None or its own), or
    a manifest path loaded with ``split`` and closed on exit; for functions that accept both."""
    if not isinstance(source, Dataset):
        ds = load(source, split)
        try:
            yield ds
        finally:
            ds.close()
        return
    if split is not None and split != source.split:
        raise InputError(f"{source.path}: the dataset given is split {source.split!r}, not {split!r}")
    yield source
