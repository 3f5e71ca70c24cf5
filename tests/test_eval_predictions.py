"""``amodal eval`` records every instance's IoUs and, with ``--save-predictions``, writes the
predicted amodal masks as a dataset of the same images."""
import json

import numpy as np
import pytest
from eval_fixtures import hand_sample, random_sample, write_manifest

import manifests
from amodal.cli import main
from amodal.evaluation.baselines import BASELINES
from manifests.validate import validate


@pytest.fixture(scope="module")
def manifest(tmp_path_factory):
    return write_manifest(tmp_path_factory.mktemp("pred"), {"test": [hand_sample(), random_sample(1)],
                                                            "val": [random_sample(2)]})


def test_per_instance_rows_make_the_summary(manifest, tmp_path, capsys):
    out = tmp_path / "report.json"
    assert main(["eval", str(manifest), "--method", "convex-hull", "--out", str(out)]) == 0
    capsys.readouterr()
    report = json.loads(out.read_text())
    rows = report["per_instance"]
    ds = manifests.load(manifest)
    assert [(r["key"], r["instance_id"]) for r in rows] == [
        (key, int(i)) for key in ds.keys for i in ds.get(key).instance_ids]
    assert np.mean([r["iou_full"] for r in rows]) == pytest.approx(report["instance"]["miou_full"])
    occ = [r["iou_occ"] for r in rows if r["iou_occ"] is not None]
    assert len(occ) == report["instance"]["occluded_instances"]
    assert np.mean(occ) == pytest.approx(report["instance"]["miou_occ"])
    assert report["settings"]["predictions"] is None


def test_saved_predictions_are_the_method_s_masks(manifest, tmp_path, capsys):
    out, saved = tmp_path / "report.json", tmp_path / "predicted"
    assert main(["eval", str(manifest), "--split", "test", "--method", "convex-hull",
                 "--out", str(out), "--save-predictions", str(saved)]) == 0
    capsys.readouterr()
    assert json.loads(out.read_text())["settings"]["predictions"] == str(saved)
    truth, predicted = manifests.load(manifest, "test"), manifests.load(saved)
    assert predicted.keys == truth.keys and list(predicted.manifest["splits"]) == ["test"]
    for key in truth.keys:
        t, p = truth.get(key), predicted.get(key)
        assert np.array_equal(p.rgb, t.rgb) and np.array_equal(p.instance_ids, t.instance_ids)
        assert np.array_equal(p.visible_masks, t.visible_masks)
        assert np.array_equal(p.amodal_masks, BASELINES["convex-hull"](t, t.visible_masks))
    assert validate(saved, show_progress=False) == []
    assert main(["eval", str(manifest), "--method", "visible", "--save-predictions", str(saved)]) == 2
    assert "already holds a dataset" in capsys.readouterr().err
