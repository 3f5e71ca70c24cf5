"""Instance crops: the crop protocol, normalisation, augmentation, image-grouped loading."""
from __future__ import annotations

import cv2
import numpy as np
import pytest
import torch
from lacnet_fixtures import one_thread, write_synthetic  # noqa: F401
from torch.utils.data import DataLoader

import manifests
from lacnet.augment import _perturb, augment_visible
from lacnet.data import (
    DEPTH_FAR,
    DEPTH_NEAR,
    IMAGENET_MEAN,
    IMAGENET_STD,
    ImageGroupedSampler,
    InstanceCrops,
    crop_window,
    normalise_depth,
    normalise_rgb,
    paste_back,
    resize_mask,
)
from manifests.errors import InputError


@pytest.fixture(scope="module")
def manifest(tmp_path_factory):
    return write_synthetic(tmp_path_factory.mktemp("crops"), images=6, val_images=2)


def test_crop_window_doubles_the_box_about_its_centre_and_clips():
    # box x 10..19 (w = 9), y 20..39 (h = 19): centre (15, 30), doubled extent 20 x 40
    assert crop_window(np.array([10, 20, 9, 19]), 100, 100) == (5, 10, 25, 50)
    assert crop_window(np.array([0, 90, 9, 9]), 100, 120) == (0, 85, 15, 100)
    assert crop_window(np.array([5, 5, 0, 0]), 10, 10) == (4, 4, 7, 7)


def test_paste_back_inverts_the_crop():
    mask = np.zeros((60, 80), bool)
    mask[20:41, 30:51] = True
    window = crop_window(manifests.sample.mask_boxes(mask[None])[0], 60, 80)
    crop = resize_mask(mask, window, 64)
    back = paste_back(crop.astype(np.float32), window, 60, 80)
    assert (back & mask).sum() / (back | mask).sum() > 0.95
    assert not back[:window[1]].any() and not back[:, window[2]:].any()


def test_rgb_is_imagenet_normalised():
    rgb = np.zeros((10, 12, 3), np.uint8) + np.array([255, 128, 0], np.uint8)
    out = normalise_rgb(rgb, (2, 1, 9, 8), 16)
    assert out.shape == (3, 16, 16) and out.dtype == np.float32
    expected = (np.array([1.0, 128 / 255, 0.0]) - IMAGENET_MEAN) / IMAGENET_STD
    np.testing.assert_allclose(out[:, 5, 7], expected, rtol=1e-6)


def test_depth_window_and_hole_filling():
    depth = np.full((30, 40), 0.8, np.float32)
    depth[10:15, 10:20] = 0.0
    out = normalise_depth(depth, (0, 0, 40, 30), 32)
    assert out.shape == (1, 32, 32) and out.dtype == np.float32
    expected = (0.8 - DEPTH_NEAR) / (DEPTH_FAR - DEPTH_NEAR) * 2 - 1
    np.testing.assert_allclose(out, expected, atol=5e-3)           # inpainting: within 3 mm
    far = normalise_depth(np.full((8, 8), 9.0, np.float32), (0, 0, 8, 8), 16)
    near = normalise_depth(np.full((8, 8), 0.1, np.float32), (0, 0, 8, 8), 16)
    assert np.all(far == 1.0) and np.all(near == -1.0)


def test_items_are_normalised_crops_with_paste_back_records(manifest):
    crops = InstanceCrops(manifest, "train", size=32, augment=False)
    item = crops[3]
    image, k = crops.index[3]
    s = manifests.load(manifest, "train")[int(image)]
    assert item["key"] == s.key and item["instance"] == k and item["image"] == image
    assert item["rgb"].shape == (3, 32, 32) and item["depth"].shape == (1, 32, 32)
    for name in ("visible", "visible_target", "amodal_target"):
        assert item[name].shape == (1, 32, 32) and set(item[name].unique().tolist()) <= {0.0, 1.0}
    x0, y0, x1, y1 = item["window"].tolist()
    assert tuple(item["image_size"].tolist()) == (s.height, s.width)
    raw = s.rgb[y0:y1, x0:x1].reshape(-1, 3).mean(axis=0) / 255
    fed = item["rgb"].numpy().reshape(3, -1).mean(axis=1) * IMAGENET_STD + IMAGENET_MEAN
    np.testing.assert_allclose(fed, raw, atol=0.03)
    assert torch.equal(item["visible"], item["visible_target"])
    assert item["amodal_target"].sum() >= item["visible_target"].sum()


