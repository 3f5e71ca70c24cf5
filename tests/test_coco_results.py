"""``--visible coco:RESULTS.json,gt=GT``: a detector's COCO results JSON, on the images of
``amodal export coco``, as visible masks; evaluation gives the same figures as with the same
masks in a detections ``.npz``."""
import json

import cv2
import numpy as np
import pytest
from eval_fixtures import hand_sample, random_sample, write_manifest
from pycocotools import mask as mask_utils

import manifests
from amodal.cli import main
from amodal.evaluation import Detections, write_detections
from amodal.evaluation.coco_results import CocoResults
from amodal.visible_sources import resolve_visible
from converters.coco_export import export
from manifests.errors import InputError
from manifests.shard import sha256_file


@pytest.fixture(scope="module")
def tree(tmp_path_factory):
    """A dataset (split test: two random images and the hand-made one) and its COCO export."""
    root = tmp_path_factory.mktemp("results")
    manifest = write_manifest(root / "ds", {"test": [random_sample(5), random_sample(6), hand_sample()]})
    export(manifest, root / "out", show_progress=False)
    return manifest, root / "out", root / "out/annotations/instances_test.json"


def gt_json(path):
    return json.loads(path.read_text())


def box_polygon(mask):
    """The polygon along the outer pixel edges of a rectangular mask (pycocotools fills it exactly)."""
    x, y, w, h = mask_utils.toBbox(mask_utils.encode(np.asfortranarray(mask.astype(np.uint8)))).tolist()
    return [[x, y, x + w, y, x + w, y + h, x, y + h]]


def contour_polygons(mask):
    """OpenCV's outer contours of a mask as COCO polygons (through pixel centres, so not exact)."""
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    return [c.reshape(-1).astype(float).tolist() for c in contours if len(c) >= 3]


def runs_rle(mask):
    """Uncompressed COCO RLE (``counts`` a list of run lengths, column-major, zeros first) of a mask."""
    flat = mask.T.reshape(-1)
    edges = np.flatnonzero(flat[1:] != flat[:-1]) + 1
    runs = np.diff(np.r_[0, edges, flat.size]).tolist()
    return {"size": list(mask.shape), "counts": ([0] if flat[0] else []) + runs}


def segmentation_in(form, ann, sample, mask):
    """``mask`` (annotation ``ann`` of ``sample``) as a results segmentation of ``form``: the
    exported RLE, an uncompressed RLE, or polygons (exact boxes for the hand-made rectangles)."""
    if form == "rle":
        return ann["segmentation"]
    if form == "uncompressed":
        return runs_rle(mask)
    return box_polygon(mask) if sample.key == "hand" else contour_polygons(mask)


def results_of(manifest, gt_path, form):
    """The ground truth's visible masks as a COCO results list, segmentations in ``form``."""
    gt = gt_json(gt_path)
    keys = {im["id"]: im["source_key"] for im in gt["images"]}
    ds = manifests.load(manifest)
    results = []
    for ann in gt["annotations"]:
        sample = ds.get(keys[ann["image_id"]])
        mask = sample.visible_masks[list(sample.instance_ids).index(ann["instance_id"])]
        results.append({"image_id": ann["image_id"], "category_id": ann["category_id"], "bbox": ann["bbox"],
                        "segmentation": segmentation_in(form, ann, sample, mask), "score": 1.0})
    ds.close()
    return results


def decoded(result, height, width):
    """pycocotools' own decoding of a result's segmentation."""
    seg = result["segmentation"]
    rle = mask_utils.merge(mask_utils.frPyObjects(seg, height, width)) if isinstance(seg, list) else \
        mask_utils.frPyObjects(seg, height, width) if isinstance(seg["counts"], list) else seg
    return mask_utils.decode(rle).astype(bool)


def sample_of(manifest, key):
    ds = manifests.load(manifest)
    try:
        return ds.get(key)
    finally:
        ds.close()


def write_json(path, obj):
    path.write_text(json.dumps(obj))
    return path


