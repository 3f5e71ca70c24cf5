"""Segmenter prediction: detections files for a manifest and for a frame, and both CLI subcommands."""
from __future__ import annotations

import argparse

import cv2
import numpy as np
import pytest
import torch
from lacnet_fixtures import one_thread  # noqa: F401
from segment_fixtures import NO_AUGMENT, TINY, tiny_config, write_scenes

import manifests
from amodal.cli import build_parser, main
from amodal.evaluation.detections import DetectionsFile, ground_truth
from amodal.segment import checkpoint
from amodal.segment.data import image_tensor
from amodal.segment.evaluate import visible_scores
from amodal.segment.predict import detect, load_segmenter, predict_frame, predict_manifest
from amodal.segment.train import train
from manifests.frame import frame_key, read_frame


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    root = tmp_path_factory.mktemp("segpredict")
    manifest = write_scenes(root / "data", images=4)
    return manifest, train(tiny_config(manifest, root / "run", steps=2, **NO_AUGMENT))


def test_segmenter_returns_detections_of_the_image_size(trained):
    manifest, path = trained
    segmenter = load_segmenter(path, score_threshold=0.0)
    assert segmenter.record["segmenter"] == str(path) and len(segmenter.record["segmenter_sha256"]) == 64
    sample = manifests.load(manifest)[0]
    found = segmenter(sample)
    assert found.masks.dtype == bool and found.masks.shape[1:] == (48, 64) and found.instance_ids is None
    assert 0 < len(found) <= TINY["detections_per_image"]
    assert found.scores.dtype == np.float32 and np.all(np.diff(found.scores) <= 0)
    assert set(found.categories) <= {"box", "mug"} and found.masks.any(axis=(1, 2)).all()
    assert found.classes == ["box", "mug"] and found.class_probs.shape == (len(found), 2)
    assert found.class_probs.sum(axis=1) == pytest.approx(np.ones(len(found)), abs=1e-5)
    top = [found.classes[j] for j in found.class_probs.argmax(axis=1)]
    assert top == found.categories
    assert len(load_segmenter(path, score_threshold=1.0)(sample)) == 0
    assert segmenter.model.roi_heads.score_thresh == 0.05


def test_visible_scores_are_100_for_the_ground_truth_and_0_for_nothing(trained):
    manifest, _ = trained
    perfect = visible_scores(ground_truth, manifest, images=2)
    assert perfect == {"images": 2, "overlap_f": 100.0, "boundary_f": 100.0, "f75": 100.0,
                       "detections": perfect["detections"]} and perfect["detections"] > 1

    def nothing(sample):
        return ground_truth(sample).take(np.zeros(len(sample), bool))
    empty = visible_scores(nothing, manifest)
    assert (empty["images"], empty["overlap_f"], empty["f75"], empty["detections"]) == (4, 0.0, 0.0, 0.0)


def test_detect_gives_the_models_own_detections(trained):
    manifest, path = trained
    model, _ = checkpoint.load_model(path)
    model.eval()
    model.roi_heads.score_thresh = 0.0
    sample = manifests.load(manifest)[0]
    image = image_tensor(sample.rgb, sample.depth, "rgbd")
    with torch.inference_mode():
        direct = model([image])[0]
        out, probs = detect(model, image)
        model.roi_heads.score_thresh = 1.0
        _, none = detect(model, image)
    assert out.keys() == direct.keys() and len(out["boxes"]) > 0
    assert all(torch.equal(out[k], direct[k]) for k in out)
    assert probs.shape == (len(out["boxes"]), 2) and none.shape == (0, 2)


def test_predict_manifest_writes_a_detections_file_for_every_image(trained, tmp_path):
    manifest, path = trained
    out = predict_manifest(path, manifest, tmp_path / "det.npz", split="train", score_threshold=0.0)
    detections = DetectionsFile(out)
    ds = manifests.load(manifest, "train")
    for i in range(len(ds)):
        found = detections(ds[i])
        assert found.masks.shape[1:] == (48, 64) and len(found.scores) == len(found)
        assert found.classes == ["box", "mug"] and found.class_probs.shape == (len(found), 2)


def write_frame(folder, name="my frame"):
    rng = np.random.default_rng(0)
    rgb, depth = folder / f"{name}.png", folder / "depth.png"
    cv2.imwrite(str(rgb), rng.integers(0, 256, (48, 64, 3), dtype=np.uint8))
    cv2.imwrite(str(depth), rng.integers(500, 1500, (48, 64)).astype(np.uint16))
    return rgb, depth


