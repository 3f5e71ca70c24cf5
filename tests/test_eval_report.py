"""amodal.evaluation.evaluate on small generated manifests: the ground truth, a hand-computed baseline,
visible files, any callable as the predictor."""
import json
import re

import numpy as np
import pytest
from eval_fixtures import hand_sample, make_sample, random_sample, rect, stack, write_manifest

import manifests
from amodal.evaluation import BASELINES, Detections, baselines, evaluate, render_markdown, write_detections
from amodal.evaluation.detections import ground_truth
from amodal.evaluation.runner import run_images
from amodal.predictors import resolve
from manifests.errors import InputError

SCENE_KEYS = ("overlap_p", "overlap_r", "overlap_f", "boundary_p", "boundary_r", "boundary_f", "f75", "miou")


def hidden_sample():
    """The hand sample with A entirely hidden (an empty visible mask, like OSD's test62_1)."""
    s = hand_sample()
    visible = s.visible_masks.copy()
    visible[0] = False
    return make_sample(visible, s.amodal_masks, key="hidden", categories=s.categories)


@pytest.fixture(scope="module")
def oracle_manifest(tmp_path_factory):
    # seeds whose instances are either unoccluded or >= 5 % hidden (see test_invisible_quirk)
    return write_manifest(tmp_path_factory.mktemp("oracle"), {
        "train": [random_sample(0), random_sample(1), random_sample(3), hidden_sample()],
        "val": [random_sample(6), random_sample(9)]})


@pytest.fixture(scope="module")
def hand_manifest(tmp_path_factory):
    return write_manifest(tmp_path_factory.mktemp("hand"), {"test": [hand_sample()]})


def all_scores(report):
    """Every score of the report (None where nothing was averaged), flattened."""
    values = [report["instance"]["miou_full"], report["instance"]["miou_occ"]]
    for group in ("by_occlusion", "by_class"):
        values += [v[k] for v in report[group].values() for k in ("miou_full", "miou_occ")]
    values += [report["scene"][part][k] for part in ("amodal", "invisible", "visible") for k in SCENE_KEYS]
    values += [report["scene"]["occlusion"][k] for k in ("p", "r", "f", "acc")]
    return values


@pytest.mark.parametrize("split", [None, "train", "val"])
def test_oracle_scores_100_everywhere(oracle_manifest, split):
    report = evaluate(str(oracle_manifest), BASELINES["gt-amodal"], split=split)
    scores = [v for v in all_scores(report) if v is not None]
    assert len(scores) > 35
    assert scores == pytest.approx([100.0] * len(scores), abs=1e-3)  # IoU_occ has a 1e-6 in its denominator
    n_images = {None: 6, "train": 4, "val": 2}[split]
    assert report["settings"]["images"] == n_images
    n_instances = 5 * n_images - 3 * (split != "val")   # the hidden sample has 2 instances
    assert report["instance"]["instances"] == report["settings"]["instances"] == n_instances
    json.dumps(report, allow_nan=False)


def test_invisible_quirk_slightly_hidden_instance_enters_the_union(tmp_path):
    # seed 2 has an instance 1 % hidden: not occluded in GT nor for the oracle's prediction, but its
    # predicted occlusion still enters the invisible IoU union (as the published code counts it)
    report = evaluate(str(write_manifest(tmp_path, {"t": [random_sample(2)]})), BASELINES["gt-amodal"])
    assert report["scene"]["invisible"]["miou"] < 99.5
    assert report["scene"]["invisible"]["overlap_f"] == pytest.approx(100.0)


