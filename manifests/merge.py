"""Merge datasets into one: the slices of a cluster job (``--shard I/N``), or unrelated datasets.

Shards are hard-linked (or copied) after their checksums are verified. Slices of one job keep
their shard names, so merging all N slices gives exactly the manifest one machine would have
written. Other datasets get renumbered shards; image keys must be unique across the inputs.
"""
from __future__ import annotations

import os
import shutil
from pathlib import Path

from manifests import atomic
from manifests.errors import InputError
from manifests.manifest import add_stats, manifest_path, read_manifest, write_manifest
from manifests.shard import sha256_file
from manifests.writer import shard_name


def _place(src: Path, dst: Path) -> None:
    dst.parent.mkdir(parents=True, exist_ok=True)
    tmp = atomic.temp_name(dst)
    atomic.discard(tmp)
    try:
        os.link(src, tmp)
    except OSError:
        shutil.copyfile(src, tmp)
    atomic.commit(tmp, dst)


def merge(inputs: list[str | Path], out_dir: str | Path) -> Path:
    """Merge the datasets ``inputs`` into ``out_dir``; returns the new manifest's path."""
    if not inputs:
        raise InputError("merge: no input manifests given")
    out_dir = Path(out_dir)
    paths = [manifest_path(p) for p in inputs]
    manifests = [read_manifest(p) for p in paths]
    if (out_dir / "manifest.json").exists():
        raise InputError(f"{out_dir}: already holds a dataset; choose an empty --out")
    order = sorted(range(len(paths)), key=lambda i: manifests[i].get("slice", [i])[0])
    producers = [m["producer"] for m in manifests]
    same_job = all(p == producers[0] for p in producers) and all("slice" in m for m in manifests)
    names = [s["path"] for m in manifests for s in m["shards"]]
    keep_names = same_job and len(set(names)) == len(names)
    shards, split_of, stats, skipped = [], {}, {}, []
    for i in order:
        m, root = manifests[i], paths[i].parent
        for split, keys in m["splits"].items():
            split_of.update({k: split for k in keys})
        for entry in m["shards"]:
            src = root / entry["path"]
            if not src.exists() or sha256_file(src) != entry["sha256"]:
                raise InputError(f"{src}: missing or its sha256 differs from {paths[i]}; run "
                                 f"'amodal manifest validate {paths[i]}'")
            rel = entry["path"] if keep_names else shard_name(len(shards))
            _place(src, out_dir / rel)
            shards.append(dict(entry, path=rel))
        stats = add_stats(stats, m["stats"])
        skipped.extend(m.get("skipped", []))
    keys = [k for s in shards for k in s["keys"]]
    if len(set(keys)) != len(keys):
        dup = next(k for k in keys if keys.count(k) > 1)
        raise InputError(f"merge: image key {dup!r} appears in more than one input")
    splits: dict[str, list[str]] = {}
    for key in keys:
        if key in split_of:
            splits.setdefault(split_of[key], []).append(key)
    base = manifests[order[0]]
    producer = producers[0] if all(p == producers[0] for p in producers) else {
        "tool": "amodal manifest merge", "inputs": [{"name": m["name"], "producer": m["producer"]}
                                                    for m in manifests]}
    merged = {k: v for k, v in base.items() if k != "slice"}
    merged.update(producer=producer, shards=shards, splits=splits, stats=stats, skipped=skipped)
    return write_manifest(out_dir / "manifest.json", merged)