def test_predict_frame_writes_detections_and_an_overlay(trained, tmp_path):
    _, path = trained
    rgb, depth = write_frame(tmp_path)
    out, overlay = predict_frame(path, str(rgb), str(depth), tmp_path / "frame.npz", score_threshold=0.0)
    assert overlay.name == "frame_overlay.png" and cv2.imread(str(overlay)).shape == (48, 64, 3)
    sample = read_frame(str(rgb), str(depth), 1e-3)
    assert sample.key == frame_key(rgb) == "my_frame"
    assert 0.5 <= sample.depth.min() and sample.depth.max() < 1.5
    assert DetectionsFile(out)(sample).masks.shape[1:] == (48, 64)


def test_cli_train_and_predict(trained, tmp_path, capsys):
    manifest, _ = trained
    weights = tmp_path / "resnet18.pth"
    from torchvision.models import resnet18
    torch.save(resnet18(weights=None).state_dict(), weights)
    run = tmp_path / "run"
    assert main(["segment", "train", str(manifest), "--out", str(run), "--steps", "1",
                 "--batch-size", "2", "--size", "48:64", "--input", "rgb", "--lr", "1e-4", "--seed", "2",
                 "--backbone-weights", str(weights), "--backbone-width", "64", "--device", "cpu"]) == 0
    payload = checkpoint.load(run / "checkpoint.pt")
    assert payload["backbone_init"].startswith("sha256:") and payload["config"]["input"] == "rgb"
    assert (payload["config"]["min_size"], payload["config"]["max_size"]) == (48, 64)
    det = tmp_path / "det.npz"
    assert main(["segment", "predict", "--checkpoint", str(run / "checkpoint.pt"), str(manifest),
                 "--out", str(det), "--score-threshold", "0.0"]) == 0
    assert DetectionsFile(det)(manifests.load(manifest)[0]).masks.shape[1:] == (48, 64)
    rgb, depth = write_frame(tmp_path, "f")
    assert main(["segment", "predict", "--checkpoint", str(run / "checkpoint.pt"), "--rgb", str(rgb),
                 "--depth", str(depth), "--depth-scale", "0.001", "--out", str(tmp_path / "f.npz")]) == 0
    assert (tmp_path / "f_overlay.png").is_file()
    capsys.readouterr()


@pytest.mark.parametrize("argv, message", [
    (["train", "{tmp}/none", "--out", "{tmp}/run"], "none"),
    (["train", "{manifest}", "--out", "{tmp}/run", "--backbone-weights", "{tmp}/w.pth",
      "--backbone-width", "64"], "w.pth: cannot read backbone weights"),
    (["train", "{manifest}", "--out", "{tmp}/run", "--backbone-weights", "{tmp}/w.pth",
      "--backbone-width", "32"], "--backbone-width: backbone_width=32: ImageNet backbone weights need"),
    (["predict", "--checkpoint", "{tmp}/none.pt", "{manifest}", "--out", "{tmp}/d.npz"], "none.pt"),
    (["predict", "--checkpoint", "{ckpt}", "--rgb", "{tmp}/none.png", "--out", "{tmp}/d.npz"], "--depth"),
    (["predict", "--checkpoint", "{ckpt}", "--rgb", "{tmp}/none.png", "--depth", "{tmp}/none.png",
      "--out", "{tmp}/d.npz"], "none.png: cannot read the RGB image"),
    (["predict", "--checkpoint", "{manifest}", "{manifest}", "--out", "{tmp}/d.npz"], "manifest.json"),
])
def test_cli_bad_inputs_are_one_line_and_exit_2(trained, tmp_path, capsys, argv, message):
    manifest, ckpt = trained
    (tmp_path / "w.pth").write_text("no")
    args = [a.format(tmp=tmp_path, manifest=manifest, ckpt=ckpt) for a in argv]
    assert main(["segment", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("amodal: error:") and message in err and len(err.splitlines()) == 1


def test_help_explains_every_option(capsys):
    parser = build_parser()
    segment = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices["segment"]
    commands = next(a for a in segment._actions if isinstance(a, argparse._SubParsersAction)).choices
    assert set(commands) == {"train", "predict"}
    for command in commands.values():
        assert all(action.help for action in command._actions)
    with pytest.raises(SystemExit):
        main(["segment", "train", "--help"])
    assert "--backbone-weights FILE" in capsys.readouterr().out
