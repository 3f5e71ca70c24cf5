"""`amodal convert uoais-sim` over a fixture built to FORMATS.md: masks, depth, quirks, checks."""
import json

import h5py
import numpy as np
import pytest
from convert_fixtures import converted, edit_json, matching_samples, run_cli, samples, write_uoais_sim

from manifests.validate import validate


@pytest.fixture(scope="module")
def uoais(tmp_path_factory):
    return converted(tmp_path_factory.mktemp("uoais"), "uoais-sim", write_uoais_sim)


def test_masks_rgb_and_depth_equal_the_source(uoais):
    _, truth, out = uoais
    for key, s in matching_samples(truth, out).items():
        assert s.K is None and s.categories == ["object"] * len(truth[key].amodal)


def test_depth_is_stored_losslessly_as_uint16(uoais):
    _, truth, out = uoais
    with h5py.File(next((out / "shards").glob("*.h5"))) as f:
        depth = f["images/train_bin_0/depth"]
        assert depth.dtype == np.uint16 and depth.attrs["scale"] == 1e-4
        assert np.array_equal(depth[()], truth["train_bin_0"].counts)


def test_splits_keys_meta_and_deduplicated_images(uoais):
    root, _, out = uoais
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["splits"] == {"train": ["train_bin_0", "train_tabletop_0", "train_bin_1"],
                                  "val": ["val_bin_0", "val_tabletop_0"]}
    coco = json.loads((root / "annotations/coco_anns_uoais_sim_train.json").read_text())
    assert len(coco["images"]) == len(coco["annotations"]) == 12  # one images entry per annotation
    assert manifest["stats"]["num_images"] == 5
    s = samples(out)["train_tabletop_0"]
    assert s.meta["source"] == "train/tabletop/color/0.png"
    assert s.meta["scene_type"] == "tabletop" and s.meta["image_id"] == 1
    assert s.meta["annotation_ids"] == [5, 6, 7, 8]
    assert manifest["producer"]["config"]["depth_scale"] == 1e-4
    assert validate(out, show_progress=False) == []


def test_given_boxes_and_rates_are_kept_and_agree(uoais):
    root, truth, out = uoais
    coco = json.loads((root / "annotations/coco_anns_uoais_sim_train.json").read_text())
    s = samples(out)["train_bin_0"]
    anns = [a for a in coco["annotations"] if a["image_id"] == 0]
    assert s.amodal_boxes.tolist() == [a["bbox"] for a in anns]
    assert s.visible_boxes.tolist() == [a["visible_bbox"] for a in anns]
    assert s.occluded_rate.tolist() == [a["occluded_rate"] for a in anns]
    assert s.occluded.tolist() == [a["occluded_rate"] >= 0.05 for a in anns]
    # the fixture's first image hides its first instance completely
    assert s.visible_areas[0] == 0 and s.occluded_rate[0] == 1.0
    counters = json.loads((out / "manifest.json").read_text())["stats"]["counters"]
    assert counters == {"amodal_bbox_disagreements": 0, "visible_bbox_disagreements": 0,
                        "area_disagreements": 0, "occluded_rate_disagreements": 0}


def test_disagreements_are_counted_not_fixed(tmp_path):
    root = tmp_path / "UOAIS-Sim"
    write_uoais_sim(root, {"train": 2})

    def damage(coco):
        coco["annotations"][1]["bbox"][2] += 1            # BlenderProc-style +1 width
        coco["annotations"][2]["occluded_rate"] = 0.5
        coco["annotations"][2]["area"] += 3
    edit_json(root / "annotations/coco_anns_uoais_sim_train.json", damage)
    assert run_cli("convert", "uoais-sim", root, "--out", tmp_path / "out") == 0
    manifest = json.loads((tmp_path / "out/manifest.json").read_text())
    assert manifest["stats"]["counters"] == {"amodal_bbox_disagreements": 1, "visible_bbox_disagreements": 0,
                                             "area_disagreements": 1, "occluded_rate_disagreements": 1}
    s = samples(tmp_path / "out")["train_bin_0"]
    assert s.meta["disagreements"] == {"amodal_bbox": [2], "area": [3], "occluded_rate": [3]}
    assert s.occluded_rate[2] == 0.5  # kept as given
    assert s.amodal_areas[2] == s.amodal_masks[2].sum()  # areas are always the mask pixel counts


def test_split_limit_and_depth_scale_options(tmp_path, capsys):
    root = tmp_path / "UOAIS-Sim"
    truth = write_uoais_sim(root)
    out = tmp_path / "out"
    assert run_cli("convert", "uoais-sim", root, "--out", out, "--split", "val", "--limit", "1",
                   "--depth-scale", "1e-3") == 0
    assert "1 images (val 1)" in capsys.readouterr().out
    s = samples(out)
    assert list(s) == ["val_bin_0"]
    expected = (truth["val_bin_0"].counts.astype(np.float64) * 1e-3).astype(np.float32)
    assert np.array_equal(s["val_bin_0"].depth, expected)


def test_unknown_split_and_wrong_root_are_one_line_errors(tmp_path, capsys):
    root = tmp_path / "UOAIS-Sim"
    write_uoais_sim(root, {"train": 1})
    assert run_cli("convert", "uoais-sim", root, "--out", tmp_path / "o1", "--split", "test") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "coco_anns_uoais_sim_test.json: missing file" in err[0]
    assert run_cli("convert", "uoais-sim", tmp_path, "--out", tmp_path / "o2") == 2
    assert "no coco_anns_uoais_sim_<split>.json" in capsys.readouterr().err
