"""Scene-protocol metrics (UOAIS-Net): Hungarian matching, pooled P/R/F, F@.75, scene mIoU."""
import itertools

import numpy as np
import pytest
from eval_fixtures import random_sample, rect, stack

from amodal.evaluation import metrics
from manifests.errors import InputError

SHAPE = (20, 20)  # diagonal 28.3 px: bound_pix 1, a plus-shaped tolerance
SCORE_KEYS = ("overlap_p", "overlap_r", "overlap_f", "boundary_p", "boundary_r", "boundary_f", "f75")


def test_shifted_square_hand_computed():
    gt = stack(rect(SHAPE, (5, 9), (5, 9)))
    pred = stack(rect(SHAPE, (5, 9), (7, 11)))
    r = metrics.match_prf(pred, gt)
    # overlap 15 of 25 each way; boundary rings of 20 px, 12 of them within 1 px of the other ring
    assert r["overlap_p"] == pytest.approx(0.6) and r["overlap_r"] == pytest.approx(0.6)
    assert r["overlap_f"] == pytest.approx(0.6)
    assert r["boundary_p"] == pytest.approx(0.6) and r["boundary_r"] == pytest.approx(0.6)
    assert r["boundary_f"] == pytest.approx(0.6)
    assert r["f75"] == 0 and r["assignment"] == [(0, 0)]
    assert metrics.scene_miou(pred, gt, r["assignment"]) == pytest.approx(15 / 35)


def test_pooled_precision_recall_hand_computed():
    gt = stack(rect(SHAPE, (0, 4), (0, 4)), rect(SHAPE, (10, 14), (10, 14)))
    pred = stack(rect(SHAPE, (10, 14), (10, 14)), rect(SHAPE, (0, 4), (0, 3)))
    r = metrics.match_prf(pred, gt)
    assert r["assignment"] == [(0, 1), (1, 0)]
    assert r["overlap_p"] == pytest.approx(45 / 45)
    assert r["overlap_r"] == pytest.approx(45 / 50)
    assert r["overlap_f"] == pytest.approx(2 * 0.9 / 1.9)
    assert r["f75"] == 1.0  # F = 0.889 and 1, both above 0.75
    assert metrics.scene_miou(pred, gt, r["assignment"]) == pytest.approx(45 / 50)


def test_f75_is_strictly_greater():
    gt = stack(rect(SHAPE, (1, 4), (0, 0)))                                 # 4 px
    inside = metrics.match_prf(stack(rect(SHAPE, (1, 3), (0, 0))), gt)     # P 1, R 3/4: F 6/7
    assert inside["overlap_f"] == pytest.approx(6 / 7) and inside["f75"] == 1.0
    shifted = metrics.match_prf(stack(rect(SHAPE, (0, 3), (0, 0))), gt)    # P = R = 3/4: F 0.75
    assert shifted["overlap_f"] == pytest.approx(0.75) and shifted["f75"] == 0.0


def test_zero_f_pairs_stay_assigned():
    gt = stack(rect(SHAPE, (0, 4), (0, 4)), rect(SHAPE, (10, 14), (10, 14)))
    pred = stack(rect(SHAPE, (0, 4), (0, 4)), rect(SHAPE, (10, 11), (0, 4)))  # second hits nothing
    r = metrics.match_prf(pred, gt)
    assert r["assignment"] == [(0, 0), (1, 1)]
    assert r["overlap_p"] == pytest.approx(25 / 35) and r["overlap_r"] == pytest.approx(25 / 50)
    assert r["f75"] == 0.5
    # the zero-F pair's areas enter the scene IoU: 25 / (35 + 50 - 25)
    assert metrics.scene_miou(pred, gt, r["assignment"]) == pytest.approx(25 / 60)
    lone = metrics.match_prf(stack(rect(SHAPE, (15, 19), (15, 19))), gt)
    assert len(lone["assignment"]) == 1 and lone["overlap_p"] == 0 and lone["overlap_f"] == 0


