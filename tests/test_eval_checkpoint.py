"""``amodal eval`` with a real (random-weight) LAC-Net checkpoint: loaded lazily, hashed, recorded,
its own masks scored."""
import hashlib

import numpy as np
import pytest
from eval_fixtures import hand_sample, random_sample, write_manifest

import manifests
from amodal.evaluation import evaluate
from amodal.predictors import resolve


@pytest.fixture(scope="module")
def checkpoint_path(tmp_path_factory):
    import torch

    from lacnet import checkpoint
    from lacnet.model import LACNet

    torch.manual_seed(0)
    model = LACNet(modality="depth", backbone="resnet18")
    config = {"modality": "depth", "fusion": "linear", "backbone": "resnet18", "size": 32,
              "crop_box": "visible"}
    path = tmp_path_factory.mktemp("ckpt") / "tiny.pt"
    checkpoint.FORMAT.save(path, config=config, step=0, model=model.state_dict(), backbone_init="random",
                           train_state={})
    return path


def test_checkpoint_method_is_recorded_and_deterministic(tmp_path, checkpoint_path):
    manifest = write_manifest(tmp_path, {"test": [hand_sample(), random_sample(0)]})
    report = evaluate(manifest, resolve(str(checkpoint_path), crop_box="amodal"))
    st = report["settings"]
    assert st["checkpoint"] == str(checkpoint_path) and st["crop_box"] == "amodal"
    assert st["checkpoint_sha256"] == hashlib.sha256(checkpoint_path.read_bytes()).hexdigest()
    predictor = resolve(str(checkpoint_path), crop_box="amodal")
    ious = []
    for sample in manifests.load(manifest, "test"):
        for p, g in zip(predictor(sample, sample.visible_masks), sample.amodal_masks):
            ious.append(((p & g).sum() + 1e-10) / ((p | g).sum() + 1e-10))
    assert len(ious) == report["instance"]["instances"] > 2
    assert report["instance"]["miou_full"] == pytest.approx(100 * np.mean(ious)), "the model's own masks, scored"
    assert evaluate(manifest, resolve(str(checkpoint_path), crop_box="amodal")) == report


def test_depth_cut_masks_are_the_checkpoint_s_less_what_the_depth_shows_behind(tmp_path, checkpoint_path, capsys):
    import json

    from amodal.cli import main
    from amodal.evaluation.baselines import DEPTH_TOLERANCE_M, depth_cut
    sample = random_sample(3)
    sample.depth[:] = 0.5
    sample.depth[~sample.visible_masks.any(axis=0)] = 1.0  # the table far behind every object
    manifest = write_manifest(tmp_path, {"test": [sample]})
    plain, cut = resolve(str(checkpoint_path)), resolve(str(checkpoint_path), depth_cut=True)
    sample = manifests.load(manifest, "test")[0]
    expected = depth_cut(sample, sample.visible_masks, plain(sample, sample.visible_masks))
    np.testing.assert_array_equal(cut(sample, sample.visible_masks), expected)
    assert (plain(sample, sample.visible_masks) & ~expected).any(), "the cut dropped something here"
    assert cut.record == {**plain.record, "depth_cut_m": DEPTH_TOLERANCE_M}
    out = tmp_path / "cut.json"
    assert main(["eval", str(manifest), "--method", str(checkpoint_path), "--depth-cut", "on", "--out", str(out)]) == 0
    report = json.loads(out.read_text())
    assert report["settings"]["depth_cut_m"] == DEPTH_TOLERANCE_M
    assert report["instance"] == evaluate(manifest, cut)["instance"] != evaluate(manifest, plain)["instance"]
