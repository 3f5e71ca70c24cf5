"""`amodal convert bop` over a BOP-layout fixture (scene_camera / scene_gt / scene_gt_info JSON)."""
import json

import pytest
from convert_fixtures import converted, edit_json, matching_samples, run_cli, samples, write_bop

from manifests.validate import validate


@pytest.fixture(scope="module")
def bop(tmp_path_factory):
    return converted(tmp_path_factory.mktemp("bop"), "bop", write_bop, "--split", "test")


def test_masks_rgb_depth_and_K(bop):
    _, truth, out = bop  # amodal = mask/, visible = mask_visib/, depth = value * depth_scale mm
    for key, s in matching_samples(truth, out).items():
        assert s.K.tolist() == [[500, 0, 32], [0, 500, 24], [0, 0, 1]]
        assert s.categories == [f"obj_{i:06d}" for i in truth[key].ids]
        assert s.instance_ids.tolist() == [1, 2, 3]


def test_poses_ids_and_provenance(bop):
    root, truth, out = bop
    gt = json.loads((root / "test/000002/scene_gt.json").read_text())["2"]
    s = samples(out)["test_000002_000002"]
    assert s.meta["source"] == "test/000002/rgb/000002.png"
    assert (s.meta["scene_id"], s.meta["im_id"]) == (2, 2)
    assert s.meta["obj_ids"] == [o["obj_id"] for o in gt]
    assert s.meta["cam_R_m2c"] == [o["cam_R_m2c"] for o in gt]
    assert s.meta["cam_t_m2c"] == [o["cam_t_m2c"] for o in gt]
    assert s.meta["cam_t_w2c"] == [0.0, 0.0, 0.0]
    manifest = json.loads((out / "manifest.json").read_text())
    config = manifest["producer"]["config"]
    assert config["mask_visib_tolerance_mm"] == 15 and "15 mm" in config["mask_visib_note"]
    assert manifest["splits"] == {"test": sorted(truth)}
    assert manifest["stats"]["counters"] == {"px_count_all_disagreements": 0, "px_count_visib_disagreements": 0,
                                             "bbox_visib_disagreements": 0}
    assert validate(out, show_progress=False) == []


def test_unseen_object_is_kept(bop):
    _, _, out = bop
    s = samples(out)["test_000001_000000"]  # the fixture hides object 0 of image 0 completely
    assert not s.visible_masks[0].any() and s.amodal_masks[0].any() and s.occluded[0]


def test_scenes_option_and_gt_info_disagreements(tmp_path):
    root = tmp_path / "bop"
    write_bop(root)
    edit_json(root / "test/000002/scene_gt_info.json", lambda t: t["0"][1].update(px_count_visib=1))
    assert run_cli("convert", "bop", root, "--split", "test", "--scenes", "2", "--out", tmp_path / "o") == 0
    manifest = json.loads((tmp_path / "o/manifest.json").read_text())
    assert manifest["splits"]["test"] == ["test_000002_000000", "test_000002_000002"]
    assert manifest["stats"]["counters"]["px_count_visib_disagreements"] == 1
    assert run_cli("convert", "bop", root, "--split", "test", "--scenes", "7", "--out", tmp_path / "o7") == 2
