"""Each bad input a converter meets, with --on-error fail (one line, exit 2, no manifest) and skip (recorded)."""
import json
from pathlib import Path

import numpy as np
import pytest
from convert_fixtures import corrupt_png, edit_json, run_cli, truncate, write_bop, write_osd, write_png, write_uoais_sim
from pycocotools import mask as mask_utils


def _rle_size(coco):
    coco["annotations"][5]["visible_mask"]["size"] = [49, 64]


def _undecodable_rle(coco):
    coco["annotations"][2]["segmentation"]["counts"] += "zz"


def _short_rle(coco):
    """Valid counts of a 48 x 63 mask under the image's size [48, 64]: pycocotools would decode it."""
    coco["annotations"][1]["visible_mask"]["counts"] = mask_utils.encode(
        np.asfortranarray(np.ones((48, 63), np.uint8)))["counts"].decode()


def _absent_instance(root):
    write_png(root / "amodal_annotation/learn1_9.png", np.ones((48, 64), np.uint8))


CASES = {
    # name: (source format, fault applied to the fixture root, skipped source, words of the message)
    "missing file": ("uoais-sim", lambda r: (r / "train/bin/depth/1.png").unlink(),
                     "train/bin/color/1.png", "train/bin/depth/1.png: missing file"),
    "corrupt PNG": ("uoais-sim", lambda r: corrupt_png(r / "train/tabletop/color/0.png"),
                    "train/tabletop/color/0.png", "color/0.png: corrupt PNG (CRC mismatch in chunk b'IDAT'"),
    "truncated PNG": ("osd-amodal", lambda r: truncate(r / "amodal_annotation/test3_2.png"),
                      "image_color/test3.png", "amodal_annotation/test3_2.png: truncated PNG"),
    "truncated JSON": ("uoais-sim", lambda r: truncate(r / "annotations/coco_anns_uoais_sim_val.json", 0.7),
                       "annotations/coco_anns_uoais_sim_val.json", "coco_anns_uoais_sim_val.json: truncated JSON"),
    "truncated scene JSON": ("bop", lambda r: truncate(r / "test/000002/scene_gt.json", 0.6),
                             "test/000002/rgb/000000.png", "000002/scene_gt.json: truncated JSON"),
    "RLE size mismatch": ("uoais-sim", lambda r: edit_json(r / "annotations/coco_anns_uoais_sim_train.json", _rle_size),
                          "train/tabletop/color/0.png",
                          "annotation 6 visible_mask: RLE size [49, 64] differs from the image size [48, 64]"),
    "undecodable RLE": ("uoais-sim", lambda r: edit_json(r / "annotations/coco_anns_uoais_sim_train.json",
                                                         _undecodable_rle),
                        "train/bin/color/0.png", "annotation 3 segmentation: undecodable RLE"),
    "RLE runs short of the image": ("uoais-sim", lambda r: edit_json(r / "annotations/coco_anns_uoais_sim_train.json",
                                                                      _short_rle),
                                    "train/bin/color/0.png",
                                    "annotation 2 visible_mask: RLE runs cover 3024 pixels, the image has 3072"),
    "depth of wrong size": ("osd-amodal", lambda r: write_png(r / "disparity/learn0.png", np.ones((24, 32), np.uint16)),
                            "image_color/learn0.png", "disparity/learn0.png: depth image is 32x24, expected 64x48"),
    "depth of wrong dtype": ("uoais-sim", lambda r: write_png(r / "val/bin/depth/0.png", np.ones((48, 64), np.uint8)),
                             "val/bin/color/0.png", "val/bin/depth/0.png: depth must be a 1-channel uint16 PNG, "
                                                    "got 1-channel uint8"),
    "mask of an absent instance": ("osd-amodal", _absent_instance, "image_color/learn1.png",
                                   "learn1_9.png: names instance 9, absent from the label map"),
    "missing mask_visib": ("bop", lambda r: (r / "test/000001/mask_visib/000002_000001.png").unlink(),
                           "test/000001/rgb/000002.png", "mask_visib/000002_000001.png: missing file"),
}
WRITERS = {"uoais-sim": write_uoais_sim, "osd-amodal": write_osd, "bop": write_bop}
EXTRA = {"bop": ["--split", "test"]}


def broken_source(tmp_path: Path, case: str) -> tuple[str, Path, int]:
    fmt, damage, _, _ = CASES[case]
    root = tmp_path / "src"
    total = len(WRITERS[fmt](root))
    damage(root)
    return fmt, root, total


@pytest.mark.parametrize("case", list(CASES))
def test_fail_stops_with_one_line_and_no_manifest(case, tmp_path, capsys):
    fmt, root, _ = broken_source(tmp_path, case)
    out = tmp_path / "out"
    assert run_cli("convert", fmt, root, "--out", out, *EXTRA.get(fmt, [])) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("amodal: error: ") and CASES[case][3] in err[0]
    assert str(root) in err[0]  # names the file with its full path
    assert not (out / "manifest.json").exists()


@pytest.mark.parametrize("case", list(CASES))
def test_skip_records_the_input_and_keeps_the_rest(case, tmp_path, capsys):
    fmt, root, total = broken_source(tmp_path, case)
    out = tmp_path / "out"
    assert run_cli("convert", fmt, root, "--out", out, "--on-error", "skip", *EXTRA.get(fmt, [])) == 0
    manifest = json.loads((out / "manifest.json").read_text())
    skipped = manifest["skipped"]
    source = CASES[case][2]
    assert source in [s["source"] for s in skipped]
    assert all(CASES[case][3] in s["reason"] for s in skipped)
    if case == "truncated JSON":
        lost = 2  # the whole val split: its images cannot even be listed
    elif case == "truncated scene JSON":
        lost = len(skipped)  # every image of scene 2, each recorded
        assert lost == 2
    else:
        lost = 1
        assert len(skipped) == 1
    assert manifest["stats"]["num_images"] == total - lost
    assert f"skipped {len(skipped)} input" in capsys.readouterr().out