def npz_of(manifest, gt_path, results, path):
    """The same detections as ``results`` in a detections file: pycocotools' decoding of each."""
    gt = gt_json(gt_path)
    images = {im["id"]: im for im in gt["images"]}
    names = {c["id"]: c["name"] for c in gt["categories"]}
    per_key = {}
    for r in results:
        im = images[r["image_id"]]
        mask = decoded(r, im["height"], im["width"])
        per_key.setdefault(im["source_key"], []).append((mask, names[r["category_id"]]))
    ds = manifests.load(manifest)
    found = {}
    for key in ds.keys:
        sample = ds.get(key)
        masks = [m for m, _ in per_key.get(key, [])]
        found[key] = Detections(np.array(masks, bool).reshape(-1, sample.height, sample.width),
                                [c for _, c in per_key.get(key, [])], np.ones(len(masks), np.float32))
    ds.close()
    write_detections(path, found)
    return path


def figures(report_path):
    report = json.loads(report_path.read_text())
    return {k: report[k] for k in ("instance", "scene", "detections", "per_instance")}


@pytest.mark.parametrize("form", ["rle", "uncompressed", "polygon"])
def test_eval_with_coco_results_equals_eval_with_the_npz(tree, tmp_path, form, capsys):
    manifest, _, gt_path = tree
    results = results_of(manifest, gt_path, form)
    coco = write_json(tmp_path / "results.json", results)
    npz = npz_of(manifest, gt_path, results, tmp_path / "same.npz")
    common = ["eval", str(manifest), "--method", "visible"]
    assert main(common + ["--visible", f"coco:{coco},gt={gt_path}", "--out", str(tmp_path / "coco.json")]) == 0
    assert main(common + ["--visible", str(npz), "--out", str(tmp_path / "npz.json")]) == 0
    capsys.readouterr()
    got, want = figures(tmp_path / "coco.json"), figures(tmp_path / "npz.json")
    assert got == want and got["detections"]["detected"] == 12
    if form != "polygon":
        assert got["detections"] == {"detected": 12, "matched": 12, "missed": 0, "false": 0}
    record = json.loads((tmp_path / "coco.json").read_text())["settings"]["visible_source"]
    assert record["coco_gt"] == {str(gt_path): sha256_file(gt_path)} and record["min_score"] == 0.5
    assert record["visible"] == str(coco) and record["visible_sha256"] == sha256_file(coco)


def test_rle_and_box_polygons_decode_to_the_visible_masks(tree, tmp_path):
    manifest, _, gt_path = tree
    ds = manifests.load(manifest)
    for form in ("rle", "uncompressed"):
        source = CocoResults(write_json(tmp_path / f"{form}.json", results_of(manifest, gt_path, form)), gt_path)
        for key in ds.keys:
            sample = ds.get(key)
            found = source(sample)
            assert (found.masks == sample.visible_masks).all() and found.categories == sample.categories
            assert found.instance_ids is None and found.scores.dtype == np.float32
    hand = ds.get("hand")
    polygons = CocoResults(write_json(tmp_path / "poly.json", results_of(manifest, gt_path, "polygon")), gt_path)
    assert (polygons(hand).masks == hand.visible_masks).all()
    ds.close()


def test_scores_sort_and_min_score_drops(tree, tmp_path):
    manifest, out, gt_path = tree
    gt = gt_json(gt_path)
    hand_id = next(im["id"] for im in gt["images"] if im["source_key"] == "hand")
    anns = [a for a in gt["annotations"] if a["image_id"] == hand_id]
    results = [{"image_id": hand_id, "category_id": a["category_id"], "segmentation": a["segmentation"],
                "score": s} for a, s in zip(anns + anns[:1], [0.3, 0.9, 0.7])]
    path = write_json(tmp_path / "scored.json", results)
    hand = hand_sample()
    kept = resolve_visible(f"coco:{path},gt={out}")(hand)
    assert kept.scores.tolist() == pytest.approx([0.9, 0.7]) and kept.categories == ["can", "box"]
    every = resolve_visible(f"coco:{path},gt={gt_path},min-score=0")(hand)
    assert every.scores.tolist() == pytest.approx([0.9, 0.7, 0.3])
    assert (every.masks[0] == hand.visible_masks[1]).all()
    assert CocoResults(path, gt_path)(sample_of(manifest, "img005")).masks.shape == (0, 48, 64)