def test_empty_instances_are_left_out(tmp_path):
    mask = np.zeros((2, 32, 32), bool)
    mask[0, 4:12, 4:12] = True
    amodal = mask.copy()
    amodal[1, 20:30, 20:30] = True          # instance 1: hidden entirely
    sample = manifests.Sample(rgb=np.zeros((32, 32, 3), np.uint8),
                              depth=np.ones((32, 32), np.float32), visible_masks=mask,
                              amodal_masks=amodal)
    with manifests.Writer(tmp_path, name="t", producer={"tool": "test"}) as w:
        w.add(sample, split="train")
    crops = InstanceCrops(tmp_path, "train", size=16)
    assert crops.index.tolist() == [[0, 0]]
    with pytest.raises(InputError, match="fewer than one global batch"):
        ImageGroupedSampler(crops, batch_size=2)
    with pytest.raises(InputError, match="multiple of 16"):
        InstanceCrops(tmp_path, "train", size=20)
    with pytest.raises(InputError, match="crop box"):
        InstanceCrops(tmp_path, "train", crop_box="full")


def test_augmentation_is_deterministic_per_seed_epoch_and_index(manifest):
    crops = InstanceCrops(manifest, "train", size=64, seed=3)
    again = InstanceCrops(manifest, "train", size=64, seed=3)
    first = [crops[i]["visible"] for i in range(len(crops))]
    assert all(torch.equal(a, again[i]["visible"]) for i, a in enumerate(first))
    crops.set_epoch(1)
    assert any(not torch.equal(a, crops[i]["visible"]) for i, a in enumerate(first))
    assert all(torch.equal(crops[i]["visible_target"], again[i]["visible_target"])
               for i in range(len(crops)))


def test_augmentation_recipe_frequencies():
    mask = np.zeros((256, 256), bool)
    mask[64:192, 80:176] = True
    rng = np.random.default_rng(0)
    areas = np.array([augment_visible(mask, rng).sum() for _ in range(300)]) / mask.sum()
    unchanged = np.mean(areas == 1.0)
    assert 0.04 < unchanged < 0.2               # p = 0.1 untouched (blur of a box keeps area ~1)
    assert np.mean(areas > 1.05) > 0.25         # dilations: p = 0.7 * 0.6
    assert np.mean(areas < 0.95) > 0.15         # erosions: p = 0.7 * 0.4
    small = augment_visible(mask[::2, ::2], np.random.default_rng(1))
    assert small.shape == (128, 128) and small.dtype == bool


@pytest.mark.parametrize("size, width", [(128, 3), (128, 5), (256, 5), (256, 9)])
def test_augmentation_keeps_half_of_a_thin_diagonal_stick(size, width):
    """Unbounded erosion empties a stick this thin in a fifth to half of the draws."""
    mask = np.zeros((size, size), np.uint8)
    cv2.line(mask, (size // 8, size // 8), (7 * size // 8, 7 * size // 8), 1, width)
    mask = mask.astype(bool)
    rng = np.random.default_rng(size + width)
    kept = np.array([(augment_visible(mask, rng) & mask).sum() for _ in range(500)]) / mask.sum()
    assert np.mean(kept >= 0.5) >= 0.99 and kept.min() > 0
    single = np.array([(_perturb(mask, rng) & mask).sum() for _ in range(500)]) / mask.sum()
    assert np.mean(single == 0) > 0.05, "one draw of the recipe alone often erases this stick"


def test_grouped_order_reads_each_image_once_and_splits_batches_across_ranks(manifest):
    crops = InstanceCrops(manifest, "train", size=32)
    one = ImageGroupedSampler(crops, batch_size=4, seed=5)
    one.set_epoch(2)
    order = list(one)
    images = crops.image_of()[order]
    assert len(set(images)) == len([i for i, prev in zip(images, [-1, *images[:-1]]) if i != prev])
    crops.reads = 0
    for i in order:
        crops[i]
    assert crops.reads == len(set(images))
    ranks = [ImageGroupedSampler(crops, batch_size=2, num_replicas=2, rank=r, seed=5)
             for r in (0, 1)]
    for r in ranks:
        r.set_epoch(2)
    parts = [list(r) for r in ranks]
    for t in range(one.steps_per_epoch):
        assert parts[0][2 * t:2 * t + 2] + parts[1][2 * t:2 * t + 2] == order[4 * t:4 * t + 4]
    one.set_position(2, 1)
    assert list(one) == order[4:]


def test_worker_processes_give_the_same_batches(manifest):
    crops = InstanceCrops(manifest, "train", size=32, seed=1)
    sampler = ImageGroupedSampler(crops, batch_size=3, seed=1)
    serial = list(DataLoader(crops, batch_size=3, sampler=sampler, num_workers=0))
    parallel = list(DataLoader(crops, batch_size=3, sampler=sampler, num_workers=2))
    assert len(serial) == len(parallel) == sampler.steps_per_epoch
    for a, b in zip(serial, parallel):
        assert a["key"] == b["key"]
        for name in ("rgb", "depth", "visible", "amodal_target", "window"):
            assert torch.equal(a[name], b[name])
