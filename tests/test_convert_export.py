"""`amodal export uoais-coco` and back through `convert uoais-sim`: bit-identical masks, quantised depth."""
import json

import numpy as np
import pytest
from convert_fixtures import run_cli, samples, write_osd, write_uoais_sim

import manifests


def roundtrip(tmp_path, source_out, *scale):
    """Export ``source_out``, convert the export back; returns (export dir, converted-back samples)."""
    export, back = tmp_path / "export", tmp_path / "back"
    assert run_cli("export", "uoais-coco", source_out, "--out", export, *scale) == 0
    assert run_cli("convert", "uoais-sim", export, "--out", back, *scale) == 0
    return export, samples(back)


@pytest.fixture(scope="module")
def uoais(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("uoais-rt")
    write_uoais_sim(tmp / "src")
    assert run_cli("convert", "uoais-sim", tmp / "src", "--out", tmp / "first") == 0
    export, back = roundtrip(tmp, tmp / "first")
    return samples(tmp / "first"), export, back


def source_keys(export):
    """``(split, image id) -> manifest key`` recorded by the export."""
    keys = {}
    for path in (export / "annotations").glob("coco_anns_uoais_sim_*.json"):
        split = path.stem.rsplit("_", 1)[1]
        keys.update({(split, im["id"]): im["source_key"] for im in json.loads(path.read_text())["images"]})
    return keys


def test_uoais_sim_roundtrip_is_bit_identical(uoais):
    first, export, back = uoais
    keys = source_keys(export)
    assert len(back) == len(first) == len(keys)
    for s in back.values():
        orig = first[keys[(s.meta["source"].split("/")[0], s.meta["image_id"])]]
        assert np.array_equal(s.rgb, orig.rgb)
        assert np.array_equal(s.amodal_masks, orig.amodal_masks)
        assert np.array_equal(s.visible_masks, orig.visible_masks)
        assert np.array_equal(s.depth, orig.depth)  # uint16 at 1e-4 m both ways: exact
        assert np.array_equal(s.amodal_boxes, orig.amodal_boxes)
        assert np.array_equal(s.visible_boxes, orig.visible_boxes)
        assert np.array_equal(s.occluded_rate, orig.occluded_rate)
        assert s.meta["scene_type"] == orig.meta["scene_type"]
        assert not any(s.meta["counters"].values())


def test_export_has_the_uoais_sim_layout_and_quirks(uoais):
    first, export, _ = uoais
    coco = json.loads((export / "annotations/coco_anns_uoais_sim_train.json").read_text())
    assert coco["categories"] == [{"id": 1, "name": "object", "supercategory": "object"}]
    anns = coco["annotations"]
    assert [a["id"] for a in anns] == list(range(1, len(anns) + 1))
    assert [im["id"] for im in coco["images"]] == [a["image_id"] for a in anns]  # one entry per annotation
    assert coco["images"][0]["id"] == 0 and coco["images"][0]["file_name"] == "bin/color/0.png"
    assert (export / "train/bin/depth/0.png").exists() and (export / "val/tabletop/color/1.png").exists()
    assert {"segmentation", "visible_mask", "occluded_mask", "occluded_rate", "bbox", "visible_bbox",
            "area", "iscrowd"} <= set(anns[0])


def test_osd_roundtrip_keeps_masks_and_quantises_depth(tmp_path):
    write_osd(tmp_path / "osd")
    assert run_cli("convert", "osd-amodal", tmp_path / "osd", "--out", tmp_path / "first") == 0
    first = samples(tmp_path / "first")
    export, back = roundtrip(tmp_path, tmp_path / "first", "--depth-scale", "4e-4")
    assert sorted(s.meta["source"] for s in back.values()) == [
        "test/scene/color/0.png", "test/scene/color/1.png", "train/scene/color/0.png", "train/scene/color/1.png"]
    keys = source_keys(export)
    assert sorted(keys.values()) == sorted(first)
    for s in back.values():
        orig = first[keys[(s.meta["source"].split("/")[0], s.meta["image_id"])]]
        assert np.array_equal(s.rgb, orig.rgb)
        assert np.array_equal(s.amodal_masks, orig.amodal_masks)
        assert np.array_equal(s.visible_masks, orig.visible_masks)
        error = np.abs(s.depth.astype(np.float64) - orig.depth)
        assert error.max() <= 2e-4 + 1e-7 and error.max() > 0  # half a 0.4 mm count, and not exact
        assert np.array_equal(s.depth == 0, orig.depth == 0)


def test_depth_beyond_uint16_is_refused(tmp_path, capsys):
    rgb = np.zeros((8, 8, 3), np.uint8)
    depth = np.full((8, 8), 7.0, np.float32)
    with manifests.Writer(tmp_path / "far", name="far") as w:
        w.add(manifests.Sample(rgb=rgb, depth=depth, visible_masks=[], amodal_masks=[], key="far0"), split="train")
    assert run_cli("export", "uoais-coco", tmp_path / "far", "--out", tmp_path / "x") == 2
    assert "image far0: depth 7 m does not fit uint16" in capsys.readouterr().err
    assert run_cli("export", "uoais-coco", tmp_path / "far", "--out", tmp_path / "y", "--depth-scale", "2e-4") == 0
    coco = json.loads((tmp_path / "y/annotations/coco_anns_uoais_sim_train.json").read_text())
    assert coco["images"] == [{"id": 0, "file_name": "scene/color/0.png", "depth_file_name": "scene/depth/0.png",
                               "width": 8, "height": 8, "source_key": "far0"}]  # image without instances
