"""Visible masks fed to a predictor: the ground truth's, or what a segmenter detected, and how
detections are matched to the ground-truth instances.

A visible source is any callable ``source(sample) -> Detections``: :func:`ground_truth`, a
:class:`DetectionsFile`, or a segmenter (``amodal.segment.predict.load_segmenter``, ``amodal.segment.sam``).

Detections of one image (:class:`Detections`): ``masks`` (K, H, W) bool, ``categories`` K class
names, ``scores`` (K,) float in 0..1, ``instance_ids`` (K,) int, the manifest instance id of each
mask when known (the ground truth; a file written with them), else ``None``, and ``class_probs``
(K, C) float32 over the C category names ``classes``, else ``None``: each detection's probability
of each category given that it is an object (a segmenter's whole softmax, of which
``categories`` keeps the top one; text targets read it, :mod:`amodal.grasp.targets`). Without ids,
:func:`match` pairs detections with ground-truth instances by the Hungarian algorithm on the IoU of
the visible masks (pairs with IoU 0 stay unmatched). A ground-truth instance no detection is
matched to is *missed*; a detection matched to none is *false*.

Detections file: an ``.npz`` (``numpy.savez_compressed``, :func:`write_detections`) holding, for
every image key, ``<key>/masks`` (K, H, W) bool or uint8 (non-zero = inside) and either
``<key>/instance_ids`` (K,) int (masks already matched to manifest instances) or
``<key>/scores`` (K,) float32 and ``<key>/categories`` (K,) unicode (a segmenter's output);
both may be present. ``<key>/class_probs`` (K, C) float32, optional, needs the file-level array
``classes`` (C,) unicode (a name without ``/``, so no image key's). Every image key of the
evaluated split must be in it.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from zipfile import BadZipFile

import numpy as np
from scipy.optimize import linear_sum_assignment

import manifests
from manifests import atomic
from manifests.errors import InputError

VISIBLE_GT = "gt"
CLASSES = "classes"


@dataclass
class Detections:
    """The visible masks found in one image (module docstring)."""

    masks: np.ndarray
    categories: list[str]
    scores: np.ndarray
    instance_ids: np.ndarray | None = None
    class_probs: np.ndarray | None = None
    classes: list[str] | None = None

    def __len__(self) -> int:
        return len(self.masks)

    def take(self, index: np.ndarray | list[int]) -> Detections:
        """The detections at ``index`` (an int array or a bool mask), in that order."""
        index = np.asarray(index)
        rows = np.flatnonzero(index) if index.dtype == bool else index.astype(np.int64)
        return Detections(self.masks[rows], [self.categories[i] for i in rows], self.scores[rows],
                          None if self.instance_ids is None else self.instance_ids[rows],
                          None if self.class_probs is None else self.class_probs[rows], self.classes)


VisibleSource = Callable[[manifests.Sample], Detections]


def ground_truth(sample: manifests.Sample) -> Detections:
    """The sample's ground-truth visible masks as detections (score 1, ids known)."""
    return Detections(sample.visible_masks, list(sample.categories), np.ones(len(sample), dtype=np.float32),
                      np.asarray(sample.instance_ids, dtype=np.int64))


