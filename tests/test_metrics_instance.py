"""Per-instance mIoU (C2F-Seg / LAC-Net), invisible-mask metrics and occlusion classification."""
import math

import numpy as np
import pytest
from eval_fixtures import random_sample, rect, stack

from amodal.evaluation import metrics
from manifests.errors import InputError

SHAPE = (20, 20)
ROW = (1, 10)
SCORE_KEYS = ("overlap_p", "overlap_r", "overlap_f", "boundary_p", "boundary_r", "boundary_f", "f75")


def test_instance_miou_hand_computed():
    gt = stack(rect(ROW, (0, 0), (0, 5)), rect(ROW, (0, 0), (6, 9)), shape=ROW)
    visible = stack(rect(ROW, (0, 0), (0, 2)), rect(ROW, (0, 0), (6, 9)), shape=ROW)
    pred = stack(rect(ROW, (0, 0), (0, 4)), rect(ROW, (0, 0), (6, 9)), shape=ROW)
    r = metrics.instance_miou(pred, gt, visible)
    np.testing.assert_allclose(r["iou_full"], [5 / 6, 1.0])
    np.testing.assert_allclose(r["iou_occ"], [2 / (3 + 1e-6), 0.0])  # hidden: pred 2 of gt 3 px
    np.testing.assert_array_equal(r["has_occ"], [True, False])
    assert r["miou_full"] == pytest.approx((5 / 6 + 1) / 2)
    assert r["miou_occ"] == pytest.approx(2 / 3)


def test_instance_miou_edge_cases():
    empty = np.zeros((1,) + ROW, bool)
    two_empty = metrics.instance_miou(empty, empty, empty)
    assert two_empty["iou_full"][0] == 1.0 and not two_empty["has_occ"][0]
    assert math.isnan(two_empty["miou_occ"])
    # empty visible mask: the whole amodal mask is the hidden part
    gt = stack(rect(ROW, (0, 0), (0, 9)), shape=ROW)
    pred = stack(rect(ROW, (0, 0), (0, 7)), shape=ROW)
    r = metrics.instance_miou(pred, gt, empty)
    assert r["iou_full"][0] == pytest.approx(0.8) and r["has_occ"][0]
    assert r["miou_occ"] == pytest.approx(8 / (10 + 1e-6), abs=1e-12)
    missed = metrics.instance_miou(empty, gt, empty)   # no prediction at all
    assert missed["miou_full"] == pytest.approx(1e-10 / (10 + 1e-10)) and missed["miou_occ"] == 0.0
    none = metrics.instance_miou(np.zeros((0,) + ROW, bool), np.zeros((0,) + ROW, bool),
                                 np.zeros((0,) + ROW, bool))
    assert math.isnan(none["miou_full"]) and math.isnan(none["miou_occ"])
    with pytest.raises(InputError, match="2 predicted, 1 ground-truth"):
        metrics.instance_miou(np.zeros((2,) + ROW, bool), gt, empty)


def test_instance_miou_is_per_instance_so_order_only_permutes():
    s = random_sample(7, n=6)
    pred = random_sample(8, n=6).amodal_masks
    r = metrics.instance_miou(pred, s.amodal_masks, s.visible_masks)
    perm = np.random.default_rng(0).permutation(6)
    p = metrics.instance_miou(pred[perm], s.amodal_masks[perm], s.visible_masks[perm])
    np.testing.assert_allclose(p["iou_full"], r["iou_full"][perm])
    assert p["miou_full"] == pytest.approx(r["miou_full"]) and p["miou_occ"] == pytest.approx(r["miou_occ"])


def test_predicted_occlusion_class():
    amodal = stack(rect(SHAPE, (0, 9), (0, 9)), rect(SHAPE, (0, 9), (0, 9)), np.zeros(SHAPE, bool),
                   np.zeros(SHAPE, bool))
    visible = stack(rect(SHAPE, (0, 9), (0, 4)), rect(SHAPE, (0, 9), (0, 9)) & ~rect(SHAPE, (0, 3), (0, 0)),
                    np.zeros(SHAPE, bool), rect(SHAPE, (0, 0), (0, 0)))
    occ, cls = metrics.predicted_occlusion(amodal, visible)
    np.testing.assert_array_equal(occ.areas, [50, 4, 0, 1])
    np.testing.assert_array_equal(occ.masks, amodal ^ visible)
    # 50 % and 4 % hidden; empty amodal: 0/0 is not occluded, 1/0 is (as the published division)
    np.testing.assert_array_equal(cls, [True, False, False, True])
    _, own = metrics.predicted_occlusion(amodal, visible, pred_class=[False, True, True, False])
    np.testing.assert_array_equal(own, [False, True, True, False])


def invisible_case():
    """GT: A (rows/cols 5..9) hidden at cols 7..9, B (rows/cols 12..15) fully visible.

    Predictions: A's amodal reaches col 7 only; B's spills one column to col 16 (20 % hidden).
    """
    gt_amodal = stack(rect(SHAPE, (5, 9), (5, 9)), rect(SHAPE, (12, 15), (12, 15)))
    gt_visible = stack(rect(SHAPE, (5, 9), (5, 6)), rect(SHAPE, (12, 15), (12, 15)))
    pred_amodal = stack(rect(SHAPE, (5, 9), (5, 7)), rect(SHAPE, (12, 15), (12, 16)))
    pred_occ, pred_cls = metrics.predicted_occlusion(pred_amodal, gt_visible)
    return pred_occ.masks, pred_cls, gt_amodal & ~gt_visible, np.array([True, False])


