"""Prediction: checkpoint -> predictor -> full-size masks, the predict/eval CLIs, bad input."""
from __future__ import annotations

import cv2
import numpy as np
import pytest
import torch
from lacnet_fixtures import one_thread, synthetic_sample, tiny_config, write_synthetic  # noqa: F401
from torch import nn

import manifests
from amodal.cli import main
from lacnet.predict import CheckpointPredictor, load_predictor
from lacnet.train import train
from manifests.errors import InputError


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    root = tmp_path_factory.mktemp("predict")
    manifest = write_synthetic(root / "data", images=4, val_images=2)
    return manifest, train(tiny_config(manifest, root / "run", steps=2))


class VisibleEcho(nn.Module):
    """A stand-in model whose amodal logits are the visible input (+-10): tests the geometry."""

    def forward(self, rgb, depth, visible):
        return {"amodal": visible * 20 - 10, "visible": visible * 20 - 10}


def test_predictor_pastes_crops_back_where_they_came_from():
    sample = synthetic_sample(np.random.default_rng(4), height=60, width=90, key="a")
    visible = sample.visible_masks.copy()
    visible[0] = False                                    # nothing to complete: stays empty
    out = CheckpointPredictor(VisibleEcho(), size=64)(sample, visible)
    assert out.shape == visible.shape and out.dtype == bool
    assert not out[0].any()
    for k in range(1, len(visible)):
        if visible[k].sum() > 20:
            assert (out[k] & visible[k]).sum() / (out[k] | visible[k]).sum() > 0.8


def test_an_image_without_masks_gives_no_masks():
    """A detector that finds nothing in an image hands the predictor (0, H, W) masks."""
    sample = synthetic_sample(np.random.default_rng(6), height=40, width=50, key="c")
    for union in (False, True):
        out = CheckpointPredictor(VisibleEcho(), size=32, union_visible=union)(sample, np.zeros((0, 40, 50), bool))
        assert out.shape == (0, 40, 50) and out.dtype == bool


@pytest.mark.parametrize("training", [True, False])
def test_a_call_leaves_the_model_in_the_mode_it_found(training):
    seen = []

    class ModeSpy(VisibleEcho):
        def forward(self, rgb, depth, visible):
            seen.append(self.training)
            return super().forward(rgb, depth, visible)

    model = ModeSpy().train(training)
    sample = synthetic_sample(np.random.default_rng(5), height=40, width=50, key="b")
    CheckpointPredictor(model, size=32)(sample, sample.visible_masks)
    assert seen and not any(seen)                 # the model ran in eval mode
    assert model.training is training             # and was given back as it was


def test_checkpoint_round_trip_and_amodal_crop_option(run):
    manifest, ckpt = run
    sample = manifests.load(manifest, "val")[0]
    predict = load_predictor(str(ckpt))
    assert predict.record["checkpoint"] == str(ckpt) and len(predict.record["checkpoint_sha256"]) == 64
    out = predict(sample, sample.visible_masks)
    assert out.shape == sample.amodal_masks.shape and out.dtype == bool
    np.testing.assert_array_equal(out, predict(sample, sample.visible_masks))
    leaky = load_predictor(str(ckpt), crop_box="amodal")
    assert leaky(sample, sample.visible_masks).shape == out.shape
    with pytest.raises(InputError, match="amodal boxes"):
        leaky(sample, sample.visible_masks[:1])
    with pytest.raises(InputError, match="visible masks have shape"):
        predict(sample, sample.visible_masks[:, :-1])


def test_eval_command_takes_a_checkpoint(run, capsys):
    manifest, ckpt = run
    assert main(["eval", str(manifest), "--split", "val", "--method", str(ckpt)]) == 0
    assert "mIoU" in capsys.readouterr().out


def write_frame(tmp_path, sample, k):
    paths = {name: tmp_path / f"{name}.png" for name in ("rgb", "depth", "visible")}
    cv2.imwrite(str(paths["rgb"]), sample.rgb[:, :, ::-1])
    cv2.imwrite(str(paths["depth"]), np.round(sample.depth * 1000).astype(np.uint16))
    cv2.imwrite(str(paths["visible"]), sample.visible_masks[k].astype(np.uint8) * 255)
    return paths


