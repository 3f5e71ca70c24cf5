"""One HDF5 shard: a self-contained set of samples, each readable alone in O(1).

Layout (every per-image array is one HDF5 chunk, so reading image i decodes nothing else)::

    /                         attrs: format="amodal-shard", format_version=1, num_images
    /images/<key>/            one group per sample; attrs: key, height, width, meta (JSON text),
                              K (3x3 float64, absent when unknown)
        rgb                   uint8 (H, W, 3), left-delta + Zstd 1; attr predictor="left-delta"
        depth                 float32 (H, W) metres, shuffle + Zstd 3; or uint16 (H, W), Zstd 3, with
                              attr scale (metres per count); attr units="m"; 0 = invalid
        visible_labels        uint16 (H, W), Zstd 3, 0 = background, v = instance id v (disjoint masks)
        visible_rle           bytes (N,), cropped COCO RLE per instance (see manifests.codecs);
                              present INSTEAD of visible_labels when visible masks overlap
        amodal_rle            bytes (N,), cropped COCO RLE per instance (see manifests.codecs)
        occlusion_rle         bytes (N,), cropped COCO RLE of the source's own hidden-part masks,
        occlusion_crop        int32 (N, 4) their crops; both only when the source annotates them
        category              str (N,), class name per instance
        instances             compound (N,): id int64, visible_bbox f8[4], amodal_bbox f8[4],
                              visible_area int64, amodal_area int64, occluded_rate f8, occluded bool,
                              visible_crop i4[4], amodal_crop i4[4] (the RLE crops, x, y, w, h;
                              visible_crop is zero when visible_labels is stored)

See docs/FORMAT.md for the full specification.
"""
from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import h5py
import numpy as np

from manifests import codecs
from manifests.errors import InputError
from manifests.sample import Sample

SHARD_FORMAT = "amodal-shard"
SHARD_VERSION = 1
RGB_LEVEL = 1  # left-delta RGB: level 1 is smaller and faster than 3 (docs/FORMAT.md)
INSTANCE_DTYPE = np.dtype([
    ("id", "<i8"), ("visible_bbox", "<f8", (4,)), ("amodal_bbox", "<f8", (4,)),
    ("visible_area", "<i8"), ("amodal_area", "<i8"), ("occluded_rate", "<f8"), ("occluded", "?"),
    ("visible_crop", "<i4", (4,)), ("amodal_crop", "<i4", (4,)),
])
BYTES = h5py.vlen_dtype(bytes)
TEXT = h5py.string_dtype("utf-8")


def sha256_file(path: Path, block: int = 1 << 22) -> str:
    """Hex sha256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        while chunk := fh.read(block):
            digest.update(chunk)
    return digest.hexdigest()


def _label_map(masks: np.ndarray, ids: np.ndarray, crops: np.ndarray) -> np.ndarray | None:
    """The uint16 label map of disjoint masks (work limited to each crop), or None if they overlap.

    The masks are disjoint exactly when the labelled pixels number as many as the masks' areas.
    """
    if ids.max(initial=0) > np.iinfo(np.uint16).max:
        return None
    labels = np.zeros(masks.shape[1:], dtype=np.uint16)
    area = 0
    for mask, iid, (x, y, w, h) in zip(masks, ids, crops):
        inside = mask[y:y + h, x:x + w]
        np.copyto(labels[y:y + h, x:x + w], np.uint16(iid), where=inside)
        area += np.count_nonzero(inside)
    return labels if np.count_nonzero(labels) == area else None


def write_sample(images: h5py.Group, sample: Sample, key: str | None = None) -> None:
    """Write ``sample`` as group ``images/<key>`` (default: the sample's own key)."""
    h, w = sample.height, sample.width
    key = sample.key if key is None else key
    g = images.create_group(key)
    g.attrs.update(key=key, height=h, width=w,
                   meta=json.dumps(sample.meta, sort_keys=True, default=_json_default))
    if sample.K is not None:
        g.attrs["K"] = sample.K
    rgb = g.create_dataset("rgb", data=codecs.delta_encode(sample.rgb), chunks=(h, w, 3),
                           **codecs.zstd(RGB_LEVEL))
    rgb.attrs["predictor"] = codecs.RGB_PREDICTOR
    counts = None if sample.depth_scale is None else codecs.depth_to_counts(sample.depth, sample.depth_scale)
    if counts is None:
        depth = g.create_dataset("depth", data=sample.depth, chunks=(h, w), shuffle=True, **codecs.zstd())
    else:
        depth = g.create_dataset("depth", data=counts, chunks=(h, w), **codecs.zstd())
        depth.attrs["scale"] = float(sample.depth_scale)
    depth.attrs["units"] = "m"
    table = np.zeros(len(sample), dtype=INSTANCE_DTYPE)
    visible_crops = codecs.mask_crops(sample.visible_masks)
    labels = _label_map(sample.visible_masks, sample.instance_ids, visible_crops)
    if labels is not None:
        g.create_dataset("visible_labels", data=labels, chunks=(h, w), **codecs.zstd())
    else:
        counts, table["visible_crop"] = codecs.encode_rle(sample.visible_masks, visible_crops)
        g.create_dataset("visible_rle", data=counts, dtype=BYTES)
    counts, table["amodal_crop"] = codecs.encode_rle(sample.amodal_masks)
    g.create_dataset("amodal_rle", data=counts, dtype=BYTES)
    if sample.occlusion_masks is not None:
        counts, crops = codecs.encode_rle(sample.occlusion_masks)
        g.create_dataset("occlusion_rle", data=counts, dtype=BYTES)
        g.create_dataset("occlusion_crop", data=crops.astype(np.int32))
    g.create_dataset("category", data=sample.categories, dtype=TEXT)
    table["id"] = sample.instance_ids
    table["visible_bbox"] = sample.visible_boxes
    table["amodal_bbox"] = sample.amodal_boxes
    table["visible_area"] = sample.visible_areas
    table["amodal_area"] = sample.amodal_areas
    table["occluded_rate"] = sample.occluded_rate
    table["occluded"] = sample.occluded
    g.create_dataset("instances", data=table)


def _json_default(obj: object) -> object:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"meta value of type {type(obj).__name__} is not JSON-serialisable")


