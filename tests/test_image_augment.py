"""Image-level training augmentation (lacnet.image_augment): each op changes what it says and only that,
seeded draws, off = identity, applied by both trainers' training data and never by validation, recorded
in checkpoints that still load without the fields."""
from __future__ import annotations

import json
from dataclasses import asdict, fields, replace

import cv2
import numpy as np
import pytest
import torch
from eval_fixtures import random_sample, write_manifest
from lacnet_fixtures import one_thread, tiny_config, write_synthetic  # noqa: F401
from segment_fixtures import TINY

import manifests
from amodal.cli import build_parser, main
from amodal.segment import checkpoint as segment_checkpoint
from amodal.segment.data import VisibleInstances, targets
from amodal.segment.model import build_model, schedule_of
from amodal.segment.presets import CPU_SMALL as SEGMENT_CPU_SMALL
from amodal.segment.presets import RESNET50_FPN
from amodal.segment.train import TrainConfig as SegmentConfig
from amodal.segment.train import check_config as check_segment_config
from lacnet import checkpoint as lacnet_checkpoint
from lacnet.data import InstanceCrops, resize_mask
from lacnet.image_augment import (
    EDGE_BAND,
    KINECT_LIKE,
    OPS,
    ImageAugment,
    augment_rgbd,
    edge_band,
    jitter_box,
    op_rng,
    scale_crop,
)
from lacnet.model import LACNet
from lacnet.predict import load_predictor
from lacnet.presets import CPU_SMALL, PAPER
from lacnet.train import TrainConfig, check_config
from manifests.errors import ConfigError

H, W = 72, 96
RGB_OPS = ("brightness", "contrast", "saturation", "hue", "blur", "rgb_noise", "grey")
DEPTH_OPS = ("depth_noise", "depth_warp", "depth_holes", "edge_holes")
NEW_LACNET = [f.name for f in fields(ImageAugment)] + ["crop_jitter"]
NEW_SEGMENT = [f.name for f in fields(ImageAugment)] + ["scale_jitter"]


