"""One image's mask stacks and the vectorised per-instance and per-pair work the metrics need.

A stack is ``(N, H, W)`` bool, one mask per instance. Work on instance k (or pair k) only needs
the pixels near its masks, so :func:`windows` cuts equal-size windows around each instance's
extent and crops every stack involved to them at once: one numpy operation per step for the
whole image, on a small fraction of its pixels. :class:`Stack` caches what the metrics reuse
(areas, extents). Boundaries follow DAVIS ``seg2bmap`` and the tolerance disk of docs/METRICS.md.
"""
from __future__ import annotations

import copy
from collections.abc import Iterator
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from manifests.errors import InputError
from manifests.sample import mask_boxes

BOUNDARY_FRACTION = 0.003  # boundary tolerance as a fraction of the image diagonal (DAVIS)
CHUNK_PIXELS = 1 << 24     # window pixels processed at once (bounds the memory of pair work)


def as_stack(name: str, masks: np.ndarray, shape: tuple[int, int] | None = None) -> np.ndarray:
    """``masks`` as an (N, H, W) bool array; InputError naming ``name`` when the shape is wrong."""
    masks = np.asarray(masks)
    if masks.ndim != 3:
        raise InputError(f"{name}: expected an (N, H, W) mask stack, got shape {masks.shape}")
    if shape is not None and masks.shape[1:] != tuple(shape):
        raise InputError(f"{name}: masks are {masks.shape[1]}x{masks.shape[2]} (HxW), "
                         f"expected {shape[0]}x{shape[1]}")
    return masks.astype(bool, copy=False)


def flat(masks: np.ndarray) -> np.ndarray:
    """An (N, H, W) stack as (N, H * W) (a view when possible; N may be 0)."""
    return masks.reshape(masks.shape[0], masks.shape[1] * masks.shape[2])


def areas(masks: np.ndarray) -> np.ndarray:
    """Pixel count of every mask of an (N, H, W) stack, int64 (N,)."""
    return flat(masks).view(np.uint8).sum(axis=1, dtype=np.uint32).astype(np.int64)


def bound_pix(shape: tuple[int, ...]) -> int:
    """Boundary tolerance in pixels: ceil(0.003 * image diagonal), 3 at 640x480."""
    return int(np.ceil(BOUNDARY_FRACTION * np.hypot(shape[-2], shape[-1])))


def disk(radius: int) -> np.ndarray:
    """Disk structuring element, uint8 (2r+1, 2r+1): x^2 + y^2 <= r^2 (29 pixels for r = 3)."""
    y, x = np.ogrid[-radius:radius + 1, -radius:radius + 1]
    return (x * x + y * y <= radius * radius).astype(np.uint8)


def boundary_maps(masks: np.ndarray) -> np.ndarray:
    """1-px boundary of every mask (DAVIS ``seg2bmap``): pixels whose right, lower or lower-right
    neighbour differs; in the last row only the right neighbour and in the last column only the
    lower one is compared; the bottom-right corner is never set.
    """
    m = as_stack("masks", masks)
    b = np.zeros_like(m)
    np.not_equal(m[:, :, :-1], m[:, :, 1:], out=b[:, :, :-1])
    b[:, :-1, :] |= m[:, :-1, :] ^ m[:, 1:, :]
    b[:, :-1, :-1] |= m[:, :-1, :-1] ^ m[:, 1:, 1:]
    return b


def dilate(maps: np.ndarray, radius: int) -> np.ndarray:
    """Dilate every map of an (N, H, W) bool stack with :func:`disk` (``radius``), as OpenCV does.

    The maps are stacked into one tall image, ``radius`` blank rows apart so that none reaches
    its neighbour, and dilated in one call.
    """
    n, h, w = maps.shape
    if not n:
        return np.zeros_like(maps)
    tall = np.zeros((n, h + radius, w), dtype=np.uint8)
    tall[:, :h] = maps
    grown = cv2.dilate(tall.reshape(n * (h + radius), w), disk(radius))
    return grown.reshape(n, h + radius, w)[:, :h].view(bool)