def _visible_from_labels(labels: np.ndarray, ids: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """(N, H, W) masks from a label map, comparing only inside each instance's visible box."""
    masks = np.zeros((len(ids),) + labels.shape, dtype=bool)
    for k, (iid, (x, y, bw, bh)) in enumerate(zip(ids, boxes.astype(np.int64))):
        ys, xs = slice(y, y + bh + 1), slice(x, x + bw + 1)
        np.equal(labels[ys, xs], iid, out=masks[k, ys, xs])
    return masks


def _array(g: h5py.Group, name: str) -> np.ndarray:
    """Read a fixed-size dataset through the low-level API (skips h5py's per-call selection work)."""
    dset = h5py.h5d.open(g.id, name.encode())
    out = np.empty(dset.shape, dtype=dset.dtype)
    dset.read(h5py.h5s.ALL, h5py.h5s.ALL, out)
    return out


def read_sample(g: h5py.Group) -> Sample:
    """Decode one sample group written by :func:`write_sample`."""
    attrs = g.attrs
    h, w = int(attrs["height"]), int(attrs["width"])
    names = set(g.keys())
    rgb = codecs.delta_decode(_array(g, "rgb"))
    depth = _array(g, "depth")
    if depth.dtype == np.uint16:
        depth = codecs.counts_to_depth(depth, float(g["depth"].attrs["scale"]))
    table = _array(g, "instances")
    ids = table["id"]
    vis_boxes = table["visible_bbox"]
    if "visible_labels" in names:
        visible = _visible_from_labels(_array(g, "visible_labels"), ids, vis_boxes)
    else:
        visible = codecs.decode_rle(list(g["visible_rle"][()]), table["visible_crop"], h, w)
    amodal = codecs.decode_rle(list(g["amodal_rle"][()]), table["amodal_crop"], h, w)
    occlusion = codecs.decode_rle(list(g["occlusion_rle"][()]), _array(g, "occlusion_crop"), h, w) \
        if "occlusion_rle" in names else None
    return Sample(
        rgb=rgb, depth=depth, visible_masks=visible, amodal_masks=amodal,
        K=np.asarray(attrs["K"]) if "K" in attrs else None, instance_ids=ids,
        meta=json.loads(attrs["meta"]), categories=[c.decode() for c in g["category"][()]],
        occluded_rate=table["occluded_rate"], occluded=table["occluded"], visible_boxes=vis_boxes,
        amodal_boxes=table["amodal_bbox"], visible_areas=table["visible_area"],
        amodal_areas=table["amodal_area"], key=str(attrs["key"]), occlusion_masks=occlusion)


def read_instances(g: h5py.Group) -> np.ndarray:
    """The (N,) ``INSTANCE_DTYPE`` table of one sample group: ids, boxes, areas, occluded rates and
    flags, RLE crops; no pixel is decoded."""
    return _array(g, "instances")


class ShardFile:
    """Read access to one shard; opens the HDF5 file lazily in the calling process."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self._file: h5py.File | None = None
        self._pid: int | None = None

    def _open(self) -> h5py.File:
        if self._file is None or self._pid != os.getpid():
            try:
                self._file = h5py.File(self.path, "r")
            except (OSError, FileNotFoundError) as exc:
                raise InputError(f"{self.path}: cannot open shard ({exc})") from None
            self._pid = os.getpid()
            if self._file.attrs.get("format") != SHARD_FORMAT:
                raise InputError(f"{self.path}: not an amodal shard (format attribute missing)")
        return self._file

    def keys(self) -> list[str]:
        """The sample keys stored in this shard, in write order."""
        return [k.decode() if isinstance(k, bytes) else str(k) for k in self._open().attrs["keys"]]

    def _group(self, key: str) -> h5py.Group:
        try:
            return self._open()["images"][key]
        except KeyError:
            raise InputError(f"{self.path}: no image {key!r}") from None

    def read(self, key: str) -> Sample:
        """Decode the sample ``key``."""
        return read_sample(self._group(key))

    def instances(self, key: str) -> np.ndarray:
        """The instance table of sample ``key`` (:func:`read_instances`)."""
        return read_instances(self._group(key))

    def close(self) -> None:
        """Close the file handle, if open."""
        if self._file is not None:
            self._file.close()
            self._file = None

    def __getstate__(self) -> dict:
        return {"path": self.path, "_file": None, "_pid": None}