@pytest.mark.parametrize("n_pred,n_gt,expected", [
    (0, 2, (1, 0, 0, 1, 0, 0, 0)),   # no prediction
    (2, 0, (0, 1, 0, 0, 1, 0, 0)),   # no ground truth
    (0, 0, (1, 1, 1, 1, 1, 1, 1)),   # neither
])
def test_empty_edge_cases(n_pred, n_gt, expected):
    masks = stack(rect(SHAPE, (0, 4), (0, 4)), rect(SHAPE, (10, 14), (10, 14)))
    r = metrics.match_prf(masks[:n_pred], masks[:n_gt])
    assert tuple(r[k] for k in SCORE_KEYS) == expected and r["assignment"] == []
    assert metrics.scene_miou(masks[:n_pred], masks[:n_gt], r["assignment"]) == 0.0


def test_empty_masks_are_not_instances():
    gt = stack(rect(SHAPE, (0, 4), (0, 4)), np.zeros(SHAPE, bool))
    pred = stack(np.zeros(SHAPE, bool), rect(SHAPE, (0, 4), (0, 4)))
    r = metrics.match_prf(pred, gt)
    assert r["assignment"] == [(0, 1)] and r["f75"] == 1.0 and r["overlap_f"] == 1.0
    only_empty = metrics.match_prf(stack(np.zeros(SHAPE, bool)), gt)
    assert only_empty["overlap_p"] == 1 and only_empty["overlap_r"] == 0 and only_empty["assignment"] == []


def test_hungarian_maximises_total_f_over_min_n_m_pairs():
    # greedy would pair pred 0 with gt 0 (F 0.8) and leave pred 1 with nothing
    gt = stack(rect(SHAPE, (0, 0), (0, 9)), rect(SHAPE, (1, 1), (0, 9)))
    pred = stack(rect(SHAPE, (0, 1), (0, 9)) & ~rect(SHAPE, (1, 1), (0, 1)), rect(SHAPE, (0, 0), (0, 4)))
    r = metrics.match_prf(pred, gt)
    assert r["assignment"] == [(0, 1), (1, 0)]
    rng = np.random.default_rng(3)
    for _ in range(20):
        gt = rng.random((3, 6, 6)) > 0.5
        pred = rng.random((4, 6, 6)) > 0.5
        tp = (gt[:, None] & pred[None]).sum((2, 3))
        f = 2 * tp / (gt.sum((1, 2))[:, None] + pred.sum((1, 2))[None])
        best = max(sum(f[i, j] for i, j in enumerate(p)) for p in itertools.permutations(range(4), 3))
        r = metrics.match_prf(pred, gt)
        assert len(r["assignment"]) == 3
        assert sum(f[i, j] for i, j in r["assignment"]) == pytest.approx(best)


def test_instance_order_does_not_change_any_score():
    gt_sample = random_sample(1, n=6)
    pred_sample = random_sample(2, n=5)
    gt, pred = gt_sample.amodal_masks, pred_sample.amodal_masks
    r = metrics.match_prf(pred, gt)
    gp, pp = np.random.default_rng(0).permutation(len(gt)), np.random.default_rng(1).permutation(len(pred))
    s = metrics.match_prf(pred[pp], gt[gp])
    for key in SCORE_KEYS:
        assert s[key] == pytest.approx(r[key], abs=1e-12)
    assert sorted((int(gp[i]), int(pp[j])) for i, j in s["assignment"]) == r["assignment"]
    assert metrics.scene_miou(pred[pp], gt[gp], s["assignment"]) == \
        pytest.approx(metrics.scene_miou(pred, gt, r["assignment"]), abs=1e-12)


def test_identical_stacks_score_one():
    masks = random_sample(4, n=6).amodal_masks
    r = metrics.match_prf(masks, masks)
    assert all(r[k] == pytest.approx(1.0) for k in SCORE_KEYS)
    assert metrics.scene_miou(masks, masks, r["assignment"]) == pytest.approx(1.0)


def test_masks_of_different_sizes_are_rejected():
    with pytest.raises(InputError, match="pred_masks: masks are 10x20"):
        metrics.match_prf(np.zeros((1, 10, 20), bool), np.zeros((1, 20, 20), bool))
    with pytest.raises(InputError, match=r"gt_masks: expected an \(N, H, W\) mask stack"):
        metrics.match_prf(np.zeros((1, 20, 20), bool), np.zeros((20, 20), bool))
