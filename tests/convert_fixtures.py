"""Fault injectors and helpers for the converter tests; the source trees are amodal.testing.source_trees."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from amodal.testing.source_trees import (
    Truth,
    box,
    rle,
    scene,
    write_bop,
    write_osd,
    write_png,
    write_uoais_sim,
)

__all__ = ["Truth", "box", "rle", "scene", "write_bop", "write_osd", "write_png", "write_uoais_sim"]


def corrupt_png(path: Path) -> None:
    """Overwrite bytes inside the image data (the chunk CRC no longer matches)."""
    data = bytearray(path.read_bytes())
    middle = data.index(b"IDAT") + 8
    data[middle:middle + 16] = bytes(16)
    path.write_bytes(bytes(data))


def truncate(path: Path, keep: float = 0.5) -> None:
    """Cut a file to the first ``keep`` fraction of its bytes."""
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * keep)])


def edit_json(path: Path, edit) -> None:
    """Rewrite the JSON file at ``path`` with ``edit(obj)`` applied in place."""
    obj = json.loads(path.read_text())
    edit(obj)
    path.write_text(json.dumps(obj))


def run_cli(*argv: object) -> int:
    """``amodal ARGV...`` in this process; returns the exit status."""
    from amodal.cli import main
    return main([str(a) for a in argv])


def samples(out: Path) -> dict:
    """Every sample of the dataset in ``out``, by key."""
    import manifests
    ds = manifests.load(out)
    return {key: ds.get(key) for key in ds.keys}


def digest(out: Path) -> dict:
    """The manifest and the sha256 of every shard file in ``out``: equal digests = identical datasets."""
    import hashlib
    shards = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted((out / "shards").glob("*.h5"))}
    return {"manifest": json.loads((out / "manifest.json").read_text()), "shards": shards}


def converted(tmp: Path, fmt: str, writer, *options: object) -> tuple[Path, dict[str, Truth], Path]:
    """Write a fixture with ``writer`` under ``tmp/src`` and ``amodal convert fmt`` it to ``tmp/out``."""
    root, out = tmp / "src", tmp / "out"
    truth = writer(root)
    if run_cli("convert", fmt, root, "--out", out, *options) != 0:
        raise AssertionError(f"amodal convert {fmt} failed")
    return root, truth, out


def matching_samples(truth: dict[str, Truth], out: Path) -> dict:
    """The converted samples, after checking keys, RGB, both masks and depth against the fixture's truth."""
    got = samples(out)
    assert sorted(got) == sorted(truth)
    for key, t in truth.items():
        s = got[key]
        assert np.array_equal(s.rgb, t.rgb), key
        assert np.array_equal(s.amodal_masks, t.amodal), key
        assert np.array_equal(s.visible_masks, t.visible), key
        assert s.depth.dtype == np.float32 and np.array_equal(s.depth, t.depth), key
    return got
