"""Evaluation fed detections instead of ground-truth visible masks: Hungarian matching on visible
IoU, a missed instance scores IoU 0, a false detection lowers the per-image precision, and the
fed masks' own quality is reported."""
import numpy as np
import pytest
from eval_fixtures import hand_sample, random_sample, rect, write_manifest

from amodal.evaluation import BASELINES, Detections, evaluate, write_detections
from amodal.evaluation.detections import DetectionsFile, detected_sample, ground_truth, match


def detections(masks, categories=None, scores=None):
    masks = np.asarray(masks, dtype=bool)
    return Detections(masks, categories or ["object"] * len(masks),
                      np.ones(len(masks), np.float32) if scores is None else np.asarray(scores, np.float32))


@pytest.fixture(scope="module")
def hand_manifest(tmp_path_factory):
    return write_manifest(tmp_path_factory.mktemp("hand"), {"test": [hand_sample()]})


def test_hungarian_match_ignores_order_and_zero_overlap():
    s = hand_sample()
    stray = rect((20, 20), (15, 18), (15, 18))
    det = detections([stray, s.visible_masks[1], s.visible_masks[0]])
    assert match(det, s).tolist() == [-1, 1, 0]
    assert match(ground_truth(s), s).tolist() == [0, 1]
    assert match(detections(np.zeros((0, 20, 20))), s).tolist() == []


def test_ground_truth_detections_give_the_ground_truth_report(hand_manifest, tmp_path):
    s = hand_sample()
    path = tmp_path / "same.npz"
    write_detections(path, {"hand": detections(s.visible_masks[::-1], ["can", "box"])})
    gt = evaluate(str(hand_manifest), BASELINES["gt-amodal"])
    found = evaluate(str(hand_manifest), BASELINES["gt-amodal"], visible=str(path))
    assert found["instance"] == gt["instance"] and found["scene"] == gt["scene"]
    assert found["detections"] == {"detected": 2, "matched": 2, "missed": 0, "false": 0}
    assert found["scene"]["amodal"]["f75"] == pytest.approx(100.0)
    assert found["settings"]["invisible_gt"] == "amodal minus visible"


def test_missed_instance_scores_zero(hand_manifest):
    s = hand_sample()
    only_b = detections(s.visible_masks[1:])
    report = evaluate(str(hand_manifest), BASELINES["gt-amodal"], visible=lambda sample: only_b,
                      visible_name="only-b")
    rows = {r["instance_id"]: r for r in report["per_instance"]}
    assert rows[10]["iou_full"] == pytest.approx(0.0, abs=1e-6) and rows[10]["iou_occ"] == 0.0
    assert rows[20]["iou_full"] == pytest.approx(100.0)
    assert report["instance"]["miou_full"] == pytest.approx(50.0)
    assert report["detections"]["missed"] == 1 and report["settings"]["visible"] == "only-b"


def test_false_detection_lowers_overlap_precision(hand_manifest):
    s = hand_sample()
    stray = rect((20, 20), (14, 18), (14, 18))
    clean = evaluate(str(hand_manifest), BASELINES["visible"], visible=lambda sample: detections(s.visible_masks))
    noisy = evaluate(str(hand_manifest), BASELINES["visible"],
                     visible=lambda sample: detections(np.concatenate([s.visible_masks, stray[None]])))
    assert noisy["detections"] == {"detected": 3, "matched": 2, "missed": 0, "false": 1}
    for part in ("visible", "amodal"):
        assert noisy["scene"][part]["overlap_p"] < clean["scene"][part]["overlap_p"]
        assert noisy["scene"][part]["overlap_r"] == pytest.approx(clean["scene"][part]["overlap_r"])
    assert noisy["scene"]["visible"]["overlap_p"] == pytest.approx(100 * 35 / (35 + 25))
    assert noisy["instance"] == clean["instance"]   # per instance, a false detection is not scored


def test_detected_sample_feeds_the_matched_ground_truth():
    s = random_sample(3)
    keep = [3, 0]
    stray = np.zeros_like(s.visible_masks[0])
    stray[:4, :4] = True
    det = detections(np.concatenate([s.visible_masks[keep], stray[None]]), ["a", "b", "c"])
    view = detected_sample(s, det, match(det, s))
    assert view.instance_ids.tolist()[:2] == s.instance_ids[keep].tolist()
    assert view.instance_ids[2] > s.instance_ids.max() and not view.amodal_masks[2].any()
    assert (view.amodal_masks[:2] == s.amodal_masks[keep]).all() and view.categories == ["a", "b", "c"]
    assert detected_sample(s, ground_truth(s), match(ground_truth(s), s)) is s


def test_segmenter_style_file_round_trips(tmp_path):
    s = hand_sample()
    path = tmp_path / "seg.npz"
    write_detections(path, {"hand": detections(s.visible_masks, ["box", "can"], [0.9, 0.6])})
    file = DetectionsFile(path)
    got = file(s)
    file.close()
    assert got.instance_ids is None and got.categories == ["box", "can"]
    assert got.scores.tolist() == pytest.approx([0.9, 0.6]) and (got.masks == s.visible_masks).all()


def test_class_probabilities_round_trip_with_their_class_names(tmp_path):
    s = hand_sample()
    probs = np.array([[0.7, 0.2, 0.1], [0.1, 0.3, 0.6]], np.float32)
    found = Detections(s.visible_masks, ["box", "mug"], np.array([0.9, 0.6], np.float32),
                       class_probs=probs, classes=["box", "can", "mug"])
    path = tmp_path / "probs.npz"
    nothing = found.take(np.zeros(2, bool))
    write_detections(path, {"hand": found, "empty": nothing})
    got = DetectionsFile(path)(s)
    with np.load(path) as arrays:
        assert arrays["empty/class_probs"].shape == (0, 3)
    assert got.classes == ["box", "can", "mug"] and got.class_probs.tolist() == probs.tolist()
    assert got.take([1]).class_probs.tolist() == [probs[1].tolist()] and got.take([1]).classes == got.classes
    write_detections(path, {"hand": detections(s.visible_masks, ["box", "can"])})
    plain = DetectionsFile(path)(s)
    assert plain.class_probs is None and plain.classes is None
