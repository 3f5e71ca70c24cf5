"""Recall and precision of detected visible masks at an IoU threshold: a lenient score for rough labels.

Predictions ``pred`` (K, H, W) bool and labels ``gt`` (M, H, W) bool of one image are paired by
the Hungarian algorithm on their IoU (``scipy.optimize.linear_sum_assignment``, total IoU
maximised); a pair counts as a hit when its IoU >= ``threshold`` (0.5 by default). Empty masks
are left out on both sides. Result: ``labels`` M, ``detections`` K, ``hits``, ``recall`` =
hits / M and ``precision`` = hits / K (fractions; None where the count is 0).
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from amodal.evaluation.detections import iou_matrix

IOU_THRESHOLD = 0.5


def fraction(hits: int, count: int) -> float | None:
    """hits / count, None when count is 0 (nothing to score)."""
    return hits / count if count else None


def recall_precision(pred: np.ndarray, gt: np.ndarray, threshold: float = IOU_THRESHOLD) -> dict:
    """Hits, recall and precision of one image's ``pred`` masks against its ``gt`` masks (module docstring)."""
    pred = np.asarray(pred, dtype=bool)
    gt = np.asarray(gt, dtype=bool)
    pred, gt = pred[pred.any(axis=(1, 2))], gt[gt.any(axis=(1, 2))]
    hits = 0
    if len(pred) and len(gt):
        iou = iou_matrix(pred, gt)
        rows, cols = linear_sum_assignment(iou, maximize=True)
        hits = int(np.count_nonzero(iou[rows, cols] >= threshold))
    return counts_scores({"labels": len(gt), "detections": len(pred), "hits": hits})


def counts_scores(counts: dict) -> dict:
    """``counts`` (``labels``, ``detections``, ``hits``) with their ``recall`` and ``precision``."""
    return {**counts, "recall": fraction(counts["hits"], counts["labels"]),
            "precision": fraction(counts["hits"], counts["detections"])}