def extents(masks: np.ndarray) -> np.ndarray:
    """(N, 4) int64 pixel extents ``[y0, y1, x0, x1]`` (inclusive); ``[0, 0, 0, 0]`` when empty."""
    boxes = mask_boxes(masks).astype(np.int64)
    return np.stack([boxes[:, 1], boxes[:, 1] + boxes[:, 3], boxes[:, 0], boxes[:, 0] + boxes[:, 2]], 1)


def union_extents(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise extents covering both ``a`` and ``b``."""
    return np.stack([np.minimum(a[:, 0], b[:, 0]), np.maximum(a[:, 1], b[:, 1]),
                     np.minimum(a[:, 2], b[:, 2]), np.maximum(a[:, 3], b[:, 3])], 1)


def intersect_extents(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise common part of ``a`` and ``b`` (y0 > y1 or x0 > x1 where they do not meet)."""
    return np.stack([np.maximum(a[:, 0], b[:, 0]), np.minimum(a[:, 1], b[:, 1]),
                     np.maximum(a[:, 2], b[:, 2]), np.minimum(a[:, 3], b[:, 3])], 1)


def meets(ext: np.ndarray) -> np.ndarray:
    """(K,) bool: the extent is not empty."""
    return (ext[:, 0] <= ext[:, 1]) & (ext[:, 2] <= ext[:, 3])


@dataclass(frozen=True)
class Windows:
    """K windows of one size (h, w) inside the image, top-left corners (y0, x0).

    Cropping the same windows from several stacks gives row-aligned (K, h, w) arrays, so each
    instance (or pair) is processed near its own pixels only, yet in one vectorised operation.
    """

    y0: np.ndarray
    x0: np.ndarray
    h: int
    w: int

    def crop(self, stack: np.ndarray, index: np.ndarray) -> np.ndarray:
        """(K, h, w) crops of ``stack[index]``."""
        return sliding_window_view(stack, (self.h, self.w), axis=(1, 2))[index, self.y0, self.x0]


def windows(ext: np.ndarray, shape: tuple[int, int], grow: int = 0) -> Iterator[tuple[np.ndarray, Windows]]:
    """Windows covering each extent grown by ``grow`` px (as far as the image reaches), in groups:
    yields (positions into ``ext``, their Windows).

    A group holds the extents whose longer side has the same power of two, so that one large
    extent does not enlarge every window, and about CHUNK_PIXELS window pixels at most. A window
    that ends inside the image ends ``grow`` pixels past its extent: with ``grow >= 1`` seg2bmap
    of a crop equals seg2bmap of the full mask there (its last-row and last-column rule only
    applies where the window ends with the image).
    """
    lo_y, lo_x = np.maximum(ext[:, 0] - grow, 0), np.maximum(ext[:, 2] - grow, 0)
    hh = np.minimum(ext[:, 1] + grow, shape[0] - 1) - lo_y + 1
    ww = np.minimum(ext[:, 3] + grow, shape[1] - 1) - lo_x + 1
    group = np.ceil(np.log2(np.maximum(hh, ww))).astype(np.int64)
    for key in np.unique(group):
        members = np.flatnonzero(group == key)
        h, w = int(hh[members].max()), int(ww[members].max())
        step = max(1, CHUNK_PIXELS // (h * w))
        for start in range(0, len(members), step):
            pos = members[start:start + step]
            yield pos, Windows(np.minimum(lo_y[pos], shape[0] - h), np.minimum(lo_x[pos], shape[1] - w), h, w)


class Stack:
    """One image's (N, H, W) mask stack with what the metrics reuse: areas and extents.

    Every metric accepts a Stack in place of an array, so a caller scoring the same masks several
    times computes these once.
    """

    def __init__(self, name: str, masks: np.ndarray, shape: tuple[int, int] | None = None, *,
                 bounds: np.ndarray | None = None):
        """``bounds``: (N, 4) extents known to cover each mask (any cover works: extents only
        place windows); they spare the scan of the full stack."""
        self.masks = as_stack(name, masks, shape)
        self.shape = self.masks.shape[1:]
        self.radius = bound_pix(self.shape)
        self.extents = extents(self.masks) if bounds is None else np.asarray(bounds, dtype=np.int64)
        self.areas = np.zeros(len(self.masks), dtype=np.int64)
        for pos, win in windows(self.extents, self.shape):
            self.areas[pos] = areas(win.crop(self.masks, pos))

    def __len__(self) -> int:
        return len(self.masks)

    def take(self, index: np.ndarray) -> Stack:
        """The masks ``index`` (ints or a bool selection) as a Stack, reusing what is computed."""
        if np.asarray(index).dtype == bool and np.all(index):
            return self
        out = copy.copy(self)
        out.masks, out.areas, out.extents = self.masks[index], self.areas[index], self.extents[index]
        return out

    def boundary_sizes(self, index: np.ndarray) -> np.ndarray:
        """|seg2bmap| of the masks ``index``, int64 (K,)."""
        index = np.asarray(index, dtype=np.int64)
        out = np.zeros(len(index), dtype=np.int64)
        for pos, win in windows(self.extents[index], self.shape, 1):
            out[pos] = areas(boundary_maps(win.crop(self.masks, index[pos])))
        return out


def stack_of(name: str, masks: np.ndarray | Stack, shape: tuple[int, int] | None = None) -> Stack:
    """``masks`` as a :class:`Stack` (given one, it is checked and returned as it is)."""
    if isinstance(masks, Stack):
        if shape is not None and masks.shape != tuple(shape):
            raise InputError(f"{name}: masks are {masks.shape[0]}x{masks.shape[1]} (HxW), "
                             f"expected {shape[0]}x{shape[1]}")
        return masks
    return Stack(name, masks, shape)


def pair_overlaps(a: Stack, ia: np.ndarray, b: Stack, ib: np.ndarray) -> np.ndarray:
    """|a[ia[k]] & b[ib[k]]| for each k, int64 (K,), counted where the two extents meet."""
    ia, ib = np.asarray(ia, dtype=np.int64), np.asarray(ib, dtype=np.int64)
    common = intersect_extents(a.extents[ia], b.extents[ib])
    k = np.flatnonzero(meets(common))
    out = np.zeros(len(ia), dtype=np.int64)
    for pos, win in windows(common[k], a.shape):
        out[k[pos]] = areas(win.crop(a.masks, ia[k[pos]]) & win.crop(b.masks, ib[k[pos]]))
    return out


def overlap_matrix(a: Stack, ia: np.ndarray, b: Stack, ib: np.ndarray) -> np.ndarray:
    """|a[ia[i]] & b[ib[j]]| for every i, j, int64 (len(ia), len(ib))."""
    i, j = np.meshgrid(ia, ib, indexing="ij")
    return pair_overlaps(a, i.ravel(), b, j.ravel()).reshape(len(ia), len(ib))


def boundary_matches(a: Stack, ia: np.ndarray, b: Stack, ib: np.ndarray) -> tuple[int, int]:
    """Summed boundary true positives of the pairs (a[ia[k]], b[ib[k]]).

    Returns (sum |B_a & dil(B_b)|, sum |B_b & dil(B_a)|): the precision and recall counts when
    ``a`` holds the predictions. Pairs too far apart to match are skipped.
    """
    ia, ib = np.asarray(ia, dtype=np.int64), np.asarray(ib, dtype=np.int64)
    ea, eb, g = a.extents[ia], b.extents[ib], a.radius + 1
    near = np.flatnonzero(meets(intersect_extents(ea + [-g, g, -g, g], eb)))
    prec = rec = 0
    for pos, win in windows(union_extents(ea[near], eb[near]), a.shape, g):
        ba = boundary_maps(win.crop(a.masks, ia[near[pos]]))
        bb = boundary_maps(win.crop(b.masks, ib[near[pos]]))
        prec += np.count_nonzero(ba & dilate(bb, a.radius))
        rec += np.count_nonzero(bb & dilate(ba, a.radius))
    return int(prec), int(rec)