def test_invisible_metrics_hand_computed():
    pred_occ, pred_cls, gt_occ, gt_cls = invisible_case()
    np.testing.assert_array_equal(pred_cls, [True, True])
    r = metrics.invisible_prf(pred_occ, pred_cls, gt_occ, gt_cls, [(0, 0), (1, 1)])
    # overlap 5 px (A only: B's GT is not occluded); predicted occluded area 5 + 4; GT 15
    assert r["overlap_p"] == pytest.approx(5 / 9) and r["overlap_r"] == pytest.approx(5 / 15)
    assert r["overlap_f"] == pytest.approx(float(metrics.f_measure(5 / 9, 1 / 3)))
    # boundary: A's predicted ring 12 px all within 1 px of the GT ring (16 px, 10 matched);
    # B's spill ring (10 px) counts in the precision denominator only
    assert r["boundary_p"] == pytest.approx(12 / 22) and r["boundary_r"] == pytest.approx(10 / 16)
    assert r["boundary_f"] == pytest.approx(float(metrics.f_measure(12 / 22, 10 / 16)))
    assert r["f75"] == 0.0  # A's pair: P 1, R 1/3, F 0.5
    # every assigned pair's predicted occlusion enters the union: 5 / (5 + 4 + 15 - 5)
    assert r["miou"] == pytest.approx(5 / 19)
    only_a = metrics.invisible_prf(pred_occ[:1], pred_cls[:1], gt_occ[:1], gt_cls[:1], [(0, 0)])
    assert only_a["overlap_p"] == 1.0 and only_a["boundary_p"] == 1.0
    assert only_a["miou"] == pytest.approx(1 / 3)
    assert only_a["boundary_r"] == pytest.approx(10 / 16)


def test_invisible_f75_counts_pairs_over_gt_occluded():
    occ = stack(rect(SHAPE, (0, 3), (0, 3)), rect(SHAPE, (10, 13), (10, 13)))
    pred = stack(rect(SHAPE, (0, 3), (0, 2)), rect(SHAPE, (10, 13), (10, 13)))
    r = metrics.invisible_prf(pred, [True, True], occ, [True, True], [(0, 0), (1, 1)])
    assert r["f75"] == 1.0      # F 6/7 and 1
    r = metrics.invisible_prf(pred, [True, False], occ, [True, True], [(0, 0), (1, 1)])
    assert r["f75"] == 0.5      # the second prediction says not occluded: its pair does not count
    assert r["overlap_p"] == 1.0 and r["overlap_r"] == pytest.approx(12 / 32)


@pytest.mark.parametrize("pred_cls,gt_cls,expected", [
    ([False, False], [True, False], (1, 0, 0, 1, 0, 0, 0)),   # GT occluded, none predicted
    ([True, False], [False, False], (0, 1, 0, 0, 1, 0, 0)),   # predicted occluded, none in GT
    ([False, False], [False, False], (1, 1, 1, 1, 1, 1, 1)),  # neither
])
def test_invisible_edge_cases(pred_cls, gt_cls, expected):
    pred_occ, _, gt_occ, _ = invisible_case()
    r = metrics.invisible_prf(pred_occ, pred_cls, gt_occ, gt_cls, [(0, 0), (1, 1)])
    assert tuple(r[k] for k in SCORE_KEYS) == expected
    # no pair contributes an overlap; the union still holds the assigned predicted occlusion
    assert r["miou"] == 0.0


def test_invisible_without_any_instance():
    none = np.zeros((0,) + SHAPE, bool)
    r = metrics.invisible_prf(none, [], none, [], [])
    assert tuple(r[k] for k in SCORE_KEYS) == (1,) * 7 and r["miou"] == 0.0


def test_occlusion_classification_counts():
    _, pred_cls, _, gt_cls = invisible_case()
    counts = metrics.occlusion_counts(pred_cls, gt_cls, [(0, 0), (1, 1)])
    assert counts == {"correct": 1, "assigned": 2, "predictions": 2, "ground_truth": 2}
    more = metrics.occlusion_counts([True, False, False], [True, False], [(0, 0), (1, 2)])
    assert more == {"correct": 2, "assigned": 2, "predictions": 3, "ground_truth": 2}
    total = {k: counts[k] + more[k] for k in counts}
    r = metrics.occlusion_classification(total)
    assert r["acc"] == pytest.approx(3 / 4) and r["p"] == pytest.approx(3 / 5)
    assert r["r"] == pytest.approx(3 / 4) and r["f"] == pytest.approx(2 * 0.6 * 0.75 / 1.35)
    zero = metrics.occlusion_classification(dict.fromkeys(counts, 0))
    assert zero == {"p": 0.0, "r": 0.0, "f": 0.0, "acc": 0.0}