def broken(tmp_path, gt_path, change):
    gt = gt_json(gt_path)
    ann = gt["annotations"][0]
    result = {"image_id": ann["image_id"], "category_id": ann["category_id"],
              "segmentation": dict(ann["segmentation"]), "score": 0.9}
    change(result)
    return write_json(tmp_path / "bad.json", [result])


def wrong_size(result):
    result["segmentation"]["size"] = [47, 64]


@pytest.mark.parametrize("change, words", [
    (lambda r: r.update(image_id=999), "image_id 999 is not an image of the ground truth"),
    (lambda r: r.update(category_id=42), "category_id 42 is not a category of the ground truth"),
    (lambda r: r.update(score=1.5), "score 1.5 is not a number in 0..1"),
    (lambda r: r.pop("segmentation"), "not a detection with image_id, category_id, segmentation and score"),
])
def test_bad_results_are_named_on_opening(tree, tmp_path, change, words):
    _, _, gt_path = tree
    path = broken(tmp_path, gt_path, change)
    with pytest.raises(InputError, match="result 0") as info:
        CocoResults(path, gt_path)
    assert str(info.value).startswith(f"{path}: ") and words in str(info.value)


def test_a_wrong_size_rle_is_named_when_the_image_is_read(tree, tmp_path):
    manifest, _, gt_path = tree
    path = broken(tmp_path, gt_path, wrong_size)
    source = CocoResults(path, gt_path)
    with pytest.raises(InputError) as info:
        source(sample_of(manifest, "img005"))
    assert str(info.value).startswith(f"{path}: result 0 (image 'img005')")
    assert "RLE size [47, 64] differs from the image size [48, 64]" in str(info.value)


def test_files_that_are_not_json_and_specs_without_gt(tree, tmp_path):
    _, _, gt_path = tree
    text = tmp_path / "results.json"
    text.write_text("[{not json")
    with pytest.raises(InputError, match=f"^{text}: not JSON"):
        CocoResults(text, gt_path)
    write_json(text, {"annotations": []})
    with pytest.raises(InputError, match=f"^{text}: not a COCO results file"):
        CocoResults(text, gt_path)
    with pytest.raises(InputError, match=f"^{text}: not a COCO annotations JSON"):
        CocoResults(gt_path, text)
    with pytest.raises(InputError, match="add ',gt=GT'"):
        resolve_visible(f"coco:{gt_path}")
    with pytest.raises(InputError, match="expected ',gt=GT'"):
        resolve_visible(f"coco:{gt_path},truth={gt_path}")
    with pytest.raises(InputError, match="no such results file"):
        resolve_visible(f"coco:{tmp_path / 'none.json'},gt={gt_path}")
    write_json(text, [])
    with pytest.raises(InputError, match="min_score=2.0: need 0..1"):
        resolve_visible(f"coco:{text},gt={gt_path},min-score=2")


def test_an_image_missing_from_the_ground_truth(tree, tmp_path, capsys):
    manifest, _, gt_path = tree
    gt = gt_json(gt_path)
    gt["images"] = [im for im in gt["images"] if im["source_key"] != "hand"]
    partial = write_json(tmp_path / "partial.json", gt)
    results = write_json(tmp_path / "none.json", [])
    with pytest.raises(InputError, match=f"^{partial}: no image 'hand'"):
        CocoResults(results, partial)(hand_sample())
    assert main(["eval", str(manifest), "--method", "visible",
                 "--visible", f"coco:{results},gt={partial}"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no image 'hand'" in err[0]
