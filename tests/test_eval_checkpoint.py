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
