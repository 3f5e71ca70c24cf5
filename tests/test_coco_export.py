"""``amodal export coco``: standard COCO instance JSON that pycocotools reads and scores, with the
amodal masks alongside, and a colour PNG per image."""
import contextlib
import io
import json

import cv2
import numpy as np
import pytest
from eval_fixtures import hand_sample, make_sample, random_sample, rect, stack, write_manifest
from pycocotools import mask as mask_utils
from pycocotools.coco import COCO
from pycocotools.cocoeval import COCOeval

import manifests
from amodal.cli import main
from converters.coco_export import export


def hidden_sample():
    """20x20: a small box entirely behind a larger one, so its visible mask is empty."""
    small, large = rect((20, 20), (6, 8), (6, 8)), rect((20, 20), (4, 12), (4, 12))
    return make_sample(stack(np.zeros((20, 20), bool), large), stack(small, large), key="hidden",
                       categories=["box", "tray"], seed=7)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    root = tmp_path_factory.mktemp("coco")
    splits = {"test": [random_sample(1), random_sample(2), hidden_sample()], "train": [hand_sample()]}
    manifest = write_manifest(root / "ds", splits)
    done = export(manifest, root / "out", show_progress=False)
    return manifest, root / "out", done


def load_json(path):
    return json.loads(path.read_text())


def quiet_coco(path):
    with contextlib.redirect_stdout(io.StringIO()):
        return COCO(str(path))


def test_tree_has_one_json_per_split_and_one_png_per_image(exported):
    manifest, out, done = exported
    assert done.images == {"test": 3, "train": 1} and done.instances == 5 + 5 + 2 + 2
    assert sorted(p.name for p in (out / "annotations").iterdir()) == ["instances_test.json", "instances_train.json"]
    ds = manifests.load(manifest)
    ids = []
    for split in ("test", "train"):
        coco = load_json(out / f"annotations/instances_{split}.json")
        assert [im["source_key"] for im in coco["images"]] == ds.manifest["splits"][split]
        for im in coco["images"]:
            sample = ds.get(im["source_key"])
            png = cv2.imread(str(out / "images" / split / im["file_name"]), cv2.IMREAD_UNCHANGED)
            assert (png[:, :, ::-1] == sample.rgb).all()
            assert (im["width"], im["height"]) == (sample.width, sample.height)
            ids.append(im["id"])
    ds.close()
    assert sorted(ids) == [1, 2, 3, 4]
    assert not [p for p in out.rglob("*") if ".tmp-" in p.name]


def test_categories_are_the_dataset_classes_in_every_split_file(exported):
    _, out, done = exported
    tables = [load_json(p)["categories"] for p in sorted((out / "annotations").iterdir())]
    assert tables[0] == tables[1]
    assert [(c["id"], c["name"]) for c in tables[0]] == [(1, "box"), (2, "can"), (3, "mug"), (4, "tray")]
    assert done.categories == ["box", "can", "mug", "tray"]


def test_annotations_hold_visible_amodal_and_occluded_masks(exported):
    manifest, out, _ = exported
    ds = manifests.load(manifest)
    coco = quiet_coco(out / "annotations/instances_test.json")
    names = {c["id"]: c["name"] for c in coco.loadCats(coco.getCatIds())}
    seen = 0
    for image_id, image in coco.imgs.items():
        sample = ds.get(image["source_key"])
        anns = coco.imgToAnns[image_id]
        assert [a["instance_id"] for a in anns] == sample.instance_ids.tolist()
        for k, ann in enumerate(anns):
            visible = mask_utils.decode(ann["segmentation"]).astype(bool)
            amodal = mask_utils.decode(ann["amodal_segmentation"]).astype(bool)
            occluded = mask_utils.decode(ann["occluded_mask"]).astype(bool)
            assert isinstance(ann["segmentation"]["counts"], str)
            assert (visible == sample.visible_masks[k]).all() and (amodal == sample.amodal_masks[k]).all()
            assert (occluded == (sample.amodal_masks[k] & ~sample.visible_masks[k])).all()
            assert ann["bbox"] == mask_utils.toBbox(ann["segmentation"]).tolist()
            assert ann["amodal_bbox"] == mask_utils.toBbox(ann["amodal_segmentation"]).tolist()
            assert ann["area"] == sample.visible_areas[k] and ann["amodal_area"] == sample.amodal_areas[k]
            assert ann["occluded_rate"] == pytest.approx(sample.occluded_rate[k])
            assert names[ann["category_id"]] == sample.categories[k]
            seen += 1
    ds.close()
    assert seen == len(coco.anns) == 12 and sorted(coco.anns) == list(range(1, 13))