def test_visible_baseline_hand_computed(hand_manifest):
    report = evaluate(str(hand_manifest), BASELINES["visible"], split="test")
    # A: 10 of 25 px visible (IoU 0.4, hidden part missed); B: fully visible (IoU 1)
    assert report["instance"] == {"instances": 2, "occluded_instances": 1,
                                  "miou_full": pytest.approx(70.0), "miou_occ": 0.0}
    assert report["by_occlusion"]["0-25"]["miou_full"] == pytest.approx(100.0)
    assert report["by_occlusion"]["0-25"]["miou_occ"] is None
    assert report["by_occlusion"]["50-75"] == {"instances": 1, "occluded_instances": 1,
                                               "miou_full": pytest.approx(40.0), "miou_occ": 0.0}
    assert report["by_occlusion"]["25-50"]["instances"] == 0
    assert report["by_class"]["box"]["miou_full"] == pytest.approx(40.0)
    amodal = report["scene"]["amodal"]
    # pairs (A, A's visible part) F 0.571 and (B, B) F 1: tp 10 + 25 of 35 predicted, 50 GT pixels
    assert amodal["overlap_p"] == pytest.approx(100.0) and amodal["overlap_r"] == pytest.approx(70.0)
    assert amodal["overlap_f"] == pytest.approx(100 * 1.4 / 1.7)
    # boundary rings: A's visible part 14 px (12 matched), A 20 px (12 matched), B 20 px exact
    assert amodal["boundary_p"] == pytest.approx(100 * 32 / 34)
    assert amodal["boundary_r"] == pytest.approx(80.0)
    assert amodal["f75"] == pytest.approx(50.0) and amodal["miou"] == pytest.approx(70.0)
    # nothing predicted hidden while A is: P 1, R 0; the classification gets B right only
    invisible = report["scene"]["invisible"]
    assert [invisible[k] for k in SCENE_KEYS] == [100.0, 0.0, 0.0, 100.0, 0.0, 0.0, 0.0, 0.0]
    occ = report["scene"]["occlusion"]
    assert [occ[k] for k in ("p", "r", "f", "acc", "correct", "assigned")] == \
        [50.0, 50.0, 50.0, 50.0, 1, 2]
    assert all(v == pytest.approx(100.0) for v in report["scene"]["visible"].values())


def permuted(sample, seed):
    """The sample with its instances in another order."""
    order = np.random.default_rng(seed).permutation(len(sample))
    return manifests.Sample(rgb=sample.rgb, depth=sample.depth, visible_masks=sample.visible_masks[order],
                            amodal_masks=sample.amodal_masks[order], instance_ids=sample.instance_ids[order],
                            categories=[sample.categories[k] for k in order], key=sample.key)


@pytest.mark.parametrize("method", ["visible", "convex-hull"])
def test_instance_order_changes_no_number(tmp_path, method):
    samples = [random_sample(seed) for seed in (0, 1, 2, 3)] + [hand_sample()]
    reports = [evaluate(str(write_manifest(tmp_path / name, {"t": group})), BASELINES[method])
               for name, group in (("a", samples), ("b", [permuted(s, k) for k, s in enumerate(samples)]))]
    for report in reports:
        del report["settings"]["manifest"], report["settings"]["manifest_sha256"], report["settings"]["code"]
    first, second = (dict(leaves(r)) for r in reports)
    assert first.keys() == second.keys()
    assert all(first[k] == (second[k] if not isinstance(second[k], float) else pytest.approx(second[k]))
               for k in first)


def leaves(tree, prefix=""):
    """(path, value) of every leaf of a nested dict."""
    for key, value in tree.items():
        if isinstance(value, dict):
            yield from leaves(value, f"{prefix}{key}/")
        else:
            yield f"{prefix}{key}", value


def test_convex_hull_completes_a_concave_visible_part(tmp_path):
    amodal = stack(rect((20, 20), (2, 12), (2, 12)))
    visible = amodal & ~rect((20, 20), (2, 9), (5, 12))        # an L: 11x3 column + 3x8 foot
    path = write_manifest(tmp_path, {"t": [make_sample(visible, amodal, key="l")]})
    hull = evaluate(str(path), BASELINES["convex-hull"])["instance"]["miou_full"]
    vis = evaluate(str(path), BASELINES["visible"])["instance"]["miou_full"]
    filled = baselines.convex_hull(None, visible)
    assert filled.sum() > visible.sum() and not (filled & ~amodal).any()
    assert hull == pytest.approx(100 * filled.sum() / amodal.sum())
    assert vis == pytest.approx(100 * visible.sum() / amodal.sum()) and hull > vis


def test_visible_file_feeds_the_method(tmp_path, hand_manifest):
    s = hand_sample()
    path = tmp_path / "det.npz"
    write_detections(path, {"hand": Detections(s.visible_masks[1:], ["can"], np.ones(1), s.instance_ids[1:])})
    report = evaluate(str(hand_manifest), BASELINES["visible"], visible=str(path))  # B only
    st = report["settings"]
    assert report["detections"] == {"detected": 1, "matched": 1, "missed": 1, "false": 0}
    assert st["visible"] == str(path)
    assert len(st["visible_sha256"]) == 64
    assert report["instance"]["miou_full"] == pytest.approx(50.0)   # A was fed nothing
    assert report["instance"]["occluded_instances"] == 1
    amodal = report["scene"]["amodal"]
    assert amodal["overlap_p"] == pytest.approx(100.0) and amodal["overlap_r"] == pytest.approx(50.0)
    assert amodal["f75"] == pytest.approx(50.0)
    assert report["scene"]["visible"]["overlap_r"] == pytest.approx(100 * 25 / 35)


