"""The segmenter's model and data: input channels, ImageNet backbone weights, visible targets."""
from __future__ import annotations

import numpy as np
import pytest
import torch
from eval_fixtures import hand_sample
from lacnet_fixtures import one_thread  # noqa: F401
from segment_fixtures import TINY, write_scenes
from torchvision.models import resnet18, resnet34
from torchvision.ops.misc import FrozenBatchNorm2d

import manifests
from amodal.segment.data import EpochBatches, VisibleInstances, class_names, depth_channel, flip, image_tensor, targets
from amodal.segment.heads import ForegroundRoIHeads
from amodal.segment.model import build_model, read_backbone
from amodal.segment.presets import CPU_SMALL, RESNET50_FPN, get_preset
from amodal.segment.train import TrainConfig
from manifests.errors import ConfigError, InputError


def tiny_schedule(**overrides):
    return TrainConfig.from_preset("cpu-small", manifest="m", out="o", **{**TINY, **overrides})


@pytest.mark.parametrize("input, channels", [("rgbd", 4), ("rgb", 3)])
def test_input_kinds_set_the_first_conv_and_normalisation(input, channels):
    model = build_model(tiny_schedule(), num_classes=3, input=input)
    assert model.backbone.body.conv1.in_channels == channels
    assert len(model.transform.image_mean) == len(model.transform.image_std) == channels
    image = image_tensor(np.zeros((48, 64, 3), np.uint8), np.full((48, 64), 0.8, np.float32), input)
    assert image.shape == (channels, 48, 64)
    model.eval()
    with torch.inference_mode():
        out = model([image])[0]
    assert set(out) == {"boxes", "labels", "scores", "masks"}
    assert model.roi_heads.box_predictor.cls_score.out_features == 3
    assert isinstance(model.backbone.body.bn1, torch.nn.BatchNorm2d)


def test_presets_and_bad_inputs():
    assert get_preset("cpu-small") is CPU_SMALL and RESNET50_FPN.fpn_channels == 256
    with pytest.raises(InputError, match="resnet50-fpn"):
        get_preset("huge")
    with pytest.raises(ConfigError, match="input"):
        build_model(tiny_schedule(), num_classes=3, input="depth")


def test_depth_is_inpainted_windowed_and_scaled_to_0_1():
    depth = np.full((20, 20), 0.875, np.float32)
    depth[5, 5] = 0.0
    depth[0, 0] = 9.0
    scaled = depth_channel(depth)
    assert scaled.dtype == np.float32 and scaled.min() >= 0 and scaled.max() == 1.0
    assert scaled[10, 10] == pytest.approx(0.5) and scaled[5, 5] == pytest.approx(0.5, abs=0.01)


def test_imagenet_backbone_weights_fill_the_backbone_and_widen_conv1(tmp_path):
    torch.manual_seed(1)
    state = resnet18(weights=None).state_dict()
    path = tmp_path / "resnet18.pth"
    torch.save(state, path)
    loaded, digest = read_backbone(path)
    assert digest.startswith("sha256:")
    wide = tiny_schedule(backbone_width=64)
    model = build_model(wide, num_classes=3, input="rgbd", backbone_state=loaded, source=str(path))
    body = model.backbone.body
    conv1 = body.conv1.weight.detach()
    assert torch.equal(conv1[:, :3], state["conv1.weight"])
    assert torch.allclose(conv1[:, 3], state["conv1.weight"].mean(dim=1))
    assert torch.equal(body.layer3[1].conv2.weight.detach(), state["layer3.1.conv2.weight"])
    assert isinstance(body.bn1, FrozenBatchNorm2d)
    assert torch.equal(body.bn1.running_var, state["bn1.running_var"])
    rgb = build_model(wide, num_classes=3, input="rgb", backbone_state=loaded, source=str(path))
    assert torch.equal(rgb.backbone.body.conv1.weight.detach(), state["conv1.weight"])


def test_backbone_weights_that_do_not_fit_are_input_errors(tmp_path):
    other = tmp_path / "resnet34.pth"
    torch.save(resnet34(weights=None).state_dict(), other)
    with pytest.raises(InputError, match=f"{other.name}: backbone weights do not fit resnet18"):
        build_model(tiny_schedule(backbone_width=64), num_classes=3, backbone_state=read_backbone(other)[0],
                    source=str(other))
    narrow = tiny_schedule(backbone_width=16)
    torch.save(resnet18(weights=None).state_dict(), tmp_path / "r18.pth")
    with pytest.raises(InputError, match="r18.pth: backbone weights do not fit resnet18"):
        build_model(narrow, num_classes=3, backbone_state=read_backbone(tmp_path / "r18.pth")[0],
                    source=str(tmp_path / "r18.pth"))
    body = build_model(narrow, num_classes=3).backbone.body
    assert body.conv1.out_channels == 16 and body.layer4[1].conv2.out_channels == 128
    text = tmp_path / "notes.pth"
    text.write_text("not weights")
    with pytest.raises(InputError, match="notes.pth: cannot read backbone weights"):
        read_backbone(text)
    foreign = tmp_path / "dict.pth"
    torch.save({"weight": torch.zeros(1)}, foreign)
    with pytest.raises(InputError, match="dict.pth: not a torchvision ResNet"):
        read_backbone(foreign)