def test_a_fully_hidden_instance_is_kept_as_crowd(exported):
    _, out, _ = exported
    coco = load_json(out / "annotations/instances_test.json")
    key_of = {im["id"]: im["source_key"] for im in coco["images"]}
    hidden = [a for a in coco["annotations"] if key_of[a["image_id"]] == "hidden"]
    assert [(a["iscrowd"], a.get("ignore", 0), a["area"]) for a in hidden] == [(1, 1, 0), (0, 0, 81)]
    assert hidden[0]["bbox"] == [0.0, 0.0, 0.0, 0.0] and hidden[0]["amodal_area"] == 9
    assert hidden[0]["occluded_rate"] == 1.0
    assert sum(a["iscrowd"] for a in coco["annotations"]) == 1


@pytest.mark.parametrize("iou_type", ["segm", "bbox"])
def test_cocoeval_scores_the_ground_truth_as_detections_ap_1(exported, iou_type):
    _, out, _ = exported
    gt = quiet_coco(out / "annotations/instances_test.json")
    results = [{"image_id": a["image_id"], "category_id": a["category_id"], "segmentation": a["segmentation"],
                "bbox": a["bbox"], "score": 1.0} for a in gt.dataset["annotations"] if not a["iscrowd"]]
    with contextlib.redirect_stdout(io.StringIO()):
        scored = COCOeval(gt, gt.loadRes(results), iou_type)
        scored.evaluate()
        scored.accumulate()
        scored.summarize()
    assert scored.stats[0] == 1.0 and scored.stats[1] == 1.0


def test_a_dataset_without_splits_or_instances(tmp_path):
    empty = make_sample(np.zeros((0, 48, 64), bool), np.zeros((0, 48, 64), bool), key="bare")
    manifest = write_manifest(tmp_path / "ds", {None: [empty]})
    done = export(manifest, tmp_path / "out", show_progress=False)
    coco = load_json(tmp_path / "out/annotations/instances_all.json")
    assert done.images == {"all": 1} and coco["annotations"] == []
    assert coco["categories"] == [{"id": 1, "name": "object", "supercategory": "object"}]
    assert (tmp_path / "out/images/all/bare.png").is_file()


def test_images_in_no_split_go_to_unsplit(tmp_path):
    manifest = write_manifest(tmp_path / "ds", {"val": [random_sample(4)], None: [hand_sample()]})
    done = export(manifest, tmp_path / "out", show_progress=False)
    assert done.images == {"val": 1, "unsplit": 1}
    assert load_json(tmp_path / "out/annotations/instances_unsplit.json")["images"][0]["id"] == 2


def test_command_line_writes_the_tree_and_reports_bad_input(exported, tmp_path, capsys):
    manifest, _, _ = exported
    assert main(["export", "coco", str(manifest), "--out", str(tmp_path / "cli")]) == 0
    assert capsys.readouterr().out.strip() == (f"wrote {tmp_path / 'cli'}: 4 images (test 3, train 1), "
                                               f"14 instances, 4 categories")
    assert (tmp_path / "cli/annotations/instances_train.json").is_file()
    assert main(["export", "coco", str(tmp_path / "nothing"), "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("amodal: error:") and "nothing" in err[0]


def test_help_explains_every_option(capsys):
    with pytest.raises(SystemExit):
        main(["export", "coco", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "DATASET manifest.json of the dataset, or the folder that holds it" in text
    assert "--out DIR output folder" in text
