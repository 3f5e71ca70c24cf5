"""``manifest.json``: the description of a dataset made of shards.

Top-level keys (paths are relative to the manifest's folder)::

    format          "amodal-manifest"
    format_version  1
    name            dataset name
    producer        {"tool", "version", "config" (full, JSON), "seed", ...} as given by the producer
    slice           [I, N] when this is the I-th of N disjoint slices of one job, else absent
    shards          [{"path", "sha256", "bytes", "num_images", "num_instances", "keys": [...]}]
    splits          {"train": [keys...], "val": [...]} (every key in at most one split)
    skipped         [{"source", "reason"}] inputs left out with --on-error skip
    stats           summary: num_images, num_instances, num_occluded, image_sizes {"WxH": n},
                    categories {name: n}, occlusion_histogram {"0-25": n, ...} (instances by
                    occluded rate, percent), counters {name: n}: the sum of every sample's
                    ``meta["counters"]`` (e.g. converter disagreements with the source)
"""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from manifests import atomic
from manifests.errors import InputError, check_format
from manifests.sample import Sample

MANIFEST_FORMAT = "amodal-manifest"
FORMAT_VERSION = 1
OCCLUSION_BUCKETS = ((0, 25), (25, 50), (50, 75), (75, 100))


def bucket_names() -> list[str]:
    """Names of the occlusion-rate buckets, e.g. ``"0-25"``."""
    return [f"{lo}-{hi}" for lo, hi in OCCLUSION_BUCKETS]


def bucket_index(rates: np.ndarray) -> np.ndarray:
    """Bucket of each occluded rate (fraction): 0-25 %, 25-50 %, 50-75 %, 75-100 % (100 included)."""
    return np.minimum((np.asarray(rates) * 100 // 25).astype(int), len(OCCLUSION_BUCKETS) - 1)


def sample_stats(sample: Sample) -> dict:
    """Additive summary counters of one sample (summed into the manifest's ``stats``)."""
    hist = np.bincount(bucket_index(sample.occluded_rate), minlength=len(OCCLUSION_BUCKETS))
    cats: dict[str, int] = {}
    for c in sample.categories:
        cats[c] = cats.get(c, 0) + 1
    return {
        "num_images": 1, "num_instances": len(sample), "num_occluded": int(sample.occluded.sum()),
        "image_sizes": {f"{sample.width}x{sample.height}": 1}, "categories": cats,
        "occlusion_histogram": dict(zip(bucket_names(), hist.tolist())),
        "counters": dict(sample.meta.get("counters", {})),
    }


def add_stats(total: dict, part: dict) -> dict:
    """Sum two stats dicts key by key (nested dicts of counters are summed too)."""
    out = dict(total)
    for key, value in part.items():
        if isinstance(value, dict):
            out[key] = add_stats(out.get(key, {}), value)
        else:
            out[key] = out.get(key, 0) + value
    return out


@dataclass
class ShardRecord:
    """What a finished shard holds: written beside it as ``<shard>.json``, gathered into the manifest."""

    index: int
    path: str
    sha256: str
    bytes: int
    keys: list[str]
    splits: list[str | None]
    num_instances: int
    stats: dict = field(default_factory=dict)
    skipped: list[dict] = field(default_factory=list)

    def to_json(self) -> dict:
        """Plain dict form."""
        return asdict(self)

    @classmethod
    def from_json(cls, obj: dict) -> ShardRecord:
        """Inverse of :meth:`to_json`."""
        return cls(**obj)


def build_manifest(*, name: str, producer: dict, records: list[ShardRecord],
                   slice_: tuple[int, int] | None = None) -> dict:
    """The manifest dict for ``records`` (taken in index order); duplicate keys are an error."""
    records = sorted(records, key=lambda r: r.index)
    splits: dict[str, list[str]] = {}
    stats: dict = {}
    seen: set[str] = set()
    for rec in records:
        for key, split in zip(rec.keys, rec.splits):
            if key in seen:
                raise InputError(f"{rec.path}: duplicate image key {key!r}")
            seen.add(key)
            if split is not None:
                splits.setdefault(split, []).append(key)
        stats = add_stats(stats, rec.stats)
    manifest = {
        "format": MANIFEST_FORMAT, "format_version": FORMAT_VERSION, "name": name,
        "producer": producer,
        "shards": [{"path": r.path, "sha256": r.sha256, "bytes": r.bytes, "num_images": len(r.keys),
                    "num_instances": r.num_instances, "keys": r.keys} for r in records],
        "splits": splits,
        "skipped": [s for r in records for s in r.skipped],
        "stats": stats,
    }
    if slice_ is not None:
        manifest["slice"] = list(slice_)
    return manifest


def write_manifest(path: Path, manifest: dict) -> Path:
    """Write ``manifest`` atomically to ``path``."""
    atomic.write_json(path, manifest)
    return Path(path)


def manifest_json(path: Path) -> object:
    """The parsed JSON of the ``manifest.json`` at ``path``, whatever its shape; InputError when
    the file is missing or not JSON."""
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(f"{path}: no such manifest") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not valid JSON ({exc})") from None


def read_manifest(path: str | Path) -> dict:
    """Read and check a ``manifest.json`` (format name and version, required keys)."""
    path = manifest_path(path)
    manifest = manifest_json(path)
    check_format(manifest, path, name=MANIFEST_FORMAT, version=FORMAT_VERSION, what="an amodal manifest")
    for key in ("name", "producer", "shards", "splits", "stats"):
        if key not in manifest:
            raise InputError(f"{path}: manifest lacks {key!r}")
    return manifest


def manifest_path(path: str | Path) -> Path:
    """``path`` itself, or ``path/manifest.json`` when given a folder."""
    path = Path(path)
    return path / "manifest.json" if path.is_dir() else path


def summary(path: str | Path) -> dict:
    """What ``amodal manifest info`` shows of a dataset, from its manifest alone: name, manifest path,
    producer tool, counts of images, instances, occluded instances, shards and bytes, images per
    split, image sizes, classes, the occlusion histogram (every bucket), skipped inputs, counters."""
    m = read_manifest(path)
    stats = m["stats"]
    return {
        "name": m["name"], "manifest": str(manifest_path(path)),
        "producer": m["producer"].get("tool", "?"),
        "images": stats.get("num_images", 0), "instances": stats.get("num_instances", 0),
        "occluded_instances": stats.get("num_occluded", 0), "shards": len(m["shards"]),
        "bytes": sum(s["bytes"] for s in m["shards"]),
        "splits": {k: len(v) for k, v in m["splits"].items()},
        "image_sizes": stats.get("image_sizes", {}), "categories": stats.get("categories", {}),
        "occlusion_histogram": {b: stats.get("occlusion_histogram", {}).get(b, 0) for b in bucket_names()},
        "skipped": len(m.get("skipped", [])), "counters": stats.get("counters", {}),
    }