def test_predict_command_writes_the_mask_and_an_overlay(run, tmp_path, capsys):
    manifest, ckpt = run
    sample = manifests.load(manifest, "val")[1]
    k = int(np.argmax(sample.visible_areas))
    paths = write_frame(tmp_path, sample, k)
    out = tmp_path / "pred" / "amodal.png"
    assert main(["predict", "--checkpoint", str(ckpt), "--rgb", str(paths["rgb"]),
                 "--depth", str(paths["depth"]), "--visible", str(paths["visible"]),
                 "--out", str(out)]) == 0
    assert "amodal_overlay.png" in capsys.readouterr().out
    written = cv2.imread(str(out), cv2.IMREAD_UNCHANGED)
    overlay = cv2.imread(str(tmp_path / "pred" / "amodal_overlay.png"))
    assert written.shape == sample.visible_masks[k].shape and set(np.unique(written)) <= {0, 255}
    assert overlay.shape == sample.rgb.shape
    same = manifests.Sample(rgb=sample.rgb, depth=np.round(sample.depth * 1000).astype(np.float32)
                            / np.float32(1000), visible_masks=sample.visible_masks[k:k + 1],
                            amodal_masks=sample.amodal_masks[k:k + 1])
    expected = load_predictor(str(ckpt))(same, same.visible_masks)[0]
    assert ((written > 0) == expected).mean() > 0.999


def test_predict_completes_the_detection_a_text_target_names(run, tmp_path, capsys):
    from amodal.evaluation import Detections, write_detections
    from amodal.grasp.targets import detection_names
    from manifests.frame import read_frame
    manifest, ckpt = run
    sample = manifests.load(manifest, "val")[1]
    paths = write_frame(tmp_path, sample, 0)
    keep = np.flatnonzero(sample.visible_areas > 0)
    categories = [f"class{k}" for k in range(len(keep))]
    found = Detections(sample.visible_masks[keep], categories, np.linspace(0.9, 0.6, len(keep)))
    det = tmp_path / "rgb.npz"                       # the frame's key is the colour file's stem
    write_detections(det, {"rgb": found})
    frame = read_frame(paths["rgb"], paths["depth"], 1e-3)
    j = int(np.argmax(sample.visible_areas[keep]))
    colour, category = detection_names(found, frame)[j]
    out = tmp_path / "amodal.png"

    def predict(*extra):
        return main(["predict", "--checkpoint", str(ckpt), "--rgb", str(paths["rgb"]), "--depth",
                     str(paths["depth"]), "--visible", str(det), "--out", str(out), *extra])

    assert predict("--target", f"{colour} {category}") == 0
    assert f"completed the {colour} {category} found by {det}" in capsys.readouterr().out
    same = manifests.Sample(rgb=frame.rgb, depth=frame.depth, visible_masks=found.masks[j:j + 1],
                            amodal_masks=found.masks[j:j + 1])
    expected = load_predictor(str(ckpt))(same, same.visible_masks)[0]
    assert ((cv2.imread(str(out), cv2.IMREAD_UNCHANGED) > 0) == expected).all()
    assert predict() == 2
    assert f"{len(keep)} objects detected" in capsys.readouterr().err
    other = next(c for c in ("red", "green", "blue", "black") if c != colour)
    assert predict("--target", f"{other} {category}") == 2
    assert "target not found among the detections" in capsys.readouterr().err
    assert predict("--target", "shiny spoon") == 2
    assert "'shiny' is not a colour" in capsys.readouterr().err


def test_bad_input_gives_one_line_errors(run, tmp_path, capsys):
    manifest, ckpt = run
    sample = manifests.load(manifest, "val")[0]
    paths = write_frame(tmp_path, sample, 0)

    def predict(checkpoint=ckpt, **files):
        args = {**paths, **files}
        return main(["predict", "--checkpoint", str(checkpoint), "--rgb", str(args["rgb"]),
                     "--depth", str(args["depth"]), "--visible", str(args["visible"]),
                     "--out", str(tmp_path / "o.png")])

    assert predict(checkpoint=tmp_path / "missing.pt") == 2
    assert "missing.pt: no such checkpoint" in capsys.readouterr().err
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"\x00" * 100)
    assert predict(checkpoint=junk) == 2
    assert "junk.pt: not a readable checkpoint" in capsys.readouterr().err
    small = tmp_path / "small.png"
    cv2.imwrite(str(small), np.zeros((10, 10), np.uint16))
    assert predict(depth=small) == 2
    assert "small.png: image is 10x10" in capsys.readouterr().err
    empty = tmp_path / "empty.png"
    cv2.imwrite(str(empty), np.zeros(sample.depth.shape, np.uint8))
    assert predict(visible=empty) == 2
    assert "empty.png: the visible mask has no pixels" in capsys.readouterr().err
    assert predict(rgb=tmp_path / "nope.png") == 2
    assert "nope.png: cannot read the RGB image" in capsys.readouterr().err
    with pytest.raises(InputError, match="missing.pt"):
        load_predictor(tmp_path / "missing.pt")
    torch.save({"format": "something else"}, tmp_path / "other.pt")
    with pytest.raises(InputError, match="other.pt: not a LAC-Net checkpoint"):
        load_predictor(tmp_path / "other.pt")