def test_targets_are_the_non_empty_visible_masks_with_their_boxes():
    sample = hand_sample()
    visible = sample.visible_masks.copy()
    visible = np.concatenate([visible, np.zeros_like(visible[:1])])
    sample = manifests.Sample(rgb=sample.rgb, depth=sample.depth, visible_masks=visible,
                              amodal_masks=np.concatenate([sample.amodal_masks, sample.amodal_masks[:1]]),
                              categories=["box", "can", "box"], key="hand")
    target = targets(sample, ["box", "can"])
    assert target["labels"].tolist() == [1, 2]
    assert target["boxes"].tolist() == [[5, 5, 7, 10], [7, 5, 12, 10]]
    assert target["masks"].dtype == torch.uint8 and target["masks"].shape == (2, 20, 20)
    image, mirrored = flip(image_tensor(sample.rgb, sample.depth, "rgbd"), target)
    assert mirrored["boxes"].tolist() == [[13, 5, 15, 10], [8, 5, 13, 10]]
    assert torch.equal(mirrored["masks"][0, :, 13:15], target["masks"][0, :, 5:7].flip(-1))
    with pytest.raises(InputError, match="'can'"):
        targets(sample, ["box"])


def test_dataset_classes_flips_and_batches_are_seeded(tmp_path):
    manifest = write_scenes(tmp_path, images=5)
    data = VisibleInstances(manifest, "train", augment=True, seed=3)
    assert data.classes == class_names(data.images) == ["box", "mug"]
    first = [data[i][0] for i in range(5)]
    again = VisibleInstances(manifest, "train", augment=True, seed=3)
    assert all(torch.equal(a, again[i][0]) for i, a in enumerate(first))
    plain = VisibleInstances(manifest, "train", input="rgb")
    flipped = [not torch.equal(first[i][:3], plain[i][0]) for i in range(5)]
    assert any(flipped) and all(torch.equal(first[i][:3].flip(-1), plain[i][0]) for i in range(5) if flipped[i])
    batches = EpochBatches(5, batch_size=2, seed=0)
    whole = list(batches)
    batches.set_position(0, 1)
    assert list(batches) == whole[1:] and len(whole) == 2
    with pytest.raises(ConfigError, match="batch_size"):
        EpochBatches(5, batch_size=6, seed=0)


def test_shared_heads_share_boxes_and_masks_and_score_the_foreground():
    model = build_model(tiny_schedule(), num_classes=4)
    heads = model.roi_heads
    assert isinstance(heads, ForegroundRoIHeads)
    features = torch.randn(3, TINY["box_head_dim"])
    logits, deltas = heads.box_predictor(features)
    assert logits.shape == (3, 4) and deltas.shape == (3, 16) and torch.equal(deltas[:, :4], deltas[:, 12:])
    masks = heads.mask_predictor(torch.randn(3, TINY["mask_head_channels"], 14, 14))
    assert masks.shape == (3, 4, 28, 28) and torch.equal(masks[:, 1], masks[:, 3])
    # proposal 0: background 0.1, the rest split over 3 categories (each below 0.5, together 0.9);
    # proposal 1: mostly background; proposal 2 overlaps proposal 0 and scores lower.
    probs = torch.tensor([[0.1, 0.2, 0.4, 0.3], [0.9, 0.05, 0.03, 0.02], [0.3, 0.3, 0.2, 0.2]])
    proposals = [torch.tensor([[2.0, 2.0, 20.0, 20.0], [30.0, 30.0, 40.0, 40.0], [3.0, 2.0, 20.0, 21.0]])]
    heads.score_thresh = 0.5
    boxes, scores, labels = heads.postprocess_detections(probs.log(), torch.zeros(3, 16), proposals, [(48, 64)])
    assert labels[0].tolist() == [2] and scores[0].tolist() == pytest.approx([0.9])
    assert torch.allclose(boxes[0], proposals[0][:1])
    standard = build_model(RESNET50_FPN, num_classes=4)
    assert not isinstance(standard.roi_heads, ForegroundRoIHeads)
    assert standard.roi_heads.box_predictor.bbox_pred.out_features == 16