@pytest.mark.parametrize("arrays,message", [
    ({"hand/masks": np.zeros((1, 10, 20), bool), "hand/instance_ids": [20]},
     r"image 'hand': masks have shape \(1, 10, 20\), the image is 20x20"),
    ({"hand/masks": np.zeros((1, 20, 20), bool), "hand/instance_ids": [99]},
     r"image 'hand': instance ids \[99\] are not in the manifest"),
    ({"hand/masks": np.zeros((2, 20, 20), bool), "hand/instance_ids": [10, 10]},
     r"are not 2 unique ids"),
    ({"other/masks": np.zeros((0, 20, 20), bool), "other/instance_ids": np.zeros(0, int)},
     r"image 'hand': no array 'hand/masks'"),
    ({"hand/masks": np.zeros((1, 20, 20), bool)}, r"neither 'hand/instance_ids' nor 'hand/scores'"),
    ({"hand/masks": np.zeros((2, 20, 20), bool), "hand/scores": np.ones(3)},
     r"scores has shape \(3,\), expected \(2,\)"),
    ({"hand/masks": np.zeros((1, 20, 20), bool), "hand/scores": np.ones(1), "hand/class_probs": np.ones((1, 2))},
     r"class_probs without the array 'classes' naming their columns"),
    ({"hand/masks": np.zeros((1, 20, 20), bool), "hand/scores": np.ones(1), "hand/class_probs": np.ones((1, 3)),
      "classes": np.array(["box", "can"])}, r"class_probs has shape \(1, 3\), expected \(1, 2\)"),
    ({"hand/masks": np.zeros((1, 20, 20), bool), "hand/scores": np.ones(1),
      "hand/class_probs": np.array([[1.5, -0.5]]), "classes": np.array(["box", "can"])}, r"values outside 0..1"),
])
def test_bad_visible_file(tmp_path, hand_manifest, arrays, message):
    path = tmp_path / "bad.npz"
    np.savez_compressed(path, **arrays)
    with pytest.raises(InputError, match=message):
        evaluate(str(hand_manifest), BASELINES["visible"], visible=str(path))


def test_bad_inputs_name_what_and_where(tmp_path, hand_manifest):
    with pytest.raises(InputError, match="no split 'nope'"):
        evaluate(str(hand_manifest), BASELINES["gt-amodal"], split="nope")
    with pytest.raises(InputError, match="neither a baseline"):
        resolve("magic")
    garbage = tmp_path / "model.pt"
    garbage.write_bytes(b"not a checkpoint")
    with pytest.raises(InputError, match=f"^{re.escape(str(garbage))}: "):
        resolve(str(garbage))
    with pytest.raises(InputError, match="not a readable .npz"):
        evaluate(str(hand_manifest), BASELINES["visible"], visible=str(garbage))
    single = tmp_path / "masks.npy"
    np.save(single, np.zeros((1, 20, 20), bool))
    with pytest.raises(InputError, match="a single array, not an .npz"):
        evaluate(str(hand_manifest), BASELINES["visible"], visible=str(single))


def test_method_output_of_the_wrong_shape_is_rejected(hand_manifest):
    ds = manifests.load(hand_manifest)
    with pytest.raises(InputError, match=r"image 'hand': the predictor <lambda> returned masks of shape \(1, 20, 20\)"):
        list(run_images(ds, lambda sample, vis: vis[:1], ground_truth))


class RecordedHull:
    """A user's predictor that says how it crops: the report copies its ``record``."""

    record = {"crop_box": "amodal", "device": "cpu"}

    def __call__(self, sample, visible_masks):
        return baselines.convex_hull(sample, visible_masks)


def test_settings_and_markdown(hand_manifest):
    report = evaluate(str(hand_manifest), RecordedHull(), split="test", name="convex-hull")
    st = report["settings"]
    assert {k: st[k] for k in ("split", "method", "visible", "crop_box", "checkpoint", "checkpoint_sha256",
                               "dataset", "images", "instances")} == \
        {"split": "test", "method": "convex-hull", "visible": "gt", "crop_box": "amodal", "checkpoint": None,
         "checkpoint_sha256": None, "dataset": "evaltest", "images": 1, "instances": 2}
    assert len(st["manifest_sha256"]) == 64
    text = render_markdown(report)
    assert "| all | 2 | 1 | 70.00 | 0.00 |" in text
    assert "| amodal | 100.0 | 70.0 | 82.4 | 94.1 | 80.0 | 86.5 | 50.0 | 70.0 |" in text
    assert "| occluded 25-50 % | 0 | 0 | - | - |" in text and "| class can | 1 | 0 | 100.00 | - |" in text
    assert "crop box: amodal" in text