def scene() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A 72x96 frame: colour gradients with a grey patch; a table sloping from 0.75 m to 1.05 m away with
    a box 10 cm nearer and two invalid pixels; masks of the box and of a strip."""
    yy, xx = np.mgrid[:H, :W]
    rgb = np.stack([xx * 255 // W, yy * 255 // H, 255 - xx * 255 // W], axis=-1).astype(np.uint8)
    rgb[5:15, 5:15] = 128
    depth = (0.75 + 0.3 * yy / (H - 1)).astype(np.float32)
    box = (yy >= 20) & (yy < 40) & (xx >= 30) & (xx < 60)
    depth[box] -= 0.1
    depth[0, 0] = depth[1, 90] = 0
    strip = (yy >= 50) & (yy < 56) & (xx >= 10)
    return rgb, depth, np.stack([box, strip])


def only(name: str) -> ImageAugment:
    """``name`` alone at the cpu-small value (holes over up to 20 %: at 3 % a 72x96 frame often draws none;
    the colour always dropped)."""
    value = {"depth_holes": 0.2, "grey": 1.0}.get(name, getattr(KINECT_LIKE, name))
    return ImageAugment(**{name: value})


def test_every_option_off_is_the_identity():
    rgb, depth, masks = scene()
    assert augment_rgbd(rgb, depth, ImageAugment(), (0, 0, 0)) == (rgb, depth)
    assert all(a is b for a, b in zip(scale_crop(rgb, depth, masks, 0.0, (0, 0, 0)), (rgb, depth, masks)))
    assert jitter_box(np.array([3, 4, 10, 5]), 0.0, (0, 0, 0)).tolist() == [3, 4, 10, 5]
    assert all(getattr(PAPER, n) == 0 for n in NEW_LACNET) and all(getattr(RESNET50_FPN, n) == 0 for n in NEW_SEGMENT)
    assert all(getattr(CPU_SMALL, n) > 0 for n in NEW_LACNET if n != "grey")
    assert CPU_SMALL.grey == 0 and SEGMENT_CPU_SMALL.grey == 0.5, "colour dropped for the segmenter only"


@pytest.mark.parametrize("name", RGB_OPS + DEPTH_OPS)
def test_each_photometric_op_changes_its_channel_only_and_is_seeded(name):
    rgb, depth, _ = scene()
    out_rgb, out_depth = augment_rgbd(rgb, depth, only(name), (1, 2, 3))
    assert out_rgb.dtype == np.uint8 and out_rgb.shape == rgb.shape
    assert out_depth.dtype == np.float32 and out_depth.shape == depth.shape
    changed, kept = (out_rgb, out_depth) if name in RGB_OPS else (out_depth, out_rgb)
    assert kept is (depth if name in RGB_OPS else rgb), "the other channel is handed back untouched"
    assert not np.array_equal(changed, rgb if name in RGB_OPS else depth)
    again = augment_rgbd(rgb, depth, only(name), (1, 2, 3))
    other = augment_rgbd(rgb, depth, only(name), (1, 3, 3))
    assert np.array_equal(again[0], out_rgb) and np.array_equal(again[1], out_depth)
    if name != "grey":  # dropped always at 1.0; its draw per item is tested below
        assert not (np.array_equal(other[0], out_rgb) and np.array_equal(other[1], out_depth)), "epochs differ"
    assert (out_depth[depth == 0] == 0).all(), "invalid depth stays invalid"


def test_colour_ops_keep_greys_grey_and_scale_as_drawn():
    rgb, depth, _ = scene()
    for name in ("hue", "saturation"):
        out, _ = augment_rgbd(rgb, depth, only(name), (0, 0, 1))
        assert np.abs(out[5:15, 5:15].astype(int) - 128).max() <= 1, f"{name} leaves grey pixels grey"
        assert np.abs(out.astype(int) - rgb).max() > 3
    bright, _ = augment_rgbd(rgb, depth, ImageAugment(brightness=0.2), (0, 0, 1))
    b = 1 + 0.2 * op_rng((0, 0, 1), "colour").uniform(-1, 1, 4)[0]
    expected = np.clip(rgb * b, 0, 255)
    assert np.abs(bright - expected).max() <= 0.5 + 1e-3
    blurred, _ = augment_rgbd(rgb, depth, ImageAugment(blur=3.0), (0, 0, 1))
    edge = lambda im: np.abs(np.diff(im.astype(float), axis=1)).max()  # noqa: E731
    assert edge(blurred) < edge(rgb)
    noisy, _ = augment_rgbd(rgb, depth, ImageAugment(rgb_noise=4.0), (0, 0, 1))
    assert 0 < (noisy.astype(float) - rgb).std() <= 4.5


def test_grey_drops_the_colour_of_the_share_of_items_drawn():
    rgb, depth, _ = scene()
    out, _ = augment_rgbd(rgb, depth, ImageAugment(grey=1.0), (0, 0, 1))
    luma = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY).astype(int)
    assert (out[..., 0] == out[..., 1]).all() and (out[..., 1] == out[..., 2]).all()
    assert np.abs(out[..., 0].astype(int) - luma).max() <= 1
    greyed = [np.ptp(augment_rgbd(rgb, depth, ImageAugment(grey=0.3), (0, 0, i))[0], axis=-1).max() == 0
              for i in range(400)]
    assert 0.24 < np.mean(greyed) < 0.36, "about the share asked for"
    assert greyed == [op_rng((0, 0, i), "grey").random() < 0.3 for i in range(400)]


def test_depth_noise_grows_with_distance_about_a_kinect():
    rgb, depth, _ = scene()
    flat = np.ones_like(depth)
    sigmas = [(augment_rgbd(rgb, flat, ImageAugment(depth_noise=4.0), (0, 0, i))[1] - flat).std() * 1000
              for i in range(20)]
    assert 1.0 <= min(sigmas) and max(sigmas) <= 4.2, "1-4 mm at 1 m"
    ramp = np.linspace(0.5, 1.5, H, dtype=np.float32)[:, None].repeat(W, axis=1)
    _, noisy = augment_rgbd(rgb, ramp, ImageAugment(depth_noise=4.0), (0, 0, 1))
    near, far = (noisy - ramp)[:H // 4], (noisy - ramp)[-H // 4:]
    assert far.std() > 4 * near.std(), "sigma grows as z squared"


def test_the_depth_warp_is_smooth_and_a_few_millimetres():
    rgb, depth, _ = scene()
    _, warped = augment_rgbd(rgb, depth, ImageAugment(depth_warp=3.0), (0, 0, 4))
    field = np.where(depth > 0, warped - depth, 0)
    assert 0.3e-3 < np.abs(field).mean() < 6e-3
    assert np.abs(np.diff(field[2:, 2:], axis=1)).max() < 0.1 * np.abs(field).max(), "low frequency"


def test_depth_holes_only_zero_pixels_and_edge_holes_lie_behind_depth_steps():
    rgb, depth, _ = scene()
    holed = np.stack([augment_rgbd(rgb, depth, ImageAugment(depth_holes=0.2), (0, 0, i))[1] for i in range(12)])
    changed = holed != depth
    assert (holed[changed] == 0).all() and 0.03 < changed.mean() < 0.15, "about U(0, 0.2) of the pixels"
    _, shadowed = augment_rgbd(rgb, depth, ImageAugment(edge_holes=1.0), (0, 0, 5))
    band = edge_band(depth)
    assert ((shadowed == 0) == (band | (depth == 0))).all(), "probability 1: the whole band, nothing else"
    yy, xx = np.nonzero(band)
    assert ((yy >= 20 - EDGE_BAND) & (yy < 40 + EDGE_BAND) & (xx >= 30 - EDGE_BAND) & (xx < 60 + EDGE_BAND)).all()
    assert band.sum() > 100 and not band[20:40, 30:60].any(), "on the table around the box, not on it"
    steep = np.linspace(0.5, 1.5, H, dtype=np.float32)[:, None].repeat(W, axis=1)
    assert not edge_band(steep).any(), "a steep surface (14 mm a row) has no step"


def test_the_real_inpainting_path_fills_the_holes():
    from amodal.segment.data import depth_channel
    from lacnet.data import normalise_depth
    rgb, depth, _ = scene()
    _, holed = augment_rgbd(rgb, depth, replace(KINECT_LIKE, depth_holes=0.3), (0, 0, 6))
    assert (holed == 0).mean() > 0.05
    filled = depth_channel(holed)
    assert np.abs(filled - depth_channel(depth)).mean() < 0.02
    crop = normalise_depth(holed, (0, 0, W, H), 32)
    assert np.isfinite(crop).all() and crop.min() > -1 + 1e-3, "no hole reaches the crop as the near limit"


@pytest.mark.parametrize("index", range(4))
def test_scale_crop_moves_image_depth_and_masks_together(index):
    rgb, depth, masks = scene()
    depth = np.where(masks[0], 0.5, 1.0).astype(np.float32)
    rgb = np.where(masks[0][..., None], np.uint8(200), np.uint8(20)).astype(np.uint8)
    out_rgb, out_depth, out_masks = scale_crop(rgb, depth, masks, 0.25, (0, 0, index))
    f = 1 + 0.25 * op_rng((0, 0, index), "scale").uniform(-1, 1)
    assert out_masks.shape == masks.shape and out_masks.dtype == bool
    inside = out_masks[0]
    assert (out_depth[inside] == 0.5).all() and (out_depth[~inside & (out_depth > 0)] == 1.0).all()
    assert (out_rgb[cv2.erode(inside.astype(np.uint8), np.ones((3, 3))) > 0] == 200).all()
    assert abs(inside.sum() / masks[0].sum() - f * f) < 0.15
    padded = out_depth == 0
    border = cv2.erode(padded.astype(np.uint8), np.ones((3, 3)), borderValue=1) > 0
    assert padded.any() == (f < 1) and (out_rgb[border] == 0).all(), "a border of RGB 0, depth invalid"


def test_jitter_box_stays_within_its_range():
    box = np.array([20.0, 10.0, 39.0, 19.0])
    for i in range(30):
        x, y, w, h = jitter_box(box, 0.1, (0, 0, i))
        factor = (w + 1) / 40
        assert 0.9 <= factor <= 1.1 and (h + 1) / 20 == pytest.approx(factor)
        assert abs(x + (w + 1) / 2 - 40) <= 4 + 1e-9 and abs(y + (h + 1) / 2 - 20) <= 2 + 1e-9


def test_lacnet_training_crops_are_augmented_and_validation_ones_not(tmp_path):
    manifest = write_synthetic(tmp_path, images=2, height=72, width=96)
    plain = InstanceCrops(manifest, "train", size=32, seed=1)
    photo = InstanceCrops(manifest, "train", size=32, seed=1, image_augment=KINECT_LIKE)
    jittered = InstanceCrops(manifest, "train", size=32, seed=1, crop_jitter=0.2)
    held_out = InstanceCrops(manifest, "train", size=32, seed=1, augment=False, image_augment=KINECT_LIKE,
                             crop_jitter=0.2)
    clean = InstanceCrops(manifest, "train", size=32, seed=1, augment=False)
    for i in range(len(plain)):
        a, b, c = plain[i], photo[i], jittered[i]
        for name in ("visible", "visible_target", "amodal_target", "window"):
            assert torch.equal(a[name], b[name]), f"photometric ops leave {name} alone"
        assert not torch.equal(a["rgb"], b["rgb"]) and not torch.equal(a["depth"], b["depth"])
        assert torch.equal(a["rgb"], c["rgb"]) or not torch.equal(a["window"], c["window"])
        s = jittered.sample(int(c["image"]))
        window = tuple(c["window"].tolist())
        assert torch.equal(c["amodal_target"][0], torch.from_numpy(resize_mask(s.amodal_masks[c["instance"]],
                                                                               window, 32)))
        assert all(torch.equal(held_out[i][k], clean[i][k]) for k in ("rgb", "depth", "visible", "window"))
    assert any(not torch.equal(plain[i]["window"], jittered[i]["window"]) for i in range(len(plain)))
    photo.set_epoch(1)
    assert not torch.equal(photo[0]["rgb"], InstanceCrops(manifest, "train", size=32, seed=1,
                                                          image_augment=KINECT_LIKE)[0]["rgb"])


def test_segmenter_training_images_are_augmented_and_validation_ones_not(tmp_path):
    manifest = write_manifest(tmp_path, {"train": [random_sample(i) for i in range(3)]})
    plain = VisibleInstances(manifest, "train", augment=True, seed=2)
    photo = VisibleInstances(manifest, "train", augment=True, seed=2, image_augment=KINECT_LIKE)
    scaled = VisibleInstances(manifest, "train", augment=True, seed=2, scale_jitter=0.25)
    held_out = VisibleInstances(manifest, "train", image_augment=KINECT_LIKE, scale_jitter=0.25)
    clean = VisibleInstances(manifest, "train")
    moved_any = False
    for i in range(3):
        (a, ta), (b, tb), (_, tc) = plain[i], photo[i], scaled[i]
        assert all(torch.equal(ta[k], tb[k]) for k in ta), "photometric ops leave the targets alone"
        assert not torch.equal(a, b)
        moved = tc["masks"].numpy().astype(bool)
        boxes = manifests.sample.mask_boxes(moved)
        assert np.array_equal(tc["boxes"].numpy(), np.c_[boxes[:, :2], boxes[:, :2] + boxes[:, 2:] + 1])
        moved_any = moved_any or tc["masks"].shape != ta["masks"].shape or not torch.equal(tc["masks"], ta["masks"])
        image, target = held_out[i]
        assert torch.equal(image, clean[i][0]) and all(torch.equal(target[k], clean[i][1][k]) for k in target)
    assert moved_any, "the scale moves the masks"
    sample = clean.images[0]
    assert all(torch.equal(v, targets(sample, clean.classes)[k])
               for k, v in targets(sample, clean.classes, sample.visible_masks).items())


def test_the_trainers_train_with_their_config_options(tmp_path):
    from amodal.segment.train import Trainer as SegmentTrainer
    from lacnet.train import Trainer
    from lacnet.training import Ranks
    manifest = write_synthetic(tmp_path / "data", images=2)
    config = tiny_config(manifest, tmp_path / "lacnet", hue=0.1)
    crops = Trainer(config, Ranks.start("cpu"), resume=False).crops
    assert crops.augment and crops.image_augment == replace(KINECT_LIKE, hue=0.1) and crops.crop_jitter == 0.1
    seg = SegmentConfig.from_preset("cpu-small", manifest=str(manifest), out=str(tmp_path / "seg"),
                                    **{**TINY, "scale_jitter": 0.3})
    data = SegmentTrainer(seg, resume=False).data
    assert data.augment and data.image_augment == replace(KINECT_LIKE, grey=0.5) and data.scale_jitter == 0.3


def test_bad_values_name_the_field(tmp_path):
    for field, value in (("hue", 0.6), ("brightness", -0.1), ("depth_holes", 1.5), ("crop_jitter", 0.7)):
        with pytest.raises(ConfigError, match=field):
            check_config(TrainConfig.from_preset("cpu-small", manifest="m", out=str(tmp_path), **{field: value}), 1)
    for field, value in (("scale_jitter", 0.6), ("depth_noise", float("nan"))):
        with pytest.raises(ConfigError, match=field):
            check_segment_config(SegmentConfig.from_preset("cpu-small", manifest="m", out=str(tmp_path),
                                                           **{field: value}))


def test_every_option_has_a_command_line_flag_that_reaches_the_config(tmp_path, capsys):
    values = {name: 0.01 * (k + 1) for k, name in enumerate(NEW_LACNET)}
    flags = [x for name, v in values.items() for x in (f"--{name.replace('_', '-')}", str(v))]
    args = build_parser().parse_args(["train", "m", "--out", "o", *flags])
    assert {name: getattr(args, name) for name in NEW_LACNET} == values
    manifest = write_manifest(tmp_path / "data", {"train": [random_sample(0)]})
    seg_values = {name: 0.01 * (k + 1) for k, name in enumerate(NEW_SEGMENT)}
    seg_flags = [x for name, v in seg_values.items() for x in (f"--{name.replace('_', '-')}", str(v))]
    assert main(["segment", "train", str(manifest), "--out", str(tmp_path / "seg"), "--batch-size", "1",
                 "--stop-after", "0", *seg_flags]) == 0
    config = json.loads((tmp_path / "seg/config.json").read_text())
    assert {name: config[name] for name in NEW_SEGMENT} == seg_values
    for command, names in ((["train"], NEW_LACNET), (["segment", "train"], NEW_SEGMENT)):
        capsys.readouterr()
        with pytest.raises(SystemExit):
            build_parser().parse_args([*command, "--help"])
        text = " ".join(capsys.readouterr().out.split())
        assert all(f"--{name.replace('_', '-')} " in text for name in names)
        assert text.count("training only:") == len(names)


def old_config(config: object, new: list[str]) -> dict:
    """A config dict as checkpoints made before the augmentation fields wrote it."""
    return {k: v for k, v in asdict(config).items() if k not in new}


def test_checkpoints_record_the_options_and_old_ones_without_them_still_load(tmp_path):
    config = tiny_config("m", tmp_path / "run", backbone="resnet10")
    torch.manual_seed(0)
    model = LACNet(backbone="resnet10", mask_scales=True, upsample="bilinear", depth_backbone="resnet10",
                   layer4_stride=2)
    for name, cfg in (("new.pt", asdict(config)), ("old.pt", old_config(config, NEW_LACNET))):
        lacnet_checkpoint.FORMAT.save(tmp_path / name, config=cfg, step=1, model=model.state_dict(),
                                      backbone_init="random", train_state={})
    assert lacnet_checkpoint.load(tmp_path / "new.pt")["config"]["depth_noise"] == KINECT_LIKE.depth_noise
    old, _ = lacnet_checkpoint.load_model(tmp_path / "old.pt")
    assert all(torch.equal(v, model.state_dict()[k]) for k, v in old.state_dict().items())
    assert load_predictor(tmp_path / "old.pt").size == config.size

    seg = SegmentConfig.from_preset("cpu-small", manifest="m", out=str(tmp_path / "seg"), **TINY)
    torch.manual_seed(0)
    net = build_model(seg, num_classes=3, input="rgbd")
    for name, cfg in (("seg-new.pt", asdict(seg)), ("seg-old.pt", old_config(seg, NEW_SEGMENT))):
        segment_checkpoint.FORMAT.save(tmp_path / name, config=cfg, classes=["box", "mug"], step=1,
                                       model=net.state_dict(), backbone_init="random", train_state={})
    assert segment_checkpoint.load(tmp_path / "seg-new.pt")["config"]["scale_jitter"] == 0.25
    loaded, payload = segment_checkpoint.load_model(tmp_path / "seg-old.pt")
    assert all(torch.equal(v, net.state_dict()[k]) for k, v in loaded.state_dict().items())
    assert schedule_of(payload["config"]).scale_jitter == 0 and ImageAugment.of(schedule_of(payload["config"])) \
        == ImageAugment(), "a config made before the fields: augmentation off"


def test_ops_have_their_own_streams():
    assert len(set(OPS)) == len(OPS)
    draws = {op: op_rng((0, 0, 0), op).random() for op in OPS}
    assert len(set(draws.values())) == len(OPS)
    assert np.random.default_rng((0, 0, 0)).random() not in draws.values(), "the mask perturbation's stream"
