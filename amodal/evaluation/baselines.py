"""Honest amodal baselines and the ground truth, as predictors (:mod:`amodal.evaluation.predictor`).

Each is ``(sample, visible_masks) -> amodal_masks``: ``visible_masks`` (N, H, W) bool holds the
visible mask fed for each of the sample's N instances (row k = instance k); the result is
(N, H, W) bool. ``BASELINES`` (a :class:`manifests.registry.Registry`) names the baselines every
command accepts (``--method``, ``--masks``) and the demo compares with: register a predictor there
to add one; the first sentence of its docstring is its ``--help`` text (:func:`baseline_help`), and
``TITLES`` holds the short name tables show for it.
"""
from __future__ import annotations

import cv2
import numpy as np

from amodal.evaluation.predictor import Predictor, predictor_record
from manifests import Sample
from manifests.errors import InputError
from manifests.registry import Registry

VISIBLE = "visible"
CONVEX_HULL = "convex-hull"
CONVEX_HULL_DEPTH = "convex-hull-depth"
CONVEX_HULL_DEPTH_TIGHT = "convex-hull-depth-5mm"
GROUND_TRUTH = "gt-amodal"
# How far behind the object's nearest visible pixel a hidden part of it may lie: the tolerance of a
# checkpoint's masks cut by depth (``--depth-cut on``, the demo's LAC-Net masks).
DEPTH_TOLERANCE_M = 0.02
# The depth-cut hulls' tolerances, chosen in the baselines' favour on generated held-out scenes
# (docs/EXPERIMENTS.md): at 1 cm the hull scores its best mIoU occ, at 0.5 cm its best mIoU full.
HULL_TOLERANCES_M = {CONVEX_HULL_DEPTH: 0.01, CONVEX_HULL_DEPTH_TIGHT: 0.005}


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


def depth_cut(sample: Sample, visible_masks: np.ndarray, amodal_masks: np.ndarray, *,
              tolerance: float = DEPTH_TOLERANCE_M) -> np.ndarray:
    """``amodal_masks`` less each pixel beyond its visible mask where the sample's depth is valid
    and farther than the object's nearest visible pixel (of valid depth) plus ``tolerance`` metres:
    an object cannot be hidden where the camera sees something behind it."""
    depth = np.nan_to_num(np.asarray(sample.depth, dtype=np.float32))
    out = np.array(amodal_masks, dtype=bool)
    for k, visible_mask in enumerate(np.asarray(visible_masks, dtype=bool)):
        seen = visible_mask & (depth > 0)
        extra = out[k] & ~visible_mask
        if not seen.any() or not extra.any():
            continue
        rows, cols = np.nonzero(seen | extra)  # the nearest seen pixel of a pixel here lies here too
        box = np.s_[rows.min():rows.max() + 1, cols.min():cols.max() + 1]
        _, labels = cv2.distanceTransformWithLabels((~seen[box]).view(np.uint8), cv2.DIST_L2, 5,
                                                    labelType=cv2.DIST_LABEL_PIXEL)
        label_depth = np.zeros(int(labels.max()) + 1, dtype=np.float32)
        label_depth[labels[seen[box]]] = depth[box][seen[box]]  # a seen pixel is its own nearest
        behind = extra[box] & (depth[box] > label_depth[labels] + tolerance)
        out[k][box] &= ~behind
    return out


class DepthCut:
    """Another predictor's amodal masks cut by depth (:func:`depth_cut`): what ``--depth-cut on``
    makes of a checkpoint. Its ``record`` is the inner predictor's with ``depth_cut_m``, so that a
    report of the cut masks is never taken for one of the uncut masks."""

    def __init__(self, inner: Predictor, tolerance: float = DEPTH_TOLERANCE_M) -> None:
        self.inner, self.tolerance = inner, tolerance
        self.record = {**predictor_record(inner), "depth_cut_m": tolerance}

    def __call__(self, sample: Sample, visible_masks: np.ndarray) -> np.ndarray:
        return depth_cut(sample, visible_masks, self.inner(sample, visible_masks), tolerance=self.tolerance)


class HullCutByDepth(DepthCut):
    """The convex hull cut by depth (:func:`depth_cut`) at ``tolerance`` metres: a baseline, whose
    docstring (its ``--help`` text) and record name the tolerance."""

    def __init__(self, tolerance: float) -> None:
        super().__init__(convex_hull, tolerance)
        self.__name__ = f"convex_hull_depth_{tolerance * 1000:g}mm"
        self.__doc__ = (f"Amodal = the convex hull less the pixels where the depth shows something more than "
                        f"{tolerance * 100:g} cm behind the object. A hull pixel outside the visible mask is "
                        "dropped where its valid depth is farther than the object's nearest visible pixel plus "
                        "the tolerance (:func:`depth_cut`).")


def ground_truth(sample: Sample, visible_masks: np.ndarray) -> np.ndarray:
    """Amodal = the sample's ground truth, what a perfect model gives: every score 100."""
    if np.shape(visible_masks) != sample.amodal_masks.shape:
        raise InputError(f"{GROUND_TRUTH}: {np.shape(visible_masks)} visible masks for image {sample.key!r} "
                         f"with ground truth {sample.amodal_masks.shape}")
    return sample.amodal_masks.copy()


BASELINES: Registry[Predictor] = Registry("baseline")
BASELINES.register(VISIBLE, visible)
BASELINES.register(CONVEX_HULL, convex_hull)
BASELINES.register(CONVEX_HULL_DEPTH, HullCutByDepth(HULL_TOLERANCES_M[CONVEX_HULL_DEPTH]))
BASELINES.register(CONVEX_HULL_DEPTH_TIGHT, HullCutByDepth(HULL_TOLERANCES_M[CONVEX_HULL_DEPTH_TIGHT]))
BASELINES.register(GROUND_TRUTH, ground_truth)

TITLES = {VISIBLE: "visible", CONVEX_HULL: "convex hull",
          **{name: f"depth-cut hull {tolerance * 100:g} cm" for name, tolerance in HULL_TOLERANCES_M.items()}}


def title(name: str) -> str:
    """The short name of a baseline in tables (``TITLES``; a plug-in's own name where it has none)."""
    return TITLES.get(name, name)


def honest_baselines() -> list[str]:
    """The baselines that see only the visible masks (every one but the ground truth), in
    registration order: the methods the demo compares LAC-Net with."""
    return [name for name in BASELINES if name != GROUND_TRUTH]


def table_order(names) -> list[str]:
    """``names`` with the honest baselines first, in registration order, then the others as given
    (LAC-Net) and the ground truth last: the order tables show methods in, whatever order a JSON
    file kept them in."""
    names, honest = list(names), honest_baselines()
    return ([n for n in honest if n in names] + [n for n in names if n not in honest and n != GROUND_TRUTH]
            + [GROUND_TRUTH] * (GROUND_TRUTH in names))


def baseline_help(name: str) -> str:
    """``name``, with the first sentence of its predictor's docstring in parentheses when it has
    one (``visible (amodal = the visible mask itself, ...)``): a baseline in ``--help``."""
    doc = " ".join((BASELINES[name].__doc__ or "").split())
    summary = doc.split(". ")[0].rstrip(".")
    return f"{name} ({summary[:1].lower()}{summary[1:]})" if summary else name
