"""amodal convert rgbd-folder: real-frame folders (colour, depth, label PNGs + a JSON of K and depth_scale)."""
import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from convert_fixtures import run_cli, truncate
from real_fixtures import DEPTH_SCALE, label_map, toy_frames, write_panel

import manifests
from converters import rgbd_folder

PANEL = Path(__file__).resolve().parents[1].parent / "shared" / "real" / "panel"


@pytest.fixture()
def panel(tmp_path):
    frames = toy_frames(2)
    return write_panel(tmp_path / "panel", frames), frames


def test_frames_become_visible_masks_with_amodal_unknown(panel, tmp_path):
    root, frames = panel
    out = tmp_path / "out"
    assert run_cli("convert", "rgbd-folder", root, "--out", out) == 0
    ds = manifests.load(out)
    assert ds.keys == ["frame0", "frame1"] and ds.manifest["splits"] == {"test": ["frame0", "frame1"]}
    for frame in frames:
        s = ds.get(frame.key)
        labels = label_map(frame)
        assert np.array_equal(s.rgb, frame.rgb)
        counts = np.rint(frame.depth / DEPTH_SCALE).astype(np.uint16)
        assert np.array_equal(s.depth, manifests.codecs.counts_to_depth(counts, DEPTH_SCALE))
        assert np.allclose(s.K, frame.K)
        assert s.instance_ids.tolist() == list(range(1, labels.max() + 1))
        assert np.array_equal(s.visible_masks, labels[None] == s.instance_ids[:, None, None])
        assert np.array_equal(s.amodal_masks, s.visible_masks) and not s.occluded.any()
        assert s.meta["amodal"] == rgbd_folder.AMODAL_UNKNOWN and s.meta["source"] == f"{frame.key}_rgb.png"
        assert s.meta["frame_info"] == {"source": "toy scene"} and s.meta["depth_scale"] == DEPTH_SCALE
    assert run_cli("manifest", "validate", out) == 0


def _bad_label(root):
    cv2.imwrite(str(root / "frame1_label.png"), np.zeros((36, 48), np.uint8))


def _bad_k(root):
    table = json.loads((root / "panel.json").read_text())
    table["frame0"]["K"] = [525.0, 525.0, 319.5]
    (root / "panel.json").write_text(json.dumps(table))


def _unlisted(root):
    table = json.loads((root / "panel.json").read_text())
    del table["frame1"]
    (root / "panel.json").write_text(json.dumps(table))


CASES = {
    # name: (damage to the panel folder, words of the one-line message)
    "label of another size": (_bad_label, "frame1_label.png: label map is 48x36, expected 96x72 (W x H)"),
    "missing depth": (lambda r: (r / "frame0_depth.png").unlink(), "frame0_depth.png: missing file"),
    "truncated JSON": (lambda r: truncate(r / "panel.json"), "panel.json: truncated JSON"),
    "K of 3 numbers": (_bad_k, "panel.json: frame 'frame0': K must hold 4 numbers (fx, fy, cx, cy) or 9"),
    "frame not in the JSON": (_unlisted, "panel.json: no entry for frame 'frame1'"),
    "no JSON": (lambda r: (r / "panel.json").unlink(), "no *.json; name the JSON of per-frame K and depth_scale"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_bad_input_stops_with_one_line_and_nothing_written(case, panel, tmp_path, capsys):
    root, _ = panel
    damage, words = CASES[case]
    damage(root)
    out = tmp_path / "out"
    assert run_cli("convert", "rgbd-folder", root, "--out", out) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("amodal: error: ") and words in err[0], err
    assert str(root) in err[0]
    assert not (out / "manifest.json").exists() and not list(out.glob("shards/*"))


@pytest.mark.skipif(not PANEL.is_dir(), reason="the real panel is not on this machine")
def test_the_real_panel_reads_with_its_labels_and_intrinsics():
    config = rgbd_folder.RgbdFolderConfig(str(PANEL))
    tasks = rgbd_folder.build_tasks(config)
    table = json.loads((PANEL / "panel.json").read_text())
    assert [t["key"] for t in tasks] == sorted(table) and not any("fault" in t for t in tasks)
    for task in tasks:
        s = rgbd_folder.convert_image(config, task)
        fx, fy, cx, cy = table[s.key]["K"]
        assert s.rgb.shape == (480, 640, 3) and np.allclose(s.K, [[fx, 0, cx], [0, fy, cy], [0, 0, 1]])
        assert len(s) == table[s.key]["objects"] and s.visible_areas.min() > 0
        assert 0.3 < np.median(s.depth[s.depth > 0]) < 3.0  # metres: a tabletop seen from about a metre
        assert np.array_equal(s.amodal_masks, s.visible_masks)
