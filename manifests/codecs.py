"""Array codecs of the shards: how each per-image array is stored in HDF5 and read back, losslessly.

- RGB (H, W, 3) uint8: left-neighbour delta per channel (``x[:, j] - x[:, j-1]`` mod 256, column 0
  kept), then Zstandard level 3, one chunk per image. Decode: ``np.cumsum(d, axis=1, dtype=uint8)``.
  On natural 640x480 frames this is about PNG's size at a quarter of PNG's decode time
  (see docs/FORMAT.md for the figures).
- Depth (H, W): float32 metres with byte shuffle + Zstandard, or uint16 counts with a ``scale``
  attribute (metres per count) when the source was integer depth, which is exact and half the bytes.
- Visible label map (H, W) uint16: Zstandard.
- Masks: COCO compressed RLE (pycocotools, column-major) of the mask cropped to its own pixel
  extent ``crop = [x, y, w, h]`` (``mask[y:y+h, x:x+w]``, ``size = [h, w]``; ``[0, 0, 0, 0]`` and
  an empty string for an empty mask), stored as ASCII bytes. Decoding touches only the crop, so
  20 masks of a 640x480 image decode in well under a millisecond instead of ~4 ms at full size.
"""
from __future__ import annotations

import hdf5plugin
import numpy as np
from pycocotools import mask as mask_utils

from manifests.errors import InputError

RGB_PREDICTOR = "left-delta"


def zstd(level: int = 3) -> dict:
    """h5py ``create_dataset`` keyword arguments for a Zstandard-compressed dataset."""
    return dict(hdf5plugin.Zstd(clevel=level))


def delta_encode(rgb: np.ndarray) -> np.ndarray:
    """Left-neighbour difference along the width, mod 256 (a PNG 'Sub' filter)."""
    out = rgb.copy()
    np.subtract(rgb[:, 1:], rgb[:, :-1], out=out[:, 1:])
    return out


def delta_decode(delta: np.ndarray) -> np.ndarray:
    """Inverse of :func:`delta_encode`."""
    return np.cumsum(delta, axis=1, dtype=np.uint8)


def depth_to_counts(depth: np.ndarray, scale: float) -> np.ndarray | None:
    """uint16 counts whose :func:`counts_to_depth` equals ``depth`` exactly, else None."""
    counts = np.rint(depth.astype(np.float64) / scale)
    if counts.min(initial=0) < 0 or counts.max(initial=0) > np.iinfo(np.uint16).max:
        return None
    counts = counts.astype(np.uint16)
    return counts if np.array_equal(counts_to_depth(counts, scale), depth) else None


def counts_to_depth(counts: np.ndarray, scale: float) -> np.ndarray:
    """float32 metres from integer depth counts: ``count * scale`` rounded once to float32."""
    return (counts.astype(np.float64) * scale).astype(np.float32)


def mask_crops(masks: np.ndarray) -> np.ndarray:
    """(N, 4) int ``[x, y, w, h]`` pixel extent of each (N, H, W) mask (w, h in pixels; 0 if empty)."""
    crops = np.zeros((len(masks), 4), dtype=np.int32)
    for k, mask in enumerate(masks):
        ys, xs = np.nonzero(mask.any(axis=1))[0], np.nonzero(mask.any(axis=0))[0]
        if len(xs):
            crops[k] = xs[0], ys[0], xs[-1] - xs[0] + 1, ys[-1] - ys[0] + 1
    return crops


def encode_rle(masks: np.ndarray) -> tuple[list[bytes], np.ndarray]:
    """(RLE counts of each mask's crop, the (N, 4) crops) for (N, H, W) bool masks."""
    crops = mask_crops(masks)
    counts = []
    for mask, (x, y, w, h) in zip(masks, crops):
        crop = np.asfortranarray(mask[y:y + h, x:x + w], dtype=np.uint8)
        counts.append(mask_utils.encode(crop)["counts"] if w else b"")
    return counts, crops


def decode_rle(counts: list[bytes], crops: np.ndarray, height: int, width: int) -> np.ndarray:
    """(N, H, W) bool masks of an H x W image from cropped RLE ``counts`` and their ``crops``."""
    masks = np.zeros((len(counts), height, width), dtype=bool)
    for mask, c, (x, y, w, h) in zip(masks, counts, crops):
        if w:
            rle = {"size": [int(h), int(w)], "counts": c}
            mask[y:y + h, x:x + w] = mask_utils.decode(rle).view(bool)
    return masks


def encode_coco_rle(masks: np.ndarray) -> list[dict]:
    """Full-image compressed COCO RLE dicts ``{"size": [H, W], "counts": str}`` of (N, H, W) masks."""
    if len(masks) == 0:
        return []
    rles = mask_utils.encode(np.asfortranarray(masks.transpose(1, 2, 0), dtype=np.uint8))
    return [{"size": [int(v) for v in r["size"]], "counts": r["counts"].decode()} for r in rles]


def decode_coco_rle(rle: dict, height: int, width: int, where: str) -> np.ndarray:
    """(H, W) bool mask from a COCO RLE dict read from a file; checks its size against the image."""
    try:
        size = [int(v) for v in rle["size"]]
        counts = rle["counts"]
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{where}: not a COCO RLE dict ({exc})") from None
    if size != [height, width]:
        raise InputError(f"{where}: RLE size {size} differs from the image size [{height}, {width}]")
    if isinstance(counts, list):
        rle = mask_utils.frPyObjects({"size": size, "counts": counts}, height, width)
    else:
        rle = {"size": size, "counts": counts.encode() if isinstance(counts, str) else counts}
    try:
        return mask_utils.decode(rle).astype(bool)
    except Exception as exc:  # pycocotools raises bare Exceptions on malformed counts
        raise InputError(f"{where}: undecodable RLE ({exc})") from None