def iou_matrix(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(len(a), len(b)) IoU of two (N, H, W) bool mask stacks (0 where both are empty)."""
    fa, fb = a.reshape(len(a), -1).astype(np.float32), b.reshape(len(b), -1).astype(np.float32)
    inter = fa @ fb.T
    union = fa.sum(1)[:, None] + fb.sum(1)[None, :] - inter
    return np.divide(inter, union, out=np.zeros_like(inter), where=union > 0)


def match(detections: Detections, sample: manifests.Sample) -> np.ndarray:
    """(K,) the row of the ground-truth instance each detection is matched to, -1 for none: by
    instance id when the detections carry them, else Hungarian on visible-mask IoU (IoU > 0)."""
    out = np.full(len(detections), -1, dtype=np.int64)
    if detections.instance_ids is not None:
        rows = {int(i): k for k, i in enumerate(sample.instance_ids)}
        return np.array([rows.get(int(i), -1) for i in detections.instance_ids], dtype=np.int64)
    if not len(detections) or not len(sample):
        return out
    iou = iou_matrix(detections.masks, sample.visible_masks)
    det, gt = linear_sum_assignment(-iou)
    keep = iou[det, gt] > 0
    out[det[keep]] = gt[keep]
    return out


def aligned(matched: np.ndarray, n: int) -> np.ndarray:
    """(n,) the detection matched to each ground-truth row, -1 where it was missed."""
    out = np.full(n, -1, dtype=np.int64)
    hit = matched >= 0
    out[matched[hit]] = np.flatnonzero(hit)
    return out


def detected_sample(sample: manifests.Sample, detections: Detections, matched: np.ndarray) -> manifests.Sample:
    """``sample`` as the detections see it, what a predictor is called with: the same frame, one
    instance per detection (visible = the detected mask, amodal = the matched ground truth's, empty
    for a false detection; the matched instance's id, fresh ids above the sample's for the rest)."""
    if detections.masks is sample.visible_masks and np.array_equal(matched, np.arange(len(sample))):
        return sample
    hit = matched >= 0
    amodal = np.zeros(detections.masks.shape, dtype=bool)
    amodal[hit] = sample.amodal_masks[matched[hit]]
    ids = np.zeros(len(detections), dtype=np.int64)
    ids[hit] = sample.instance_ids[matched[hit]]
    top = int(sample.instance_ids.max(initial=0))
    ids[~hit] = top + 1 + np.arange(int((~hit).sum()))
    return manifests.Sample(rgb=sample.rgb, depth=sample.depth, K=sample.K, visible_masks=detections.masks,
                            amodal_masks=amodal, instance_ids=ids, categories=detections.categories,
                            meta=sample.meta, key=sample.key, depth_scale=sample.depth_scale)


def write_detections(path: str | Path, detections: dict[str, Detections]) -> None:
    """Write a detections file (module docstring): ``{image_key: Detections}``."""
    arrays = {}
    classes = {tuple(det.classes) for det in detections.values() if det.class_probs is not None}
    if len(classes) > 1:
        raise ValueError(f"{path}: detections with class probabilities over different class lists {sorted(classes)}")
    if classes:
        arrays[CLASSES] = np.asarray(classes.pop(), dtype=np.str_)
    for key, det in detections.items():
        arrays[f"{key}/masks"] = np.asarray(det.masks, dtype=bool)
        arrays[f"{key}/scores"] = np.asarray(det.scores, dtype=np.float32)
        arrays[f"{key}/categories"] = np.asarray(det.categories, dtype=np.str_).reshape(len(det))
        if det.instance_ids is not None:
            arrays[f"{key}/instance_ids"] = np.asarray(det.instance_ids, dtype=np.int64)
        if det.class_probs is not None:
            probs = np.asarray(det.class_probs, dtype=np.float32)
            arrays[f"{key}/class_probs"] = probs.reshape(len(det), len(det.classes))
    with atomic.atomic_path(path) as tmp, open(tmp, "wb") as fh:
        np.savez_compressed(fh, **arrays)


class DetectionsFile:
    """A detections file (format: module docstring) as a visible source, read one image at a time;
    ``classes`` names the columns of its class probabilities (None: the file has none)."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        try:
            self._npz = np.load(self.path, allow_pickle=False)
        except (OSError, ValueError, BadZipFile) as exc:
            raise InputError(f"{self.path}: not a readable .npz detections file ({exc})") from exc
        if not isinstance(self._npz, np.lib.npyio.NpzFile):
            raise InputError(f"{self.path}: a single array, not an .npz detections file")
        self.files = set(self._npz.files)
        self.classes = [str(c) for c in self._npz[CLASSES].reshape(-1)] if CLASSES in self.files else None
        self.record = {"visible": str(self.path)}

    def __call__(self, sample: manifests.Sample) -> Detections:
        """The detections of ``sample``'s image, checked against it."""
        where = f"{self.path}: image {sample.key!r}"
        if f"{sample.key}/masks" not in self.files:
            raise InputError(f"{where}: no array {sample.key + '/masks'!r}")
        stack = self._npz[f"{sample.key}/masks"]
        if stack.ndim != 3 or stack.shape[1:] != (sample.height, sample.width):
            raise InputError(f"{where}: masks have shape {stack.shape}, the image is "
                             f"{sample.height}x{sample.width}")
        k = len(stack)
        ids = self._array(sample.key, "instance_ids", k, where)
        if ids is None and f"{sample.key}/scores" not in self.files:
            raise InputError(f"{where}: neither {sample.key + '/instance_ids'!r} nor {sample.key + '/scores'!r}")
        if ids is not None:
            if len(np.unique(ids)) != k:
                raise InputError(f"{where}: instance_ids {ids.tolist()} are not {k} unique ids")
            unknown = sorted(set(ids.tolist()) - set(sample.instance_ids.tolist()))
            if unknown:
                raise InputError(f"{where}: instance ids {unknown} are not in the manifest "
                                 f"(ids there: {sample.instance_ids.tolist()})")
            ids = ids.astype(np.int64)
        scores = self._array(sample.key, "scores", k, where)
        categories = self._array(sample.key, "categories", k, where)
        probs = self._class_probs(sample.key, k, where)
        if categories is None and ids is not None:
            rows = {int(i): c for i, c in zip(sample.instance_ids, sample.categories)}
            categories = [rows[int(i)] for i in ids]
        return Detections(stack != 0, [str(c) for c in (categories if categories is not None else ["object"] * k)],
                          np.ones(k, np.float32) if scores is None else scores.astype(np.float32), ids,
                          probs, None if probs is None else self.classes)

    def _class_probs(self, key: str, k: int, where: str) -> np.ndarray | None:
        """``<key>/class_probs`` checked to be (k, C) probabilities, None when absent."""
        if f"{key}/class_probs" not in self.files:
            return None
        if self.classes is None:
            raise InputError(f"{self.path}: class_probs without the array {CLASSES!r} naming their columns")
        probs = self._npz[f"{key}/class_probs"]
        c = len(self.classes)
        if probs.shape != (k, c):
            raise InputError(f"{where}: class_probs has shape {probs.shape}, expected ({k}, {c}) "
                             f"(one row per mask, one column per class)")
        if not (np.isfinite(probs).all() and ((probs >= 0) & (probs <= 1)).all()):
            raise InputError(f"{where}: class_probs holds values outside 0..1")
        return probs.astype(np.float32)

    def _array(self, key: str, name: str, k: int, where: str) -> np.ndarray | None:
        """``<key>/<name>`` checked to hold one value per mask, None when absent."""
        if f"{key}/{name}" not in self.files:
            return None
        values = self._npz[f"{key}/{name}"]
        if values.shape != (k,):
            raise InputError(f"{where}: {name} has shape {values.shape}, expected ({k},) (one per mask)")
        return values

    def close(self) -> None:
        """Close the underlying file."""
        self._npz.close()
