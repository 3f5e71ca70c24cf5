"""The published amodal-segmentation metrics, vectorised with numpy (definition: docs/METRICS.md).

Inputs are the masks of one image as per-instance stacks, ``(N, H, W)`` bool (anything non-zero
counts as inside). Every score is a fraction in 0..1; reports multiply by 100.

- Per-instance protocol (C2F-Seg / LAC-Net): :func:`instance_miou` gives IoU_full and IoU_occ of
  every ground-truth instance, given the visible mask that was fed to the model.
- Per-image protocol (UOAIS-Net on OSD-amodal): :func:`match_prf` matches predictions to ground
  truth by the Hungarian algorithm on the overlap F-measure matrix (pairs with F = 0 stay in the
  assignment) and pools overlap and boundary P/R/F over the image, plus F@.75. :func:`scene_miou`,
  :func:`invisible_prf` and :func:`occlusion_counts` reuse that assignment. A dataset value is the
  unweighted mean over images; :func:`occlusion_classification` turns counts summed over the
  dataset into P_O / R_O / F_O / ACC_O.

An empty mask is not an instance: the published code finds instances as the labels present in a
label map, where an empty mask never appears, so :func:`match_prf` leaves empty masks out.
A ratio whose denominator is zero (possible only for degenerate masks, e.g. one covering the
whole image has no boundary pixel) is 0 here, where the published code would produce NaN.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.optimize import linear_sum_assignment

from amodal.evaluation.mask_stack import (
    Stack,
    areas,
    as_stack,
    boundary_matches,
    overlap_matrix,
    pair_overlaps,
    stack_of,
    union_extents,
    windows,
)
from manifests.errors import InputError

F_THRESHOLD = 0.75         # F@.75 counts pairs with F strictly above this
OCCLUDED_FRACTION = 0.05   # predicted occluded when |amodal xor visible| / |amodal| >= this

Assignment = Sequence[tuple[int, int]]


def ratio(num: np.ndarray | float, den: np.ndarray | float) -> np.ndarray:
    """num / den elementwise, 0 where den is 0."""
    num, den = np.asarray(num, dtype=np.float64), np.asarray(den, dtype=np.float64)
    return np.divide(num, den, out=np.zeros(np.broadcast(num, den).shape), where=den != 0)


def f_measure(p: np.ndarray | float, r: np.ndarray | float) -> np.ndarray:
    """2PR / (P + R) elementwise, 0 where P + R is 0."""
    p, r = np.asarray(p, dtype=np.float64), np.asarray(r, dtype=np.float64)
    return ratio(2 * p * r, p + r)


def _scores(overlap_p: float, overlap_r: float, boundary_p: float, boundary_r: float,
            f75: float) -> dict:
    """The six P/R/F values and F@.75 as plain floats."""
    return {"overlap_p": float(overlap_p), "overlap_r": float(overlap_r),
            "overlap_f": float(f_measure(overlap_p, overlap_r)),
            "boundary_p": float(boundary_p), "boundary_r": float(boundary_r),
            "boundary_f": float(f_measure(boundary_p, boundary_r)), "f75": float(f75)}


def match_prf(pred_masks: np.ndarray | Stack, gt_masks: np.ndarray | Stack) -> dict:
    """Hungarian-matched overlap and boundary P/R/F and F@.75 of one image (UOAIS-Net protocol).

    ``pred_masks`` (N, H, W) and ``gt_masks`` (M, H, W) bool. Returns ``overlap_p/r/f``,
    ``boundary_p/r/f``, ``f75`` (floats 0..1) and ``assignment``: (gt_index, pred_index) pairs
    into the given stacks, sorted by gt_index. No prediction but GT: P = 1, R = 0; predictions
    but no GT: P = 0, R = 1; neither: everything 1 (F@.75 included).
    """
    gt = stack_of("gt_masks", gt_masks)
    pred = stack_of("pred_masks", pred_masks, gt.shape)
    gi, pj = np.flatnonzero(gt.areas), np.flatnonzero(pred.areas)
    if not len(gi) or not len(pj):
        p, r = (0.0, 1.0) if len(pj) else (1.0, float(not len(gi)))
        return {**_scores(p, r, p, r, float(not len(gi) and not len(pj))), "assignment": []}
    tp = overlap_matrix(gt, gi, pred, pj)
    f = f_measure(ratio(tp, pred.areas[pj][None, :]), ratio(tp, gt.areas[gi][:, None]))
    rows, cols = linear_sum_assignment(f, maximize=True)
    matched = tp[rows, cols].sum()
    bp_tp, br_tp = boundary_matches(pred, pj[cols], gt, gi[rows])
    scores = _scores(ratio(matched, pred.areas.sum()), ratio(matched, gt.areas.sum()),
                     ratio(bp_tp, pred.boundary_sizes(pj).sum()),
                     ratio(br_tp, gt.boundary_sizes(gi).sum()),
                     np.count_nonzero(f[rows, cols] > F_THRESHOLD) / len(gi))
    return {**scores, "assignment": [(int(gi[r]), int(pj[c])) for r, c in zip(rows, cols)]}


def _pairs(assignment: Assignment) -> tuple[np.ndarray, np.ndarray]:
    """The assignment as two int arrays (gt indices, pred indices)."""
    pairs = np.asarray(assignment, dtype=np.int64).reshape(-1, 2)
    return pairs[:, 0], pairs[:, 1]


def scene_miou(pred_masks: np.ndarray | Stack, gt_masks: np.ndarray | Stack,
               assignment: Assignment) -> float:
    """Scene-protocol IoU of one image: sum|P&G| / (sum|P| + sum|G| - sum|P&G|) over the
    assigned pairs, 0 when the denominator is 0 (no assignment included)."""
    gt = stack_of("gt_masks", gt_masks)
    pred = stack_of("pred_masks", pred_masks, gt.shape)
    g_idx, p_idx = _pairs(assignment)
    inter = pair_overlaps(pred, p_idx, gt, g_idx).sum()
    return float(ratio(inter, pred.areas[p_idx].sum() + gt.areas[g_idx].sum() - inter))


def predicted_occlusion(pred_amodal: np.ndarray | Stack, pred_visible: np.ndarray | Stack,
                        pred_class: np.ndarray | None = None) -> tuple[Stack, np.ndarray]:
    """Predicted occluded parts (amodal XOR visible) and their occlusion class ((N,) bool).

    The parts come as a :class:`Stack` (``.masks``: (N, H, W) bool), ready for
    :func:`invisible_prf`. The class is the model's own ``pred_class`` when given, else
    |occlusion| / |amodal| >= 0.05 (an empty amodal mask: occluded exactly when the visible mask
    is not empty, as the published integer division gives inf or NaN).
    """
    amodal = stack_of("pred_amodal", pred_amodal)
    visible = stack_of("pred_visible", pred_visible, amodal.shape)
    occ = Stack("pred_occ", amodal.masks ^ visible.masks,
                bounds=union_extents(amodal.extents, visible.extents))
    if pred_class is not None:
        return occ, np.asarray(pred_class, dtype=bool).reshape(len(occ))
    with np.errstate(divide="ignore", invalid="ignore"):
        frac = occ.areas / amodal.areas
    return occ, frac >= OCCLUDED_FRACTION


def invisible_prf(pred_occ: np.ndarray | Stack, pred_occluded: np.ndarray,
                  gt_occ: np.ndarray | Stack, gt_occluded: np.ndarray, assignment: Assignment) -> dict:
    """Invisible-mask P/R/F, boundary P/R/F, F@.75 and mIoU of one image over the amodal assignment.

    ``pred_occ`` (N, H, W) predicted occluded parts, ``pred_occluded`` (N,) their class;
    ``gt_occ`` (M, H, W) ground-truth occluded parts, ``gt_occluded`` (M,) the GT class.
    Every assigned pair's predicted occlusion enters the IoU union; a pair adds GT area, overlap,
    boundary matches and the F > 0.75 count only when both say occluded. Without predicted
    occluded but with GT occluded instances: P = 1, R = 0; the reverse: P = 0, R = 1; neither:
    all 1. ``miou`` follows neither rule (0 when its denominator is 0).
    """
    gt = stack_of("gt_occ", gt_occ)
    pred = stack_of("pred_occ", pred_occ, gt.shape)
    pred_cls = np.asarray(pred_occluded, dtype=bool).reshape(len(pred))
    gt_cls = np.asarray(gt_occluded, dtype=bool).reshape(len(gt))
    g_idx, p_idx = _pairs(assignment)
    both = gt_cls[g_idx] & pred_cls[p_idx]
    gc, pc = g_idx[both], p_idx[both]                # the pairs that count as occluded
    inter = pair_overlaps(pred, pc, gt, gc)
    overlap = inter.sum()
    miou = float(ratio(overlap, pred.areas[p_idx].sum() + gt.areas[gc].sum() - overlap))
    n_pred, n_gt = np.count_nonzero(pred_cls), np.count_nonzero(gt_cls)
    if not n_pred or not n_gt:
        p, r = (0.0, 1.0) if n_pred else (1.0, float(not n_gt))
        return {**_scores(p, r, p, r, float(not n_pred and not n_gt)), "miou": miou}
    pair_f = f_measure(ratio(inter, pred.areas[pc]), ratio(inter, gt.areas[gc]))
    bp_tp, br_tp = boundary_matches(pred, pc, gt, gc)
    scores = _scores(ratio(overlap, pred.areas[pred_cls].sum()), ratio(overlap, gt.areas[gt_cls].sum()),
                     ratio(bp_tp, pred.boundary_sizes(np.flatnonzero(pred_cls)).sum()),
                     ratio(br_tp, gt.boundary_sizes(np.flatnonzero(gt_cls)).sum()),
                     np.count_nonzero(pair_f > F_THRESHOLD) / n_gt)
    return {**scores, "miou": miou}


def occlusion_counts(pred_occluded: np.ndarray, gt_occluded: np.ndarray,
                     assignment: Assignment) -> dict:
    """Occlusion-classification counts of one image, to be summed over the dataset.

    ``correct``: assigned pairs whose predicted class equals the GT class; ``assigned``: pairs;
    ``predictions`` and ``ground_truth``: instance counts (the lengths of the class arrays).
    """
    pred_cls, gt_cls = np.asarray(pred_occluded, dtype=bool), np.asarray(gt_occluded, dtype=bool)
    g_idx, p_idx = _pairs(assignment)
    return {"correct": int(np.count_nonzero(pred_cls[p_idx] == gt_cls[g_idx])),
            "assigned": len(g_idx), "predictions": len(pred_cls), "ground_truth": len(gt_cls)}


def occlusion_classification(counts: dict) -> dict:
    """P_O, R_O, F_O and ACC_O (fractions) from dataset-summed :func:`occlusion_counts`."""
    p = float(ratio(counts["correct"], counts["predictions"]))
    r = float(ratio(counts["correct"], counts["ground_truth"]))
    return {"p": p, "r": r, "f": float(f_measure(p, r)),
            "acc": float(ratio(counts["correct"], counts["assigned"]))}


def instance_miou(pred_amodal: np.ndarray | Stack, gt_amodal: np.ndarray | Stack,
                  visible: np.ndarray) -> dict:
    """Per-instance IoU of one image's instances (C2F-Seg / LAC-Net protocol).

    Row k of the (N, H, W) stacks is one ground-truth instance: predicted amodal mask, GT amodal
    mask, and the visible mask fed to the model. IoU_full = (|A_p & A_g| + 1e-10) /
    (|A_p | A_g| + 1e-10); with O = A minus visible, IoU_occ = |O_p & O_g| / (|O_p | O_g| + 1e-6).
    Returns ``iou_full``, ``iou_occ`` (N,) float64, ``has_occ`` (N,) bool (O_g not empty),
    ``miou_full`` (mean) and ``miou_occ`` (mean over ``has_occ``); NaN when there is nothing to
    average. A dataset value pools the arrays of all images, not the per-image means.
    """
    gt = stack_of("gt_amodal", gt_amodal)
    pred = stack_of("pred_amodal", pred_amodal, gt.shape)
    vis = as_stack("visible", visible, gt.shape)
    if not len(pred) == len(gt) == len(vis):
        raise InputError(f"instance_miou: {len(pred)} predicted, {len(gt)} ground-truth and "
                         f"{len(vis)} visible masks; expected one of each per instance")
    # every count below lies inside A_p | A_g: windows around the union of the two extents
    ep = np.where(pred.areas[:, None] > 0, pred.extents, gt.extents)
    eg = np.where(gt.areas[:, None] > 0, gt.extents, ep)
    counts = np.zeros((5, len(gt)), dtype=np.int64)
    for pos, win in windows(union_extents(ep, eg), gt.shape):
        p, g, v = (win.crop(m, pos) for m in (pred.masks, gt.masks, vis))
        occ_p, occ_g = p & ~v, g & ~v
        counts[:, pos] = [areas(p & g), areas(p | g), areas(occ_p & occ_g), areas(occ_p | occ_g),
                          areas(occ_g)]
    iou_full = (counts[0] + 1e-10) / (counts[1] + 1e-10)
    iou_occ = counts[2] / (counts[3] + 1e-6)
    has_occ = counts[4] > 0
    return {"iou_full": iou_full, "iou_occ": iou_occ, "has_occ": has_occ,
            "miou_full": float(iou_full.mean()) if len(gt) else float("nan"),
            "miou_occ": float(iou_occ[has_occ].mean()) if has_occ.any() else float("nan")}
