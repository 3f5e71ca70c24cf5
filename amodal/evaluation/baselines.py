"""Honest amodal baselines and the ground truth, as predictors (:mod:`amodal.evaluation.predictor`).

Each is ``(sample, visible_masks) -> amodal_masks``: ``visible_masks`` (N, H, W) bool holds the
visible mask fed for each of the sample's N instances (row k = instance k); the result is
(N, H, W) bool. ``BASELINES`` (a :class:`manifests.registry.Registry`) names the baselines every
command accepts (``--method``, ``--masks``) and the demo compares with: register a predictor there
to add one; the first sentence of its docstring is its ``--help`` text (:func:`baseline_help`).
"""
from __future__ import annotations

import cv2
import numpy as np

from amodal.evaluation.predictor import Predictor
from manifests import Sample
from manifests.errors import InputError
from manifests.registry import Registry

VISIBLE = "visible"
CONVEX_HULL = "convex-hull"
GROUND_TRUTH = "gt-amodal"


def visible(sample: Sample, visible_masks: np.ndarray) -> np.ndarray:
    """Amodal = the visible mask itself, no completion: the grasping baseline of the paper."""
    return np.array(visible_masks, dtype=bool)


def convex_hull(sample: Sample, visible_masks: np.ndarray) -> np.ndarray:
    """Amodal = the filled convex hull of each visible mask. An empty mask stays empty."""
    masks = np.ascontiguousarray(visible_masks, dtype=bool)
    out = np.zeros(masks.shape, dtype=np.uint8)
    for k, mask in enumerate(masks):
        points = cv2.findNonZero(mask.view(np.uint8))
        if points is not None:
            cv2.fillConvexPoly(out[k], cv2.convexHull(points), 1)
    return out.astype(bool) | masks


def ground_truth(sample: Sample, visible_masks: np.ndarray) -> np.ndarray:
    """Amodal = the sample's ground truth, what a perfect model gives: every score 100."""
    if np.shape(visible_masks) != sample.amodal_masks.shape:
        raise InputError(f"{GROUND_TRUTH}: {np.shape(visible_masks)} visible masks for image {sample.key!r} "
                         f"with ground truth {sample.amodal_masks.shape}")
    return sample.amodal_masks.copy()


BASELINES: Registry[Predictor] = Registry("baseline")
BASELINES.register(VISIBLE, visible)
BASELINES.register(CONVEX_HULL, convex_hull)
BASELINES.register(GROUND_TRUTH, ground_truth)


def honest_baselines() -> list[str]:
    """The baselines that see only the visible masks (every one but the ground truth), in
    registration order: the methods the demo compares LAC-Net with."""
    return [name for name in BASELINES if name != GROUND_TRUTH]


def baseline_help(name: str) -> str:
    """``name``, with the first sentence of its predictor's docstring in parentheses when it has
    one (``visible (amodal = the visible mask itself, ...)``): a baseline in ``--help``."""
    doc = " ".join((BASELINES[name].__doc__ or "").split())
    summary = doc.split(". ")[0].rstrip(".")
    return f"{name} ({summary[:1].lower()}{summary[1:]})" if summary else name
