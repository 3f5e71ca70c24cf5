"""`amodal convert osd-amodal` over a fixture built to FORMATS.md, and the readers on real OSD frames."""
import json
from pathlib import Path

import numpy as np
import pytest
from convert_fixtures import converted, matching_samples, run_cli, samples, write_osd

from converters.images import read_color, read_depth
from manifests.validate import validate

REAL_OSD = Path(__file__).resolve().parents[1].parent / "shared" / "real" / "osd-samples"


@pytest.fixture(scope="module")
def osd(tmp_path_factory):
    return converted(tmp_path_factory.mktemp("osd"), "osd-amodal", write_osd)


def test_masks_rgb_and_depth_equal_the_source(osd):
    _, truth, out = osd
    # the fixture writes 0/1, 0/255, 3-channel white and red-only amodal masks in turn
    for key, s in matching_samples(truth, out).items():
        assert s.instance_ids.tolist() == truth[key].ids
        assert (s.depth == 0).any()
        assert s.K is None and s.meta["intrinsics"] == "unknown"
        assert s.meta["source"] == f"image_color/{key}.png"


def test_occluded_flag_is_the_occlusion_file(osd):
    root, _, out = osd
    for key, s in samples(out).items():
        files = [(root / "occlusion_annotation" / f"{key}_{v}.png").exists() for v in s.instance_ids]
        assert s.occluded.tolist() == files
    assert any(not f for s in samples(out).values() for f in s.occluded)  # unoccluded ones have no file


def test_occlusion_masks_are_the_occlusion_files_pixels(osd):
    root, truth, out = osd
    for key, s in samples(out).items():
        assert s.occlusion_masks is not None
        for k, v in enumerate(s.instance_ids):
            path = root / "occlusion_annotation" / f"{key}_{v}.png"
            expected = truth[key].amodal[k] & ~truth[key].visible[k] if path.exists() else False
            assert (s.occlusion_masks[k] == expected).all(), (key, v)


def test_evaluation_scores_the_hand_drawn_occlusion_masks(tmp_path):
    """OSD's occlusion masks need not be amodal minus visible: the invisible ground truth is theirs."""
    from amodal.evaluation import BASELINES, evaluate
    from converters.images import read_mask
    root = tmp_path / "OSD"
    write_osd(root, names=("test3",))
    assert run_cli("convert", "osd-amodal", root, "--out", tmp_path / "derived") == 0
    first = max(sorted((root / "occlusion_annotation").glob("test3_*.png")),
                key=lambda path: read_mask(path, (48, 64)).sum())
    drawn = read_mask(first, (48, 64))
    rows = np.flatnonzero(drawn.any(axis=1))
    drawn[rows[: max(1, len(rows) // 2)]] = False     # the annotator drew only part of the hidden area
    from PIL import Image
    Image.fromarray(drawn.astype(np.uint8) * 255).save(first)
    assert run_cli("convert", "osd-amodal", root, "--out", tmp_path / "drawn") == 0
    same = evaluate(tmp_path / "derived", BASELINES["gt-amodal"])
    changed = evaluate(tmp_path / "drawn", BASELINES["gt-amodal"])
    assert same["settings"]["invisible_gt"] == changed["settings"]["invisible_gt"] == "the source's occlusion masks"
    assert changed["scene"]["invisible"]["overlap_p"] < same["scene"]["invisible"]["overlap_p"]
    assert changed["scene"]["amodal"] == same["scene"]["amodal"]
    assert changed["instance"] == same["instance"]   # the per-instance protocol uses the fed visible mask


def test_empty_visible_mask_is_kept_and_flagged(osd):
    _, truth, out = osd
    s = samples(out)["test62"]
    assert s.instance_ids[0] == 1 and not s.visible_masks[0].any()
    assert s.amodal_masks[0].any() and s.occluded_rate[0] == 1.0
    assert s.meta["empty_visible"] == [1]
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["stats"]["counters"] == {"empty_visible_masks": 1}


def test_splits_rules_and_validation(osd):
    _, _, out = osd
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["splits"] == {"train": ["learn0", "learn1"], "test": ["test3", "test62"]}
    assert manifest["producer"]["rules"]["max_visible_outside_amodal"] > 0
    assert validate(out, show_progress=False) == []


def test_intrinsics_option_gives_K(tmp_path):
    root = tmp_path / "OSD"
    write_osd(root, names=("learn0",))
    assert run_cli("convert", "osd-amodal", root, "--out", tmp_path / "o", "--intrinsics", "525,526,319.5,239.5") == 0
    s = samples(tmp_path / "o")["learn0"]
    assert s.K.tolist() == [[525, 0, 319.5], [0, 526, 239.5], [0, 0, 1]]
    assert s.meta["intrinsics"] == "given"


def test_bad_intrinsics_is_a_usage_error(tmp_path):
    with pytest.raises(SystemExit) as exc:
        run_cli("convert", "osd-amodal", tmp_path, "--out", tmp_path / "o", "--intrinsics", "525,526")
    assert exc.value.code == 2


@pytest.mark.skipif(not REAL_OSD.is_dir(), reason="real OSD frames not available")
def test_readers_on_real_osd_frames():
    for path in sorted((REAL_OSD / "image_color").glob("*.png")):
        rgb = read_color(path)
        depth = read_depth(REAL_OSD / "disparity" / path.name, rgb.shape[:2])
        assert rgb.shape == (480, 640, 3) and depth.dtype == np.uint16
        missing = (depth == 0).mean()
        assert 0.05 < missing < 0.5
        assert 0.5 < np.median(depth[depth > 0]) * 1e-3 < 1.3  # millimetres -> about 0.8 m
