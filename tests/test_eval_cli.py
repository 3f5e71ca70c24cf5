"""``amodal eval``: smoke run on a tiny manifest, and bad input giving one line and exit 2."""
import json

import numpy as np
import pytest
from eval_fixtures import hand_sample, random_sample, write_manifest

import amodal.evaluation
import manifests
from amodal.cli import main


@pytest.fixture(scope="module")
def manifest(tmp_path_factory):
    return write_manifest(tmp_path_factory.mktemp("cli"), {"test": [hand_sample(), random_sample(0)]})


def test_eval_ground_truth_prints_tables_and_writes_the_report(manifest, tmp_path, capsys):
    out = tmp_path / "reports" / "gt.json"
    assert main(["eval", str(manifest.parent), "--split", "test", "--method", "gt-amodal",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "| amodal | 100.0 | 100.0 | 100.0 | 100.0 | 100.0 | 100.0 | 100.0 | 100.0 |" in text
    assert "| all | 7 | 3 | 100.00 | 100.00 |" in text
    report = json.loads(out.read_text())
    assert report["settings"]["method"] == "gt-amodal" and report["settings"]["split"] == "test"
    assert report["settings"]["toolkit_version"]
    assert report["scene"]["occlusion"]["acc"] == pytest.approx(100.0)


def test_eval_help_documents_the_visible_file(capsys):
    with pytest.raises(SystemExit):
        main(["eval", "--help"])
    text = capsys.readouterr().out
    assert "<key>/masks" in text and "<key>/instance_ids" in text and "--crop-box" in text


def one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("amodal: error: ")
    return err[0]


def test_unknown_split(manifest, capsys):
    assert main(["eval", str(manifest), "--split", "val", "--method", "visible"]) == 2
    assert "no split 'val'" in one_error_line(capsys)


def test_masks_of_another_size(manifest, tmp_path, capsys):
    det = tmp_path / "det.npz"
    np.savez_compressed(det, **{"hand/masks": np.zeros((2, 10, 10), bool), "hand/instance_ids": [10, 20]})
    assert main(["eval", str(manifest), "--method", "visible", "--visible", str(det)]) == 2
    line = one_error_line(capsys)
    assert str(det) in line and "image 'hand': masks have shape (2, 10, 10)" in line


def test_checkpoint_that_does_not_load(manifest, tmp_path, capsys):
    bad = tmp_path / "lacnet.pt"
    bad.write_bytes(b"\x00garbage")
    assert main(["eval", str(manifest), "--method", str(bad)]) == 2
    assert one_error_line(capsys).startswith(f"amodal: error: {bad}: ")


def test_unknown_method(manifest, capsys):
    assert main(["eval", str(manifest), "--method", "missing.pt"]) == 2
    assert ("--method 'missing.pt': neither a baseline (visible, convex-hull, convex-hull-depth, "
            "convex-hull-depth-5mm, gt-amodal)"
            in one_error_line(capsys))


def test_any_callable_scores_like_the_baseline_of_the_same_masks(manifest, tmp_path, capsys):
    out = tmp_path / "visible.json"
    assert main(["eval", str(manifest), "--method", "visible", "--out", str(out)]) == 0
    capsys.readouterr()
    cli = json.loads(out.read_text())

    def mine(sample, visible_masks):
        return visible_masks.copy()

    report = amodal.evaluation.evaluate(manifests.load(manifest), mine)
    assert report["settings"]["method"] == "mine"
    del report["settings"], cli["settings"]
    assert report == cli
